#!/usr/bin/env bash
# Environment lighting (issue 27): relit environment frames (SH PRT) against the path-traced
# reference, with the time each step takes, over scene classes and maps.
#
#   bench/env.sh --quick    harness smoke test: tiny films, two scenes, two maps, order 3 (also a
#                           ctest; ~30 s on 2 cores, nearly all of it process start-up)
#   bench/env.sh            full: 160x120 films (the glossy spheres 160x100), references at
#                           REF_SPP=1024, transfers at ENV_PATHS=1024; ~15-20 min on 2 cores
#   ORDERS="3 6" MAPS="sun interior" SCENES="lambert spheres" ...   a subset
#
# Scene classes (environment only: no local lights, so beauty = env and every error is the
# environment's): `lambert` (Lambertian spheres and a box on an open Lambertian floor),
# `dielectric` (glTF's default dielectric: roughness 0.5, specular 1), `metal` (rough metal
# spheres, roughness 0.5, on a Lambertian floor), `glossy` (Lambertian casters on a glossy
# receiver, roughness 0.15) and `spheres` (scenes/glossy_spheres.json, its lights removed).
# The open scenes are framed so that no pixel sees the sky itself (relit frames show the map's
# SH projection there, the reference the map). Maps: `constant` (1 everywhere), `sky` (a linear
# gradient), `sun` (the sky plus a 3-degree disc of radiance 400 at 40 degrees elevation: about
# three quarters of the irradiance facing it, in luminance), made by relight_make_env; and
# Debian blender-data's CC0 maps `courtyard`, `interior`, `sunset`
# (/usr/share/blender/datafiles/studiolights/world, 1024x512; their few small negative values
# are set to 0: relight refuses them).
#
# Per scene and SH order (ORDERS, default 3 4 6 8) one precompute (its environment part timed
# from relight's own line; the transfer does not depend on the map), then per map a render
# (CPU path) compared with a reference of seed 11 in env.R/G/B (and beauty): relRMSE per
# pixel and on 2x2 and 4x4 block means (relight_make_env blocks; the blocks average the
# reference's noise down), and the mean ratio (bias). A second reference (seed 13,
# NOISE_SPP) gives the reference's own noise: their difference has variance
# s^2 (1/n_ref + 1/n_noise), so the reference's relRMSE is diff / sqrt(n_ref/n_noise + 1).
# Frame times come from relight_env_frames (median of FRAMES frames through FrameEngine, the
# map turned every frame: nothing cached), CPU and GPU path (lavapipe where there is no GPU),
# at the bench film and, for the Lambertian scene, at 640x480 (FRAME640=0 skips it). The
# irradiance preview (9 coefficients, unshadowed: for diffuse surfaces) is compared too, on
# the Lambertian scene (`relight render --env-mode irradiance`; where relight has no such option
# yet, relight_env_frames --out renders the same FrameEngine frame).
#
# Writes $OUT/env.csv, $OUT/env.md (printed) and $OUT/frames.csv. Outputs are reused only when
# $OUT/inputs.key matches (binaries, this script, settings); the quick run starts from nothing.
# Fails on a failed step, a metric that is not a number, two references that agree exactly
# (they measure nothing), or a relit frame with env relRMSE outside (0, 1) or a mean ratio
# outside (0.5, 2) (a black frame is relRMSE 1).
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/env.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
R=${RELIGHT:-build/src/app/relight}
build=$(dirname "$R")/../..
MAKE_ENV=${MAKE_ENV:-$build/bench/relight_make_env}
ENV_FRAMES=${ENV_FRAMES:-$build/bench/relight_env_frames}
WORLD=${WORLD:-/usr/share/blender/datafiles/studiolights/world}
quick=0
[ "${1:-}" = "--quick" ] && quick=1
if [ $quick = 1 ]; then
  OUT=${OUT:-bench/out/env-quick}; W=32; H=24; REF_SPP=32; NOISE_SPP=16; ENV_PATHS=16; BOUNCES=4
  ORDERS=${ORDERS:-3}; MAPS=${MAPS:-"sun interior"}; SCENES=${SCENES:-"lambert spheres"}; MAP_W=128; FRAMES=3
  FRAME640=0
