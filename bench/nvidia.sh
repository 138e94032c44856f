#!/usr/bin/env bash
# The frame at 1920x1080 on a machine with an NVIDIA GPU (issue 28): one run that builds relight
# (or takes RELIGHT=path/to/relight), precomputes the Cornell box at 1920x1080 with K = 256
# (reused when present and valid), and benches, in one go and on the same machine:
#   - the GPU and the CPU path, four lights, one moving and four moving (`relight bench`: each
#     stage against its bandwidth bound, measured in the same run);
#   - the interactive session's quality levels (`relight bench --interactive`, GPU path);
# writing every output, the device's and the host's names and a summary under $OUT
# (default bench/out/nvidia). A device that is not a hardware GPU (lavapipe) is reported in the
# summary, and the run goes on (the figures are then the CPU device's).
#
#   bash bench/nvidia.sh            the run above (about 10 minutes on a 16-core host with an H100)
#   bash bench/nvidia.sh --quick    480x270, K = 64, a small precompute: checks the script (minutes)
#
# The build needs the packages of scripts/bootstrap.sh; on a machine without network access,
# build elsewhere and carry the binary (RELIGHT=...). Exit status: non-zero when a step fails.
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/nvidia.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
quick=0
[ "${1:-}" = "--quick" ] && quick=1
if [ $quick = 1 ]; then
  W=480 H=270 K=64 FRAMES=5 CPU_FRAMES=2 PRE="--gather 1024 --paths 64 --gather-paths 32"
  OUT=${OUT:-bench/out/nvidia-quick}
else
  W=1920 H=1080 K=256 FRAMES=30 CPU_FRAMES=3 PRE=""
  OUT=${OUT:-bench/out/nvidia}
fi
mkdir -p "$OUT"
if [ -z "${RELIGHT:-}" ]; then
  cmake -S . -B build-nvidia -G Ninja -DCMAKE_BUILD_TYPE=Release >"$OUT/build.log" 2>&1 ||
    { tail -20 "$OUT/build.log" >&2; exit 1; }
  cmake --build build-nvidia -j"$(nproc)" >>"$OUT/build.log" 2>&1 || { tail -20 "$OUT/build.log" >&2; exit 1; }
  RELIGHT=build-nvidia/src/app/relight
fi
R=$RELIGHT
[ -x "$R" ] || { echo "bench/nvidia.sh: $R: not an executable (set RELIGHT)" >&2; exit 2; }

{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (with local changes)')"
  echo "host: $(sed -nE 's/^model name\s*: (.*)/\1/p' /proc/cpuinfo | head -1), $(nproc) threads"
  if command -v nvidia-smi >/dev/null; then
    echo "nvidia-smi: $(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | head -1)"
  else
    echo "nvidia-smi: not found"
  fi
  echo "vulkan: $("$R" devices 2>&1 | tr '\n' ' ')"
} >"$OUT/machine.txt"
cat "$OUT/machine.txt"

X=$OUT/cornell_${W}x${H}_k$K.xfer
t0=$(date +%s.%N)
# shellcheck disable=SC2086
"$R" precompute scenes/cornell_box.json --width $W --height $H --coeffs $K $PRE -o "$X" --reuse \
  >"$OUT/precompute.log" 2>&1 || { tail -5 "$OUT/precompute.log" >&2; exit 1; }
t1=$(date +%s.%N)
echo "precompute (or reuse): $(echo "$t1 - $t0" | bc) s" | tee "$OUT/precompute_seconds.txt"

for moving in 1 4; do
  "$R" bench scenes/cornell_box.json --transfer "$X" --lights 4 --moving $moving --device both \
    --frames $FRAMES --cpu-frames $CPU_FRAMES --json "$OUT/bench_moving$moving.json" >"$OUT/bench_moving$moving.txt" 2>&1 ||
    { tail -20 "$OUT/bench_moving$moving.txt" >&2; exit 1; }
done
"$R" bench scenes/cornell_box.json --transfer "$X" --interactive --device gpu --frames $FRAMES \
  --json "$OUT/interactive.json" >"$OUT/interactive.txt" 2>&1 || { tail -20 "$OUT/interactive.txt" >&2; exit 1; }

{
  echo "# relight bench, Cornell box ${W}x$H, K = $K"
  echo
  echo '```'
  cat "$OUT/machine.txt"
  cat "$OUT/precompute_seconds.txt"
  echo '```'
  for f in bench_moving1 bench_moving4 interactive; do
    echo
    echo "## $f"
    echo
    echo '```'
    cat "$OUT/$f.txt"
    echo '```'
  done
} >"$OUT/summary.md"
if ! grep -qi nvidia "$OUT/bench_moving1.txt"; then
  echo "note: the GPU path did not run on an NVIDIA device (see $OUT/machine.txt): its figures are that device's" |
    tee -a "$OUT/summary.md"
fi
echo "wrote $OUT/summary.md"
