#!/usr/bin/env bash
# Accuracy of relit frames against the path tracer, with tolerances that follow from measured
# variance rather than guesses.
#
# For each bundled scene at a small size: two independent references (seeds 1 and 2) and two
# independent relit frames (transfers precomputed with seeds 1 and 2, K = all so no truncation).
# Each pair's difference measures that estimator's own noise: sigma^2 = relRMSE(pair)^2 / 2.
# The error of relit 1 against reference 1 then satisfies, in expectation,
#     e^2 = bias^2 + sigma_relit^2 + sigma_ref^2,
# so the test asserts  e^2 <= target^2 + 1.5 (sigma_relit^2 + sigma_ref^2): the systematic error
# (bias: kernel, gather density, view sampling) is within the target, with the noise terms
# allowed half again their measured size for the uncertainty of estimating them from one pair.
# Targets are the method's accuracy targets (beauty 2%, indirect 5%) for the bundled Cornell
# box. On the glossy scene the rim spot's highlight on the near-mirror ceramic (GGX alpha
# 0.0025) covers a sliver of a pixel: a fixed set of 8 view samples per pixel usually misses it
# while 1024 reference samples do not, and two relit seeds miss it alike, so a pair cannot
# measure that variance. There the beauty is held by its energy (mean ratio, |sum a / sum b - 1|,
# same formula) and the indirect by relRMSE, with looser targets for the small film.
#
# Two independent renders (other seeds) never agree to the bit: a pair whose difference is 0 is not
# a measurement (a relight that writes black images gives 0 everywhere), and fails.
#
#   accuracy_test.sh RELIGHT SOURCE_DIR WORK_DIR
#   ACCURACY_CASES="cornell glossy_spheres"   the cases to run (default both)
#
# Everything is rendered by this binary in this run: WORK_DIR is emptied first.
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "accuracy_test.sh: FAILED (exit $rc)" >&2' EXIT
if [ $# -ne 3 ]; then echo "usage: accuracy_test.sh RELIGHT SOURCE_DIR WORK_DIR" >&2; exit 2; fi
relight=$1
src=$2
work=$3
cases=${ACCURACY_CASES:-cornell glossy_spheres}
for c in $cases; do
  case $c in cornell | glossy_spheres) ;; *) echo "accuracy_test.sh: ACCURACY_CASES: unknown case '$c'" >&2; exit 2 ;; esac
done
case $work in "" | /) echo "accuracy_test.sh: WORK_DIR '$work' would be emptied" >&2; exit 2 ;; esac
rm -rf "$work"
mkdir -p "$work"
fails=0

# field TEST REF CHANNELS KEY: one metric of relight compare --json, a finite number or a failure.
# Measuring, not gating: --failrelative 1e300 passes any finite difference (a non-finite one fails).
field() {
  local json v
  if ! json=$("$relight" compare "$1" "$2" --channels "$3" --json --failrelative 1e300 2>&1); then
    echo "compare $1 $2 failed: $json" >&2; return 1
  fi
  v=$(sed -nE "s/.*\"$4\":([-+0-9.eE]+)[,}].*/\1/p" <<<"$json")
  [[ $v =~ ^-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$ ]] || { echo "compare $1 $2: no $4 in '$json'" >&2; return 1; }
  echo "$v"
}
rel() { field "$1" "$2" "$3" relrmse; }
energy() {
  local m
  m=$(field "$1" "$2" "$3" mean_ratio) || return 1
  awk -v m="$m" 'BEGIN { d = m - 1; print d < 0 ? -d : d }'
}

# scene name size spp_ref precompute-args target_beauty target_indirect beauty_metric(rel|energy)
run_case() {
  local scene=$1 name=$2 size=$3 spp=$4 pre=$5 tb=$6 ti=$7 bm=$8 d=$work/$2 s
  mkdir -p "$d"
  for s in 1 2; do
    # shellcheck disable=SC2086
    "$relight" -q reference "$scene" -o "$d/ref$s.exr" --spp "$spp" --seed $s $size --no-png
    # shellcheck disable=SC2086
    "$relight" -q precompute "$scene" -o "$d/t$s.xfer" $pre --coeffs 0 --coeffs-m 0 --seed $s $size >/dev/null
    # shellcheck disable=SC2086
    "$relight" -q render "$scene" --transfer "$d/t$s.xfer" -o "$d/relit$s.exr" --device cpu $size --no-png
  done
  local ch
  for ch in beauty indirect; do
    local target=$tb metric=$bm
    if [ $ch = indirect ]; then target=$ti metric=rel; fi
    local e r n
    e=$($metric "$d/relit1.exr" "$d/ref1.exr" $ch)
    r=$($metric "$d/ref2.exr" "$d/ref1.exr" $ch)
    n=$($metric "$d/relit2.exr" "$d/relit1.exr" $ch)
    local verdict
    verdict=$(awk -v m="$metric" -v e="$e" -v r="$r" -v n="$n" -v t="$target" 'BEGIN {
      sr2 = r * r / 2; sn2 = n * n / 2; tol = sqrt(t * t + 1.5 * (sr2 + sn2));
      b2 = e * e - sr2 - sn2; bias = b2 > 0 ? sqrt(b2) : 0;
      v = e <= tol ? "ok  " : "FAIL";
      if (r <= 0 || n <= 0) v = "FAIL";
      printf "%s %s %.4f (tolerance %.4f = target %.3f with noise: reference %.4f, relit %.4f; bias estimate %.4f)",
             v, (m == "rel" ? "relRMSE" : "energy error"), e, tol, t, sqrt(sr2), sqrt(sn2), bias;
      if (r <= 0) printf "; the two independent references agree exactly (%s): not a measurement", r;
      if (n <= 0) printf "; the two independent relit frames agree exactly (%s): not a measurement", n }')
    echo "$name $ch: $verdict"
    case $verdict in FAIL*) fails=$((fails + 1)) ;; esac
  done
}

for c in $cases; do
  case $c in
    cornell)
      run_case "$src/scenes/cornell_box.json" cornell "--width 64 --height 64" 1024 \
        "--gather 2048 --paths 512 --gather-paths 128 --view-spp 4" 0.02 0.05 rel ;;
    glossy_spheres)
      run_case "$src/scenes/glossy_spheres.json" glossy_spheres "--width 64 --height 40" 4096 \
        "--gather 2048 --paths 512 --gather-paths 128 --view-spp 8" 0.03 0.08 energy ;;
  esac
done
if [ $fails -gt 0 ]; then echo "$fails failed"; exit 1; fi
echo "all passed"