else
  OUT=${OUT:-bench/out/env}; W=${W:-160}; H=${H:-120}; REF_SPP=${REF_SPP:-1024}; NOISE_SPP=${NOISE_SPP:-128}
  ENV_PATHS=${ENV_PATHS:-1024}; BOUNCES=${BOUNCES:-16}; ORDERS=${ORDERS:-"3 4 6 8"}
  MAPS=${MAPS:-"constant sky sun courtyard interior sunset"}; MAP_W=512; FRAMES=${FRAMES:-20}
  FRAME640=${FRAME640:-1}
fi
SCENES=${SCENES:-"lambert dielectric metal glossy spheres"}
for x in "$R" "$MAKE_ENV" "$ENV_FRAMES"; do
  [ -x "$x" ] || { echo "bench/env.sh: $x: not an executable (set RELIGHT, MAKE_ENV, ENV_FRAMES)" >&2; exit 2; }
done
mkdir -p "$OUT"
clean() { rm -rf "$OUT"/maps "$OUT"/scenes "$OUT"/xfer "$OUT"/img "$OUT"/log "$OUT"/*.csv "$OUT"/env.md "$OUT"/inputs.key; }
key=$( { sha256sum "$R" "$MAKE_ENV" "$ENV_FRAMES" bench/env.sh scenes/glossy_spheres.json | cut -d' ' -f1
         echo "W=$W H=$H REF_SPP=$REF_SPP NOISE_SPP=$NOISE_SPP ENV_PATHS=$ENV_PATHS BOUNCES=$BOUNCES MAP_W=$MAP_W"; } |
       sha256sum | cut -d' ' -f1)
if [ $quick = 1 ]; then
  clean
elif [ "$(cat "$OUT/inputs.key" 2>/dev/null || true)" != "$key" ]; then
  [ ! -e "$OUT/img" ] || echo "note: $OUT holds outputs of other binaries or settings: removed, remade"
  clean
fi
echo "$key" >"$OUT/inputs.key"
mkdir -p "$OUT"/maps "$OUT"/scenes "$OUT"/xfer "$OUT"/img "$OUT"/log
now() { date +%s.%N; }
since() { echo "$(now) - $1" | bc; }
num() {  # num VALUE WHAT: VALUE when it is a number, else the run fails naming WHAT
  [[ $1 =~ ^-?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] || { echo "bench/env.sh: $2: not a number: '$1'" >&2; return 1; }
  echo "$1"
}

# --- Maps -------------------------------------------------------------------------------------
map_notes=""
for m in $MAPS; do
  f="$OUT/maps/$m.exr"
  case $m in
    constant | sky | sun) [ -s "$f" ] || "$MAKE_ENV" "$m" "$f" $MAP_W $((MAP_W / 2)) ;;
    *)
      [ -s "$WORLD/$m.exr" ] || { echo "bench/env.sh: $WORLD/$m.exr: missing (apt-get install blender-data; scripts/bootstrap.sh)" >&2; exit 2; }
      [ -s "$f" ] || "$MAKE_ENV" clean "$WORLD/$m.exr" "$f" >"$OUT/log/map_$m.txt"
      map_notes="$map_notes; $m: $(sed "s/, 0 non-finite//" "$OUT/log/map_$m.txt")" ;;
  esac
done

# --- Scenes: one file per scene and map (the transfer is the same for every map) ---------------
open_scene() {  # open_scene FLOOR_MATERIAL SPHERE_MATERIALS(3) BOX_MATERIAL: an open floor, framed without sky
  cat <<EOF
{
  "camera": { "position": [0.0, 2.4, 3.6], "target": [0.0, 0.35, 0.0], "fov": 40 },
  "film": { "width": $W, "height": $H, "spp": 16 },
  "materials": {
    $1,
    $2,
    $3
  },
  "geometry": [
    { "shape": "quad", "material": "floor", "corners": [[-40, 0, -40], [-40, 0, 40], [40, 0, 40], [40, 0, -40]] },
    { "shape": "sphere", "center": [-0.9, 0.5, 0.0], "radius": 0.5, "segments": 64, "material": "a" },
    { "shape": "sphere", "center": [0.3, 0.35, 0.55], "radius": 0.35, "segments": 64, "material": "b" },
    { "shape": "sphere", "center": [0.95, 0.45, -0.55], "radius": 0.45, "segments": 64, "material": "c" },
    { "shape": "box", "min": [-0.35, 0.0, -1.3], "max": [0.15, 0.8, -0.8], "material": "box" }
  ],
  "environment": { "file": "MAP" }
}
EOF
}
lam='"specular": 0'
declare -A template
template[lambert]=$(open_scene "\"floor\": { \"baseColor\": [0.5, 0.5, 0.5], $lam }" \
  "\"a\": { \"baseColor\": [0.8, 0.3, 0.2], $lam }, \"b\": { \"baseColor\": [0.3, 0.7, 0.3], $lam }" \
  "\"c\": { \"baseColor\": [0.25, 0.35, 0.8], $lam }, \"box\": { \"baseColor\": [0.7, 0.7, 0.6], $lam }")
template[dielectric]=$(open_scene '"floor": { "baseColor": [0.5, 0.5, 0.5] }' \
  '"a": { "baseColor": [0.8, 0.3, 0.2] }, "b": { "baseColor": [0.3, 0.7, 0.3] }' \
  '"c": { "baseColor": [0.25, 0.35, 0.8] }, "box": { "baseColor": [0.7, 0.7, 0.6] }')
template[metal]=$(open_scene "\"floor\": { \"baseColor\": [0.5, 0.5, 0.5], $lam }" \
  '"a": { "baseColor": [1.0, 0.77, 0.34], "metallic": 1, "roughness": 0.5 }, "b": { "baseColor": [0.95, 0.64, 0.54], "metallic": 1, "roughness": 0.5 }' \
  "\"c\": { \"baseColor\": [0.91, 0.92, 0.92], \"metallic\": 1, \"roughness\": 0.5 }, \"box\": { \"baseColor\": [0.7, 0.7, 0.6], $lam }")
template[glossy]=$(open_scene '"floor": { "baseColor": [0.3, 0.3, 0.3], "roughness": 0.15, "specular": 1 }' \
  "\"a\": { \"baseColor\": [0.8, 0.3, 0.2], $lam }, \"b\": { \"baseColor\": [0.3, 0.7, 0.3], $lam }" \
  "\"c\": { \"baseColor\": [0.25, 0.35, 0.8], $lam }, \"box\": { \"baseColor\": [0.7, 0.7, 0.6], $lam }")
# scenes/glossy_spheres.json, its lights removed and an environment added (its wall and floor
# fill the frame), at its film's aspect ratio.
template[spheres]=$(python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
s.pop("lights", None)
s["environment"] = {"file": "MAP"}
print(json.dumps(s, indent=1))' scenes/glossy_spheres.json)
maps=$(cd "$OUT/maps" && pwd)  # (scene files name their map by absolute path)
declare -A film=([spheres]="--width $W --height $((W * 5 / 8))")
for s in $SCENES; do
  [ -n "${template[$s]:-}" ] || { echo "bench/env.sh: unknown scene class '$s'" >&2; exit 2; }
  film[$s]=${film[$s]:-"--width $W --height $H"}
  for m in $MAPS; do
    sed "s#\"MAP\"#\"$maps/$m.exr\"#" <<<"${template[$s]}" >"$OUT/scenes/${s}_$m.json"
  done
done
first_map=${MAPS%% *}
# The irradiance preview's frames: `relight render --env-mode irradiance` where it exists, else
# relight_env_frames --out (the same FrameEngine frame).
render_irr=0
"$R" render --help | grep -q -- --env-mode && render_irr=1

compare() {  # compare TEST REF CHANNELS FIELD...: the fields (finite numbers, or the run fails), comma-separated
  local json v f out=""
  json=$("$R" compare "$1" "$2" --channels "$3" --json --failrelative 1e300)
  for f in "${@:4}"; do
    v=$(num "$(sed -nE "s/.*\"$f\": *([-+0-9.eE]+)[,}].*/\1/p" <<<"$json")" "compare $1 $2 $3 $f")
    out="$out${out:+,}$v"
  done
  echo "$out"
}
blocks() {  # blocks IMG: IMG_b2.exr and IMG_b4.exr, its 2x2 and 4x4 block means, beside it
  [ -s "${1%.exr}_b4.exr" ] || "$MAKE_ENV" blocks "$1" 2 4
}
errors() {  # errors TEST REF: env relRMSE per pixel, 2x2, 4x4; mean ratio; beauty relRMSE
  local env=env.R,env.G,env.B px
  blocks "$1"
  blocks "$2"
  px=$(compare "$1" "$2" $env relrmse mean_ratio)
  echo "${px%,*},$(compare "${1%.exr}_b2.exr" "${2%.exr}_b2.exr" $env relrmse)" \
    "$(compare "${1%.exr}_b4.exr" "${2%.exr}_b4.exr" $env relrmse),${px#*,},$(compare "$1" "$2" beauty relrmse)" | tr ' ' ,
}
frame_ms() {  # frame_ms SCENE XFER DEVICE [MODE]: median frame ms from relight_env_frames
  local line
  line=$("$ENV_FRAMES" "$1" "$2" --device "$3" --mode "${4:-prt}" --frames $FRAMES 2>"$OUT/log/frames.err") ||
    { cat "$OUT/log/frames.err" >&2; return 1; }
  echo "$line" >>"$OUT/log/frames.txt"
  num "$(sed -nE 's/.*median ([0-9.]+) ms.*/\1/p' <<<"$line")" "relight_env_frames $1 $3: $line"
}

