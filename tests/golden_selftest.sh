#!/usr/bin/env bash
# The golden harness (tests/golden_test.sh) is checked against what it must catch and what it
# must let through:
#   - a missing golden, a corrupted golden, another image and a missing tolerance (on a scratch
#     copy of tests/golden) each fail with a line that says so;
#   - the Cornell box with its white reflectance 1 % higher (a scratch copy of scenes/) fails every
#     Cornell CPU golden;
#   - the CPU goldens pass rendered with --threads 1, and with the Embree kernels of an AVX2 host
#     and of a host without FMA (through the embree_config_shim), each with its tolerance column;
#   - without a Vulkan device the GPU cases are skipped (exit 77), not passed.
#
#   golden_selftest.sh RELIGHT SOURCE_DIR WORK_DIR    (GOLDEN_EMBREE_SHIM: the shim; ctest sets it)
set -euo pipefail
if [ $# -ne 3 ]; then echo "usage: golden_selftest.sh RELIGHT SOURCE_DIR WORK_DIR" >&2; exit 2; fi
relight=$1
src=$2
work=$3
shim=${GOLDEN_EMBREE_SHIM:-}
[ -f "$shim" ] || { echo "golden_selftest.sh: GOLDEN_EMBREE_SHIM must name the embree_config_shim library ('$shim' is not a file)" >&2; exit 2; }
case $work in "" | /) echo "golden_selftest.sh: WORK_DIR '$work' would be emptied" >&2; exit 2 ;; esac
unset RELIGHT_UPDATE_GOLDENS GOLDEN_CASES GOLDEN_DIR GOLDEN_SCENES GOLDEN_THREADS GOLDEN_EMBREE_ISA
rm -rf "$work" && mkdir -p "$work/golden"
fails=0
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }
# harness NAME [VAR=VALUE...]: runs golden_test.sh into $work/NAME; its exit status in $rc, log in $work/NAME.log
harness() {
  local name=$1; shift
  rc=0
  env "$@" bash "$src/tests/golden_test.sh" "$relight" "$src" "$work/$name" >"$work/$name.log" 2>&1 || rc=$?
  sed "s/^/  [$name] /" "$work/$name.log"
}
has() { grep -q -- "$2" "$work/$1.log"; }

# 1. Broken goldens.
cp "$src"/tests/golden/* "$work/golden/"
rm "$work/golden/reference_cornell.exr"                                                          # missing
head -c 2000 "$src/tests/golden/relight_cornell_cpu.exr" >"$work/golden/relight_cornell_cpu.exr"  # corrupted
cp "$src/tests/golden/relight_cornell_cpu.exr" "$work/golden/shot_cornell_frame24.exr"          # another image
awk -F'\t' '$1 != "relight_spheres_cpu"' "$src/tests/golden/tolerances.tsv" >"$work/golden/tolerances.tsv"  # no tolerance
harness broken GOLDEN_EMBREE_SHIM="$shim" GOLDEN_DIR="$work/golden" \
  GOLDEN_CASES="reference_cornell relight_cornell_cpu shot_cornell_frame24 relight_spheres_cpu"
[ $rc -eq 1 ] || bad "harness exit $rc with broken goldens (want 1)"
has broken 'FAIL reference_cornell: golden .*reference_cornell.exr is missing (regenerate with RELIGHT_UPDATE_GOLDENS=1)' ||
  bad "missing golden not reported"
has broken 'FAIL relight_cornell_cpu: golden .*relight_cornell_cpu.exr unusable: .*relight_cornell_cpu.exr' ||
  bad "corrupted golden not reported"
has broken 'FAIL shot_cornell_frame24: against golden: .*relRMSE.*FAIL.*tolerance.*diff: .*shot_cornell_frame24.diff.png' ||
  bad "changed image not reported with its diff"
has broken 'FAIL relight_spheres_cpu: no tolerance against its golden in .*tolerances.tsv (regenerate with RELIGHT_UPDATE_GOLDENS=1)' ||
  bad "missing tolerance not reported"
[ -s "$work/broken/report/shot_cornell_frame24.diff.png" ] || bad "no diff image"

# 2. The Cornell box's white reflectance 1 % higher: every Cornell CPU golden fails.
mkdir -p "$work/scenes"
cp "$src"/scenes/* "$work/scenes/"
awk '$1 == "newmtl" { m = $2 } m == "white" && $1 == "Kd" { printf "Kd %.9g %.9g %.9g\n", $2 * 1.01, $3 * 1.01, $4 * 1.01; next } { print }' \
  "$src/scenes/cornell_box.mtl" >"$work/scenes/cornell_box.mtl"
grep -q '^Kd 0.73225 0.7171 0.6868$' "$work/scenes/cornell_box.mtl" ||
  bad "the scratch Cornell box's white is not 1 % higher: $(grep -A1 white "$work/scenes/cornell_box.mtl" | tr '\n' ' ')"
[ "$(diff "$src/scenes/cornell_box.mtl" "$work/scenes/cornell_box.mtl" | grep -c '^[<>]')" -eq 2 ] ||
  bad "the scratch Cornell box differs by more than the white's Kd line"
cornell_cases="reference_cornell relight_cornell_cpu shot_cornell_frame24"
harness albedo GOLDEN_EMBREE_SHIM="$shim" GOLDEN_SCENES="$work/scenes" GOLDEN_CASES="$cornell_cases"
[ $rc -eq 1 ] || bad "harness exit $rc with the white 1 % brighter (want 1)"
for c in $cornell_cases; do
  has albedo "FAIL $c: against golden: .*relRMSE [0-9.e-]* > " || bad "$c: a 1 % brighter white not caught"
done

# 3. Round-off that must pass: other thread counts, another host's Embree kernels.
harness threads1 GOLDEN_EMBREE_SHIM="$shim" GOLDEN_THREADS=1
[ $rc -eq 0 ] && has threads1 '^all passed$' || bad "the CPU goldens fail at --threads 1 (exit $rc)"
if grep -m1 '^flags' /proc/cpuinfo | grep -qw avx512f; then
  harness avx2 GOLDEN_EMBREE_SHIM="$shim" GOLDEN_EMBREE_ISA=avx2
  [ $rc -eq 0 ] && has avx2 '(fma tolerances)' || bad "the CPU goldens fail with an AVX2 host's Embree kernels (exit $rc)"
else
  echo "note: not checked here: an AVX2 host's Embree kernels against the goldens (this host has no AVX-512: its own kernels are AVX2's or older)"
fi
harness nofma GOLDEN_EMBREE_SHIM="$shim" GOLDEN_EMBREE_ISA=avx
[ $rc -eq 0 ] && has nofma '(nofma tolerances)' || bad "the CPU goldens fail with the Embree kernels of a host without FMA (exit $rc)"

# 4. No Vulkan device: the GPU cases are skipped (77), never passed.
harness nogpu GOLDEN_EMBREE_SHIM="$shim" VK_ICD_FILENAMES=/nonexistent/icd.json \
  GOLDEN_CASES="relight_cornell_gpu relight_cornell_gpu_maps"
[ $rc -eq 77 ] && has nogpu '^SKIP relight_cornell_gpu: no usable Vulkan device' || bad "GPU cases without a device: exit $rc (want 77, skipped)"

if [ $fails -eq 0 ]; then echo "golden self-test passed"; else echo "golden self-test: $fails failed"; exit 1; fi
