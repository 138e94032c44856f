#!/usr/bin/env bash
# Time against error, stage by stage (issue: "Benchmark: run time against error").
#
#   bench/sweep.sh --quick     harness smoke test: tiny films and ranges, a few minutes
#   bench/sweep.sh             full: 256x256-class films, the ranges below (about an hour or more
#                              on 2 cores); SIZE=128 halves the film side, REF_SPP sets the
#                              reference's samples, ONLY=cornell|spheres runs one scene
#
# For each bundled scene, one setting at a time is swept away from the defaults: K (coefficients
# per F row), gather samples, paths per view sample, bounces, view samples per pixel. Each point
# is precomputed once with no truncation (K = all for F and M) and rendered twice on the CPU path
# with the scene's lights: truncated to the point's K (and the default K for M) and untruncated,
# so its error is measured against a high-sample path-traced reference and against its own
# uncompressed transfer, with the indirect mean ratio against each (the bias). Its per-frame
# time per stage, GPU and CPU, comes from `relight bench`
# with the scene's lights moving every frame, and both multiplies are set against the bytes they
# stream and the bandwidth measured in the same run. The path tracer's own error-vs-time curve
# is measured in the same run (renders at increasing spp, independent seed), giving the time it
# needs to reach each relit frame's error. Writes $OUT/points.csv, $OUT/pathtracer.csv, and
# (bench/plot.py) $OUT/*.png and $OUT/summary.md.
#
# The reference and transfers in $OUT are reused only when $OUT/inputs.key says they were made by
# this relight binary (its checksum), from these scenes and with these settings; otherwise they
# are removed first (the quick run always starts from nothing). The run fails (non-zero) on a
# failed command, on a metric or timing that is not a number, on a path-traced render equal to the
# independent reference (a pair that measures nothing: black images give that) and on a relit
# frame further than relRMSE 0.9 from the reference (a black frame is 1; measured in the quick run:
# Cornell box <= 0.2, glossy spheres <= 0.59, whose near-mirror highlights 2 view samples miss).
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/sweep.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
R=${RELIGHT:-build/src/app/relight}
quick=0
[ "${1:-}" = "--quick" ] && quick=1
if [ $quick = 1 ]; then
  OUT=${OUT:-bench/out/sweep-quick}
  side=32; REF_SPP=256; PT_SPP="4 16 64"
  BASE="--gather 512 --paths 64 --gather-paths 16 --bounces 4 --view-spp 2"; BASE_K=64; KM=64
  KS="16 64"; GATHERS="256 512"; PATHS="32 64"; BOUNCES="0 4"; VSPP="1 2"; FRAMES=3; CPU_FRAMES=2
else
  OUT=${OUT:-bench/out/sweep}
  side=${SIZE:-256}; REF_SPP=${REF_SPP:-8192}; PT_SPP="16 64 256 1024"
  BASE="--gather 8192 --paths 1024 --gather-paths 256 --bounces 16 --view-spp 4"; BASE_K=512; KM=256
  KS="32 64 128 256 512 1024"; GATHERS="2048 4096 8192 16384"; PATHS="256 512 1024 2048"; BOUNCES="0 1 2 4 16"
  VSPP="1 2 4 8"; FRAMES=10; CPU_FRAMES=3
