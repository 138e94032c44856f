#!/usr/bin/env bash
# Starts one test executable of the sanitizer build (RELIGHT_SANITIZE=ON makes this script the
# CMAKE_CROSSCOMPILING_EMULATOR, so ctest, and gtest_discover_tests when it lists a binary's
# tests at build time, run every test binary through it):
#   sanitize_run.sh KEEP_LOADED_SO BINARY [ARGS...]
# It sets the sanitizers' options (in front of any the caller set, which win), and for a binary
# that links the Vulkan loader preloads KEEP_LOADED_SO (tests/sanitizers/keep_loaded.c) naming
# the Vulkan drivers and layers the loader can open, so that LeakSanitizer still scans their
# globals at exit. A library missing from that list shows as leaks from "<unknown module>".
set -euo pipefail
keep_loaded=$1
shift
bin=$1

# ASan: stop at the first error; leaks are errors (LeakSanitizer, on by default on Linux); also
# use-after-return and static-initialisation-order bugs. UBSan (built with
# -fno-sanitize-recover=undefined, so any report ends the process): say where it came from.
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:strict_string_checks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# Leaks of libraries outside relight, each named and explained in the file.
export LSAN_OPTIONS="suppressions=$(cd "$(dirname "$0")/.." && pwd)/tests/sanitizers/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

# (No pipeline here stops reading early: with pipefail, a writer killed by SIGPIPE fails it.)
if [[ $(readelf -d "$bin") == *"[libvulkan.so"* ]]; then
  if [ ! -e "$keep_loaded" ]; then
    echo "sanitize_run.sh: $keep_loaded is not built (target relight_keep_loaded)" >&2
    exit 1
  fi
  # The libraries of every installed driver, every implicit layer (the loader opens them all
  # at vkCreateInstance) and the validation layer that the GPU tests enable.
  manifests=()
  for d in /usr/share/vulkan /etc/vulkan /usr/local/share/vulkan; do
    for f in "$d"/icd.d/*.json "$d"/implicit_layer.d/*.json \
             "$d"/explicit_layer.d/VkLayer_khronos_validation.json; do
      [ -e "$f" ] && manifests+=("$f")
    done
  done
  libs=""
  if [ ${#manifests[@]} -gt 0 ]; then
    libs=$(sed -n 's/.*"library_path": *"\([^"]*\)".*/\1/p' "${manifests[@]}" | paste -sd:)
  fi
  asan=$(ldd "$bin" | awk '/libasan\.so/ {print $3}')
  asan=${asan%%$'\n'*}
  if [ -z "$libs" ] || [ -z "$asan" ]; then
    echo "sanitize_run.sh: $bin links Vulkan but no Vulkan manifest ('$libs') or" \
      "no libasan ('$asan') was found" >&2
    exit 1
  fi
  export RELIGHT_KEEP_LOADED="$libs"
  # libasan must come first in a preload list.
  export LD_PRELOAD="$asan:$keep_loaded${LD_PRELOAD:+:$LD_PRELOAD}"
fi
exec "$@"