# --- References (two independent ones per scene and map) --------------------------------------
refs="$OUT/refs.csv"
[ -s "$refs" ] || echo "scene,map,ref_s,noise_px,noise_b2,noise_b4" >"$refs"
scale=$(echo "sqrt($REF_SPP / $NOISE_SPP + 1)" | bc -l)
for s in $SCENES; do
  for m in $MAPS; do
    grep -q "^$s,$m," "$refs" && continue
    sc="$OUT/scenes/${s}_$m.json" ref="$OUT/img/ref_${s}_$m.exr" noise="$OUT/img/noise_${s}_$m.exr"
    t0=$(now)
    "$R" -q reference "$sc" -o "$ref" --spp $REF_SPP --seed 11 --max-bounces $BOUNCES --no-png ${film[$s]} \
      >"$OUT/log/ref_${s}_$m.txt" 2>&1 || { cat "$OUT/log/ref_${s}_$m.txt" >&2; exit 1; }
    tr=$(since "$t0")
    "$R" -q reference "$sc" -o "$noise" --spp $NOISE_SPP --seed 13 --max-bounces $BOUNCES --no-png ${film[$s]} \
      >"$OUT/log/noise_${s}_$m.txt" 2>&1 || { cat "$OUT/log/noise_${s}_$m.txt" >&2; exit 1; }
    IFS=, read -r d1 d2 d4 _ _ <<<"$(errors "$noise" "$ref")"
    awk -v d="$d1" 'BEGIN { exit !(d > 0) }' ||
      { echo "bench/env.sh: FAILED: $s $m: two references of independent seeds agree exactly: no measurement" >&2; exit 1; }
    echo "$s,$m,$tr,$(echo "$d1 / $scale" | bc -l),$(echo "$d2 / $scale" | bc -l),$(echo "$d4 / $scale" | bc -l)" >>"$refs"
  done