fi
mkdir -p "$OUT"
[ -x "$R" ] || { echo "bench/sweep.sh: $R: not an executable (set RELIGHT)" >&2; exit 2; }
clean() { rm -rf "$OUT"/cornell "$OUT"/spheres "$OUT"/points.csv "$OUT"/pathtracer.csv "$OUT"/inputs.key; }
key=$( { sha256sum "$R" scenes/* | cut -d' ' -f1
         echo "side=$side REF_SPP=$REF_SPP PT_SPP=$PT_SPP BASE=$BASE KM=$KM"; } | sha256sum | cut -d' ' -f1)
if [ $quick = 1 ]; then
  clean
elif [ "$(cat "$OUT/inputs.key" 2>/dev/null || true)" != "$key" ]; then
  [ ! -e "$OUT/cornell" ] && [ ! -e "$OUT/spheres" ] ||
    echo "note: $OUT holds outputs of another relight binary, other scenes or other settings: removed, remade"
  clean
fi
echo "$key" >"$OUT/inputs.key"
# scene name, film, lights moving in the frame benchmark (the scene's enabled ones)
SCENES="cornell:scenes/cornell_box.json:${side}x${side}:2 spheres:scenes/glossy_spheres.json:${side}x$((side * 5 / 8)):3"

number() { [[ $1 =~ ^-?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]]; }
# value of a JSON key from a flat or nested one-line-per-key dump (first match); empty if absent
jget() { sed -nE "s/.*\"$2\": *([-0-9.eE+]+).*/\1/p" "$1" | head -1; }
# A metric of TEST against REF over channels (`relrmse`, or `mean_ratio`: sum(TEST) / sum(REF),
# the bias): a finite number, or the run fails. Measuring, not gating: --failrelative 1e300
# passes any finite difference (a non-finite one fails).
metric() {
  local json v
  json=$("$R" compare "$2" "$3" --channels "$4" --json --failrelative 1e300)
  v=$(sed -nE "s/.*\"$1\": *([-+0-9.eE]+)[,}].*/\1/p" <<<"$json")
  number "$v" || { echo "bench/sweep.sh: compare $2 $3: no $1 in: $json" >&2; return 1; }
  echo "$v"
}
rel() { metric relrmse "$@"; }
ratio() { metric mean_ratio "$@"; }
# fail MESSAGE: the run fails, saying why
fail() { echo "bench/sweep.sh: FAILED: $*" >&2; exit 1; }

points=$OUT/points.csv
ptcsv=$OUT/pathtracer.csv
echo "scene,sweep,value,K,gather,paths,bounces,view_spp,precompute_s,xfer_mib,gpu_device,gpu_frame_ms,gpu_direct_ms,gpu_m_ms,gpu_m_bound_ms,gpu_f_ms,gpu_f_bound_ms,gpu_bw_gbs,cpu_frame_ms,cpu_direct_ms,cpu_m_ms,cpu_m_bound_ms,cpu_f_ms,cpu_f_bound_ms,cpu_bw_gbs,beauty_vs_ref,indirect_vs_ref,beauty_vs_uncompressed,indirect_vs_uncompressed,indirect_ratio_vs_ref,indirect_ratio_vs_uncompressed" >"$points"
echo "scene,spp,seconds,beauty_vs_ref,indirect_vs_ref" >"$ptcsv"

for entry in $SCENES; do
  IFS=: read -r name scene film lights <<<"$entry"
  [ -z "${ONLY:-}" ] || [ "$ONLY" = "$name" ] || continue  # ONLY=cornell: one scene
  W=${film%x*}; H=${film#*x}
  size="--width $W --height $H"
  d=$OUT/$name
  mkdir -p "$d"
  # High-sample reference (reused when present) and the path tracer's error-vs-time curve.
  [ -s "$d/ref.exr" ] || "$R" -q reference "$scene" -o "$d/ref.exr" --spp $REF_SPP --seed 101 $size --no-png
  for spp in $PT_SPP; do
    "$R" -q reference "$scene" -o "$d/pt_$spp.exr" --spp $spp --seed 7 $size --no-png 2>"$d/pt_$spp.log"
    secs=$(sed -nE 's/.*spp, ([0-9.]+) s,.*/\1/p' "$d/pt_$spp.log")
    number "$secs" || fail "$d/pt_$spp.log: no render time in: $(cat "$d/pt_$spp.log")"
    pb=$(rel "$d/pt_$spp.exr" "$d/ref.exr" beauty)
    pi=$(rel "$d/pt_$spp.exr" "$d/ref.exr" indirect)
    # (independent seeds: the two never agree exactly)
    awk -v b="$pb" -v i="$pi" 'BEGIN { exit !(b > 0 && i > 0) }' ||
      fail "$name: the $spp-spp render equals the reference (beauty $pb, indirect $pi): no measurement"
    echo "$name,$spp,$secs,$pb,$pi" >>"$ptcsv"
  done

  # One point: sweep name, its value, precompute args (beyond BASE overrides), K.
  point() {
    local sweep=$1 value=$2 args=$3 K=$4 key
    key=$(echo "$args" | tr -c 'a-z0-9' '_')
    local x=$d/p_$key.xfer
    if [ ! -s "$x" ] || [ ! -s "$x.seconds" ]; then
      local t0 t1
      t0=$(date +%s.%N)
      # shellcheck disable=SC2086
      "$R" -q precompute "$scene" -o "$x" $args --coeffs 0 --coeffs-m 0 $size >/dev/null 2>"$x.log"
      t1=$(date +%s.%N)
      echo "$t1 - $t0" | bc >"$x.seconds"
    fi
    "$R" info "$x" --coeffs "$K" --coeffs-m $KM --json >"$d/info.json"
    local mib bytes
    bytes=$(jget "$d/info.json" bytes)
    number "$bytes" || fail "$d/info.json: no bytes"
    number "$(cat "$x.seconds")" || fail "$x.seconds: not a time"
    mib=$(echo "$bytes / 1048576" | bc -l)
    "$R" -q render "$scene" --transfer "$x" -o "$d/k.exr" --device cpu --coeffs "$K" --coeffs-m $KM $size --no-png 2>/dev/null
    "$R" -q render "$scene" --transfer "$x" -o "$d/all.exr" --device cpu $size --no-png 2>/dev/null
    "$R" -q bench "$scene" --transfer "$x" --coeffs "$K" --coeffs-m $KM --lights "$lights" --frames $FRAMES \
      --cpu-frames $CPU_FRAMES $size --json "$d/bench.json" >"$d/bench_$key.txt"
    local b=$d/bench.json gdev g k vals=""
    gdev=$(sed -nE 's/.*"gpu_device": "([^"(]*[^ (]).*/\1/p' "$b")
    g=""
    local v
    for k in gpu_frame_ms gpu_direct_ms gpu_m_ms gpu_m_bound_ms gpu_f_ms gpu_f_bound_ms gpu_bandwidth_gbs \
             cpu_frame_ms cpu_direct_ms cpu_m_ms cpu_m_bound_ms cpu_f_ms cpu_f_bound_ms cpu_bandwidth_gbs; do
      v=$(jget "$b" $k)
      # The CPU timings always; the GPU's where the bench found a device (then all of them).
      case $k in gpu_*) [ -z "$gdev" ] && [ -z "$v" ] || number "$v" || fail "$b: $k: '$v' is not a number (GPU device '$gdev')" ;;
                 *) number "$v" || fail "$b: $k: '$v' is not a number" ;; esac
      g="$g${g:+,}$v"
    done
    for k in --gather --paths --bounces --view-spp; do
      v=$(echo " $args " | sed -nE "s/.* $k ([0-9]+) .*/\1/p")
      number "$v" || fail "point $sweep=$value: no $k in '$args'"
      vals="$vals${vals:+,}$v"
    done
    local kb ki ub ui
    kb=$(rel "$d/k.exr" "$d/ref.exr" beauty)
    ki=$(rel "$d/k.exr" "$d/ref.exr" indirect)
    ub=$(rel "$d/k.exr" "$d/all.exr" beauty)
    ui=$(rel "$d/k.exr" "$d/all.exr" indirect)
    local ri ru  # the bias: indirect mean ratios (truncation's: against the uncompressed frame)
    ri=$(ratio "$d/k.exr" "$d/ref.exr" indirect)
    ru=$(ratio "$d/k.exr" "$d/all.exr" indirect)
    awk -v b="$kb" 'BEGIN { exit !(b > 0 && b < 0.9) }' ||
      fail "$name $sweep=$value: the relit frame's beauty relRMSE $kb against the reference is not in (0, 0.9): not an image of the scene (a black frame is 1)"
    echo "$name,$sweep,$value,$K,$vals,$(cat "$x.seconds"),$(printf '%.3f' "$mib"),$gdev,$g,$kb,$ki,$ub,$ui,$ri,$ru" >>"$points"
    echo "  $name $sweep=$value done" >&2
  }
  with() { echo " $BASE " | sed -E "s/ $1 [0-9]+ / $1 $2 /; s/^ //; s/ $//"; }  # BASE, one flag replaced
  for K in $KS; do point K "$K" "$BASE" "$K"; done
  for g in $GATHERS; do point gather "$g" "$(with --gather "$g")" $BASE_K; done
  for p in $PATHS; do point paths "$p" "$(with --paths "$p")" $BASE_K; done
  for b in $BOUNCES; do point bounces "$b" "$(with --bounces "$b")" $BASE_K; done
  for v in $VSPP; do point view_spp "$v" "$(with --view-spp "$v")" $BASE_K; done
  # Transfers are large at K = all; keep only their timings.
  [ "${KEEP_XFER:-0}" = 1 ] || rm -f "$d"/p_*.xfer
done

if python3 -c 'import matplotlib' 2>/dev/null; then
  python3 bench/plot.py "$OUT"
else
  echo "note: plots and summary skipped: bench/plot.py needs Python 3 with matplotlib (pip install matplotlib)"
fi
echo "wrote $points, $ptcsv"
