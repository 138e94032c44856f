#!/usr/bin/env bash
# The main job: install what is missing, build relight in Release, precompute the bundled
# default scene's transfer (the Cornell box; reused when out/cornell_box.xfer is already valid
# for it), then render the bundled demo shot (a warm spot sweeping across the box while the
# ceiling light dims, 48 frames) to out/cornell_sweep/ as EXR sequences with PNG previews.
# Extra arguments go to `relight render` (e.g. --frames 1-48x4, --device cpu, --force).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/bootstrap.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELIGHT_BUILD_TESTS=OFF >/dev/null
cmake --build build
./build/src/app/relight precompute scenes/cornell_box.json -o out/cornell_box.xfer --reuse
./build/src/app/relight render scenes/cornell_sweep.shot.json "$@"