done

# --- Transfers, frames, renders ---------------------------------------------------------------
csv="$OUT/env.csv"
[ -s "$csv" ] || echo "scene,map,order,precompute_env_s,precompute_s,xfer_mib,frame_cpu_ms,frame_gpu_ms,env_px,env_b2,env_b4,mean_ratio,beauty_px" >"$csv"
nmaps=$(wc -w <<<"$MAPS")
for s in $SCENES; do
  for n in $ORDERS irr; do
    [ $n = irr ] && [ $s != lambert ] && continue
    # (a run stopped inside this scene and order is redone from its precompute's outputs)
    [ "$(grep -c "^$s,[^,]*,$n," "$csv")" = "$nmaps" ] && continue
    sed -i "/^$s,[^,]*,$n,/d" "$csv"
    if [ $n = irr ]; then  # the preview needs no environment transfer; it reuses the lowest order's
      xfer="$OUT/xfer/${s}_${ORDERS%% *}.xfer" pe=0 pt=0 mib=0
    else
      xfer="$OUT/xfer/${s}_$n.xfer" log="$OUT/log/pre_${s}_$n.txt"
      if [ ! -s "$xfer.seconds" ]; then
        t0=$(now)
        "$R" -q precompute "$OUT/scenes/${s}_$first_map.json" -o "$xfer" ${film[$s]} --gather 64 --paths 1 \
          --gather-paths 1 --env-order $n --env-paths $ENV_PATHS --env-bounces $BOUNCES >"$log" 2>&1 ||
          { cat "$log" >&2; exit 1; }
        since "$t0" >"$xfer.seconds"
      fi
      pt=$(cat "$xfer.seconds")
      pe=$(num "$(sed -nE 's/^precompute: environment SH order [0-9]+, [0-9]+ pixels ([0-9.]+) s.*/\1/p' "$log")" \
        "$log: the environment part's time")
      mib=$(num "$("$R" info "$xfer" | sed -nE 's/^environment: .*, ([0-9.]+) MiB$/\1/p')" "relight info $xfer: the environment's size")
    fi
    mode=prt
    [ $n = irr ] && mode=irradiance
    fc=$(frame_ms "$OUT/scenes/${s}_$first_map.json" "$xfer" cpu $mode)
    fg=$(frame_ms "$OUT/scenes/${s}_$first_map.json" "$xfer" gpu $mode)
    env_mode=""
    [ $render_irr = 1 ] && env_mode="--env-mode $mode"
    for m in $MAPS; do
      out="$OUT/img/${s}_${m}_$n.exr" log="$OUT/log/render_${s}_${m}_$n.txt"
      if [ $n = irr ] && [ $render_irr = 0 ]; then
        "$ENV_FRAMES" "$OUT/scenes/${s}_$m.json" "$xfer" --mode irradiance --frames 1 --out "$out" >"$log" 2>&1 ||
          { cat "$log" >&2; exit 1; }
      else
        "$R" -q render "$OUT/scenes/${s}_$m.json" --transfer "$xfer" -o "$out" --device cpu --no-png $env_mode \
          >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
      fi
      echo "$s,$m,$n,$pe,$pt,$mib,$fc,$fg,$(errors "$out" "$OUT/img/ref_${s}_$m.exr")" >>"$csv"
    done
  done
