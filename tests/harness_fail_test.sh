#!/usr/bin/env bash
# Every test harness fails when its subject fails: each one is run with a relight that exits 1 for
# every command (tests/fake_relight/fail_relight.sh) and with one that writes black images (the real
# relight, then each EXR it wrote overwritten with black: tests/fake_relight/black_relight.sh), and
# each run must exit non-zero (and not 77, "skipped"), for the reason its log names.
#
#   harness_fail_test.sh RELIGHT BLACK_EXR SOURCE_DIR WORK_DIR   (GOLDEN_EMBREE_SHIM: for the goldens)
#
# The harnesses run reduced where they have a case list (goldens: two Cornell cases; accuracy:
# the Cornell box; sweep: the Cornell box): fewer cases, each with all its checks.
set -euo pipefail
if [ $# -ne 4 ]; then echo "usage: harness_fail_test.sh RELIGHT BLACK_EXR SOURCE_DIR WORK_DIR" >&2; exit 2; fi
relight=$1
black_exr=$2
src=$3
work=$4
case $work in "" | /) echo "harness_fail_test.sh: WORK_DIR '$work' would be emptied" >&2; exit 2 ;; esac
for f in "$relight" "$black_exr"; do [ -x "$f" ] || { echo "harness_fail_test.sh: $f: not an executable" >&2; exit 2; }; done
rm -rf "$work"
mkdir -p "$work/bin"
cp "$src/tests/fake_relight/fail_relight.sh" "$src/tests/fake_relight/black_relight.sh" "$work/bin/"
chmod +x "$work/bin/"*.sh
export REAL_RELIGHT=$relight BLACK_EXR=$black_exr
unset RELIGHT_UPDATE_GOLDENS GOLDEN_CASES GOLDEN_DIR GOLDEN_SCENES GOLDEN_THREADS GOLDEN_EMBREE_ISA ACCURACY_CASES ONLY

# The black fake really writes black images of the same size and channels: checked once, here.
"$relight" -q reference "$src/scenes/cornell_box.json" -o "$work/real.exr" --spp 1 --width 8 --height 8 --no-png 2>/dev/null
"$work/bin/black_relight.sh" -q reference "$src/scenes/cornell_box.json" -o "$work/black.exr" --spp 1 --width 8 --height 8 --no-png 2>/dev/null
out=$("$relight" compare "$work/black.exr" "$work/real.exr" --channels beauty,direct,indirect,albedo,N --json --failrelative 1e300)
[[ $out == *'"relrmse":1.0,'* ]] || { echo "FAIL: the black fake's image is not black with the real one's channels: $out"; exit 1; }

fails=0
gpu=0
"$relight" devices >/dev/null 2>&1 && gpu=1
# run NAME KIND REGEX command...: the harness must exit non-zero, not 77, with REGEX in its log.
run() {
  local name=$1 kind=$2 regex=$3 rc=0 t0 t1; shift 3
  local log=$work/$name.$kind.log
  t0=$(date +%s)
  "$@" >"$log" 2>&1 || rc=$?
  t1=$(date +%s)
  if [ $rc -eq 0 ] || [ $rc -eq 77 ]; then
    echo "FAIL: $name passed (exit $rc) with the $kind relight:"; tail -n 20 "$log"; fails=$((fails + 1))
  elif ! grep -Eq -- "$regex" "$log"; then
    echo "FAIL: $name failed (exit $rc) with the $kind relight, but not saying /$regex/:"; tail -n 20 "$log"; fails=$((fails + 1))
  else
    echo "ok   $name fails with the $kind relight (exit $rc, $((t1 - t0)) s): $(grep -Em1 -- "$regex" "$log" | cut -c1-160)"
  fi
}

for kind in fail black; do
  fake=$work/bin/${kind}_relight.sh
  w=$work/$kind
  if [ $kind = fail ]; then
    cli='^FAIL' golden='FAIL reference_cornell: render failed' gpu_re='FAIL relight_cornell_gpu: relight devices failed'
    acc='accuracy_test.sh: FAILED' bacc='bench/accuracy.sh: FAILED' bsweep='bench/sweep.sh: FAILED'
  else
    cli='FAIL: compare: over the threshold fails'
    golden='FAIL relight_cornell_cpu: against golden: .*relRMSE 1 ' gpu_re='FAIL relight_cornell_gpu: against golden: .*relRMSE 1 '
    acc='cornell beauty: FAIL .*the two independent references agree exactly'
    bacc='not images of the scene|no measurement' bsweep='no measurement'
  fi
  run cli $kind "$cli" bash "$src/tests/cli_test.sh" "$fake" "$src"
  run golden $kind "$golden" env GOLDEN_CASES="reference_cornell relight_cornell_cpu" \
    bash "$src/tests/golden_test.sh" "$fake" "$src" "$w/golden"
  if [ $gpu = 1 ] || [ $kind = fail ]; then
    run golden_gpu $kind "$gpu_re" env GOLDEN_CASES="relight_cornell_gpu" bash "$src/tests/golden_test.sh" "$fake" "$src" "$w/golden_gpu"
  else
    echo "note: golden_gpu with the black relight not checked: no Vulkan device here (the harness skips, exit 77)"
  fi
  run accuracy_vs_reference $kind "$acc" env ACCURACY_CASES=cornell bash "$src/tests/accuracy_test.sh" "$fake" "$src" "$w/accuracy"
  run bench_accuracy_quick $kind "$bacc" env RELIGHT="$fake" OUT="$w/bench-accuracy" bash "$src/bench/accuracy.sh" --quick
  run bench_sweep_quick $kind "$bsweep" env RELIGHT="$fake" OUT="$w/bench-sweep" ONLY=cornell bash "$src/bench/sweep.sh" --quick
done
if [ $fails -gt 0 ]; then echo "$fails harness runs passed or failed for the wrong reason"; exit 1; fi
echo "every harness fails with a failing and with a black relight"
