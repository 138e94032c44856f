#!/usr/bin/env bash
# Installs every Debian (bookworm) package relight needs to build, test and run.
# Idempotent: prints nothing and installs nothing when all is present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config bc
  libembree-dev libtbb-dev
  libopenimageio-dev libopencolorio-dev
  nlohmann-json3-dev libtinygltf-dev libstb-dev libtinyobjloader-dev libcli11-dev
  libeigen3-dev libgtest-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools glslang-dev
  libglfw3-dev libimgui-dev
  xvfb xauth xdotool
  blender-data  # CC0 lat-long HDR maps (datafiles/studiolights/world/*.exr) for bench/env.sh
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "bootstrap: installing ${#missing[@]} package(s): ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq >/dev/null
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "bootstrap: done" >&2