done
bad=$(awk -F, 'NR > 1 && !($9 > 0 && $9 < 1 && $12 > 0.5 && $12 < 2) { printf "%s %s order %s: env relRMSE %s, mean ratio %s\n", $1, $2, $3, $9, $12 }' "$csv")
[ -z "$bad" ] || { echo "$bad" >&2; echo "bench/env.sh: FAILED: relit frames that are not images of the scene" >&2; exit 1; }

# --- Frame times at 640x480 (the Lambertian scene; transfers made with few paths: timing only) --
frames="$OUT/frames.csv"
if [ "$FRAME640" = 1 ] && [ ! -s "$frames" ]; then
  echo "order,xfer_mib,frame_cpu_ms,frame_gpu_ms" >"$frames.tmp"
  for n in $ORDERS irr; do
    o=${n/irr/${ORDERS%% *}} x="$OUT/xfer/lambert640_${n/irr/${ORDERS%% *}}.xfer" log="$OUT/log/pre_lambert640_$n.txt"
    if [ ! -s "$x" ]; then
      "$R" -q precompute "$OUT/scenes/lambert_$first_map.json" -o "$x" --width 640 --height 480 --gather 64 \
        --paths 1 --gather-paths 1 --env-order $o --env-paths 4 --env-bounces 1 >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
    fi
    mib=$(num "$("$R" info "$x" | sed -nE 's/^environment: .*, ([0-9.]+) MiB$/\1/p')" "relight info $x: the environment's size")
    mode=prt
    [ $n = irr ] && mode=irradiance mib=0
    echo "$n,$mib,$(frame_ms "$OUT/scenes/lambert_$first_map.json" "$x" cpu $mode),$(frame_ms "$OUT/scenes/lambert_$first_map.json" "$x" gpu $mode)" >>"$frames.tmp"
  done
  mv "$frames.tmp" "$frames"
