#!/usr/bin/env bash
# The main job: install what is missing, build relight in Release, path-trace the bundled
# default scene (the Cornell box with its point and spot lights) to out/ as EXR + PNG.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELIGHT_BUILD_TESTS=OFF >/dev/null
cmake --build build
./build/src/app/relight reference scenes/cornell_box.json -o out/cornell_box.exr "$@"
