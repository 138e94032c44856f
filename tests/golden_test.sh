#!/usr/bin/env bash
# Regression goldens: small renders of the bundled scenes compared against tests/golden/.
#
#   golden_test.sh RELIGHT SOURCE_DIR WORK_DIR
#   RELIGHT_UPDATE_GOLDENS=1 ...   regenerate the goldens and their tolerances
#   GOLDEN_DIR=...                 compare against another folder (the self-test uses a copy)
#   GOLDEN_CASES="a b"             only these cases
#
# Every case renders with a fixed seed, so on an unchanged estimator it reproduces its golden up
# to round-off. Each case's tolerance (relRMSE over the beauty and indirect) is a quarter of the
# seed-to-seed relRMSE measured when the golden was made (the render's own noise, recorded in
# tolerances.tsv): round-off (orders of magnitude smaller) passes; any change to what the
# estimator computes - a new noise realisation, or a bias - moves the image by about the
# seed-to-seed difference or more, and fails. The diff images and an HTML report of every case
# are left in WORK_DIR/report.
set -u
relight=$1
src=$2
work=$3
golden=${GOLDEN_DIR:-$src/tests/golden}
update=${RELIGHT_UPDATE_GOLDENS:-0}
cases=${GOLDEN_CASES:-"reference_cornell reference_spheres relight_cornell_cpu relight_cornell_gpu relight_spheres_cpu shot_cornell_frame24"}
cornell=$src/scenes/cornell_box.json
spheres=$src/scenes/glossy_spheres.json
mkdir -p "$work/seed1" "$work/seed2"
fails=0

# render CASE SEED OUT: one case's image at one seed.
render() {
  local case=$1 seed=$2 out=$3 x=$work/seed$2
  local cs="--width 48 --height 48" ss="--width 40 --height 25"
  local pre="--gather 1024 --gather-paths 32 --coeffs 128 --coeffs-m 128 --seed $seed"
  case $case in
    reference_cornell) "$relight" -q reference "$cornell" -o "$out" --spp 256 --seed "$seed" $cs --no-png ;;
    reference_spheres) "$relight" -q reference "$spheres" -o "$out" --spp 256 --seed "$seed" $ss --no-png ;;
    relight_cornell_cpu | relight_cornell_gpu | shot_cornell_frame24)
      [ -s "$x/cornell.xfer" ] || "$relight" -q precompute "$cornell" -o "$x/cornell.xfer" $pre --paths 256 $cs >/dev/null 2>&1 || return 1
      case $case in
        relight_cornell_cpu) "$relight" -q render "$cornell" --transfer "$x/cornell.xfer" -o "$out" --device cpu $cs --no-png ;;
        relight_cornell_gpu) "$relight" -q render "$cornell" --transfer "$x/cornell.xfer" -o "$out" --device gpu $cs --no-png ;;
        shot_cornell_frame24)
          "$relight" -q render "$src/scenes/cornell_sweep.shot.json" --transfer "$x/cornell.xfer" --frames 24 --force \
            -o "$x/shot.####.exr" $cs --no-png --device cpu && mv "$x/shot.0024.exr" "$out" ;;
      esac ;;
    relight_spheres_cpu)
      [ -s "$x/spheres.xfer" ] || "$relight" -q precompute "$spheres" -o "$x/spheres.xfer" $pre --paths 512 --view-spp 16 $ss >/dev/null 2>&1 || return 1
      "$relight" -q render "$spheres" --transfer "$x/spheres.xfer" -o "$out" --device cpu $ss --no-png ;;
    *) echo "unknown case $case"; return 1 ;;
  esac
}

gpu_ok=1
"$relight" devices >/dev/null 2>&1 || gpu_ok=0

if [ "$update" = 1 ] && [ ! -s "$golden/tolerances.tsv" ]; then
  printf 'case\ttolerance_relrmse\tseed_to_seed_relrmse\n' >"$golden/tolerances.tsv"
fi
for c in $cases; do
  if [ "$c" = relight_cornell_gpu ] && [ $gpu_ok = 0 ]; then
    echo "skip $c: no Vulkan device"; continue
  fi
  out=$work/seed1/$c.exr
  rm -f "$out"
  if ! render "$c" 1 "$out" >"$work/$c.log" 2>&1 || [ ! -s "$out" ]; then
    echo "FAIL $c: render failed:"; cat "$work/$c.log"; fails=$((fails + 1)); continue
  fi
  if [ "$update" = 1 ]; then
    render "$c" 2 "$work/seed2/$c.exr" >"$work/$c.log" 2>&1 || { echo "FAIL $c: seed-2 render failed"; fails=$((fails + 1)); continue; }
    noise=$("$relight" compare "$work/seed2/$c.exr" "$out" --channels beauty,indirect --json 2>/dev/null |
            sed -E 's/.*"relrmse":([^,}]*).*/\1/')
    [ "$c" = reference_cornell ] || [ "$c" = reference_spheres ] &&
      noise=$("$relight" compare "$work/seed2/$c.exr" "$out" --channels beauty --json | sed -E 's/.*"relrmse":([^,}]*).*/\1/')
    tol=$(echo "$noise / 4" | bc -l)
    cp "$out" "$golden/$c.exr"
    { awk -v c="$c" '$1 != c' "$golden/tolerances.tsv"; printf '%s\t%.6g\t%.6g\n' "$c" "$tol" "$noise"; } >"$work/tol.tsv"
    mv "$work/tol.tsv" "$golden/tolerances.tsv"
    printf 'updated %s: seed-to-seed relRMSE %.4g, tolerance %.4g\n' "$c" "$noise" "$tol"
    continue
  fi
  if [ ! -e "$golden/$c.exr" ]; then
    echo "FAIL $c: golden $golden/$c.exr is missing (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; fails=$((fails + 1)); continue
  fi
  tol=$(awk -v c="$c" '$1 == c { print $2 }' "$golden/tolerances.tsv" 2>/dev/null)
  if [ -z "$tol" ]; then
    echo "FAIL $c: no tolerance for it in $golden/tolerances.tsv (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; fails=$((fails + 1)); continue
  fi
  channels=beauty,indirect
  case $c in reference_*) channels=beauty ;; esac
  mkdir -p "$work/report"
  "$relight" compare "$out" "$golden/$c.exr" --channels $channels --failrelative "$tol" \
    --diff "$work/report/$c.diff.exr" >"$work/$c.cmp" 2>&1
  rc=$?
  case $rc in
    0) echo "ok   $c: $(sed -E 's/.*relRMSE ([^ ]*).*/relRMSE \1/' "$work/$c.cmp") <= $tol" ;;
    1) echo "FAIL $c: $(cat "$work/$c.cmp") (tolerance $tol; diff: $work/report/$c.diff.png)"; fails=$((fails + 1)) ;;
    *) echo "FAIL $c: golden $golden/$c.exr unusable: $(cat "$work/$c.cmp") (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; fails=$((fails + 1)) ;;
  esac
done
if [ "$update" != 1 ]; then
  # One HTML page with every case side by side (viewing only; the verdicts are above).
  "$relight" compare "$work/seed1" "$golden" --report "$work/report" --channels beauty >/dev/null 2>&1
  echo "report: $work/report/index.html"
fi
[ $fails -eq 0 ]
