#!/usr/bin/env bash
# The test command: install what is missing, build with tests, run the whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake -S . -B build-test -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELIGHT_BUILD_TESTS=ON \
  -DRELIGHT_WERROR=ON >/dev/null
cmake --build build-test
cd build-test
ctest --output-on-failure -j"$(nproc)" "$@"
