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
#   accuracy_test.sh RELIGHT SOURCE_DIR WORK_DIR
set -u
relight=$1
src=$2
work=$3
mkdir -p "$work"
fails=0
rel() { "$relight" compare "$1" "$2" --channels "$3" --json | sed -E 's/.*"relrmse":([^,}]*).*/\1/'; }
energy() {
  "$relight" compare "$1" "$2" --channels "$3" --json |
    sed -E 's/.*"mean_ratio":([^,}]*).*/\1/' | awk '{ d = $1 - 1; print d < 0 ? -d : d }'
}

# scene name size spp_ref precompute-args target_beauty target_indirect beauty_metric(rel|energy)
run_case() {
  local scene=$1 name=$2 size=$3 spp=$4 pre=$5 tb=$6 ti=$7 bm=$8 d=$work/$2
  mkdir -p "$d"
  for s in 1 2; do
    [ -s "$d/ref$s.exr" ] || "$relight" -q reference "$scene" -o "$d/ref$s.exr" --spp "$spp" --seed $s $size --no-png 2>/dev/null
    [ -s "$d/t$s.xfer" ] || "$relight" -q precompute "$scene" -o "$d/t$s.xfer" $pre --coeffs 0 --coeffs-m 0 --seed $s $size 2>/dev/null
    "$relight" -q render "$scene" --transfer "$d/t$s.xfer" -o "$d/relit$s.exr" --device cpu $size --no-png 2>/dev/null
  done
  for ch in beauty indirect; do
    local target=$tb metric=$bm
    [ $ch = indirect ] && target=$ti && metric=rel
    local e r n
    e=$($metric "$d/relit1.exr" "$d/ref1.exr" $ch)
    r=$($metric "$d/ref2.exr" "$d/ref1.exr" $ch)
    n=$($metric "$d/relit2.exr" "$d/relit1.exr" $ch)
    local verdict
    verdict=$(awk -v m="$metric" -v e="$e" -v r="$r" -v n="$n" -v t="$target" 'BEGIN {
      sr2 = r * r / 2; sn2 = n * n / 2; tol = sqrt(t * t + 1.5 * (sr2 + sn2));
      b2 = e * e - sr2 - sn2; bias = b2 > 0 ? sqrt(b2) : 0;
      printf "%s %s %.4f (tolerance %.4f = target %.3f with noise: reference %.4f, relit %.4f; bias estimate %.4f)",
             (e <= tol ? "ok  " : "FAIL"), (m == "rel" ? "relRMSE" : "energy error"), e, tol, t, sqrt(sr2), sqrt(sn2), bias }')
    echo "$name $ch: $verdict"
    case $verdict in FAIL*) fails=$((fails + 1)) ;; esac
  done
}

run_case "$src/scenes/cornell_box.json" cornell "--width 64 --height 64" 1024 \
  "--gather 2048 --paths 512 --gather-paths 128 --view-spp 4" 0.02 0.05 rel
run_case "$src/scenes/glossy_spheres.json" glossy_spheres "--width 64 --height 40" 4096 \
  "--gather 2048 --paths 512 --gather-paths 128 --view-spp 8" 0.03 0.08 energy
[ $fails -eq 0 ]
