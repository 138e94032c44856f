#!/usr/bin/env bash
# The golden harness reports a missing golden, a corrupted golden and a changed image clearly
# (and fails), on a scratch copy of tests/golden.
set -u
relight=$1
src=$2
work=$3
rm -rf "$work" && mkdir -p "$work/golden"
cp "$src"/tests/golden/* "$work/golden/"
rm "$work/golden/reference_cornell.exr"                                   # missing
head -c 2000 "$src/tests/golden/relight_cornell_cpu.exr" >"$work/golden/relight_cornell_cpu.exr"  # corrupted
cp "$src/tests/golden/relight_cornell_cpu.exr" "$work/golden/shot_cornell_frame24.exr"  # another image
GOLDEN_DIR=$work/golden GOLDEN_CASES="reference_cornell relight_cornell_cpu shot_cornell_frame24" \
  bash "$src/tests/golden_test.sh" "$relight" "$src" "$work/run" >"$work/log" 2>&1
rc=$?
cat "$work/log"
fails=0
[ $rc -ne 0 ] || { echo "FAIL: harness passed with broken goldens"; fails=1; }
grep -q 'FAIL reference_cornell: golden .*reference_cornell.exr is missing (regenerate with RELIGHT_UPDATE_GOLDENS=1)' "$work/log" ||
  { echo "FAIL: missing golden not reported"; fails=1; }
grep -q 'FAIL relight_cornell_cpu: golden .*relight_cornell_cpu.exr unusable: .*relight_cornell_cpu.exr' "$work/log" ||
  { echo "FAIL: corrupted golden not reported"; fails=1; }
grep -q 'FAIL shot_cornell_frame24: .*relRMSE.*FAIL.*tolerance.*diff: .*shot_cornell_frame24.diff.png' "$work/log" ||
  { echo "FAIL: changed image not reported with its diff"; fails=1; }
[ -s "$work/run/report/shot_cornell_frame24.diff.png" ] || { echo "FAIL: no diff image"; fails=1; }
[ $fails -eq 0 ] && echo "golden self-test passed"
[ $fails -eq 0 ]