fi

# --- Report -----------------------------------------------------------------------------------
gpu_name=$(sed -nE 's/^env frames: gpu: (.*), (prt|irradiance), .*/\1/p' "$OUT/log/frames.txt" | head -1)
{
  echo "# Environment PRT against the path-traced reference"
  echo
  echo "Films ${W}x${H} (spheres ${W}x$((W * 5 / 8))); references ${REF_SPP} spp (seed 11), noise references"
  echo "${NOISE_SPP} spp (seed 13); transfers ${ENV_PATHS} paths/pixel; ${BOUNCES} bounces in both; machine:"
  echo "$(sed -nE 's/^model name\s*: //p' /proc/cpuinfo | head -1), $(nproc) cores; GPU path: ${gpu_name:-?}."
  echo "Real maps as read${map_notes:+ (what relight_make_env clean changed)$map_notes}."
  echo "Scenes have no local lights: beauty = env (the beauty column checks it). Order \`irr\` is the"
  echo "irradiance preview (9 coefficients, no shadows or interreflections; \`relight render\`"
  echo "$([ $render_irr = 1 ] && echo "--env-mode irradiance" || echo "no --env-mode option yet: rendered through relight_env_frames")). Frame times: median of ${FRAMES} frames through"
  echo "FrameEngine, the map turned each frame, at the film above. relRMSE over env.R/G/B: per pixel, on 2x2"
  echo "and 4x4 block means; 'noise' is the reference's own relRMSE at the same scale; the last"
  echo "column removes it in quadrature from the 4x4 error: sqrt(e^2 - noise^2)."
  echo
  echo "Summary: env relRMSE on 4x4 blocks per SH order (\`irr\`: the irradiance preview), and the reference's own"
  echo "noise at that scale:"
  echo
  echo "| scene | map | $(for n in $ORDERS; do printf 'order %s | ' $n; done)irr | ref noise |"
  echo "|---|---|$(for n in $ORDERS irr; do printf -- '---|'; done)---|"
  for s in $SCENES; do
    for m in $MAPS; do
      row="| $s | $m |"
      for n in $ORDERS irr; do
        e=$(awk -F, -v s=$s -v m=$m -v n=$n '$1 == s && $2 == m && $3 == n { printf "%.4f", $11 }' "$csv")
        row="$row ${e:--} |"
      done
      echo "$row $(awk -F, -v s=$s -v m=$m '$1 == s && $2 == m { printf "%.4f", $6 }' "$refs") |"
    done
  done
  echo
  echo "All of it:"
  echo
  echo "| scene | map | order | precompute env s | env MiB | frame CPU ms | frame GPU ms | relRMSE px | 2x2 | 4x4 | mean ratio | beauty px | ref s | noise px | noise 4x4 | 4x4 noise removed |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
  tail -n +2 "$csv" | while IFS=, read -r s m n pe pt mib fc fg e1 e2 e4 mr b1; do
    IFS=, read -r _ _ tr n1 _ n4 <<<"$(grep "^$s,$m," "$refs")"
    printf '| %s | %s | %s | %.2f | %.2f | %.3f | %.3f | %.4f | %.4f | %.4f | %.4f | %.4f | %.1f | %.4f | %.4f | %s |\n' \
      "$s" "$m" "$n" "$pe" "$mib" "$fc" "$fg" "$e1" "$e2" "$e4" "$mr" "$b1" "$tr" "$n1" "$n4" \
      "$(awk -v e="$e4" -v z="$n4" 'BEGIN { d = e * e - z * z; printf "%.4f", (d > 0 ? sqrt(d) : 0) }')"
  done
  if [ -s "$frames" ]; then
    echo
    echo "Frame times at 640x480, the Lambertian scene (median of ${FRAMES}; uncompressed transfer: CPCA is not in the frame engine):"
    echo
    echo "| order | env MiB | frame CPU ms | frame GPU ms |"
    echo "|---|---|---|---|"
    tail -n +2 "$frames" | while IFS=, read -r n mib fc fg; do printf '| %s | %s | %.3f | %.3f |\n' "$n" "$mib" "$fc" "$fg"; done
  fi
} >"$OUT/env.md"
cat "$OUT/env.md"
