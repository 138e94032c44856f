#!/usr/bin/env bash
# Environment PRT accuracy benchmark (issue 27, "How it is judged"): the relit environment frame
# against the path-traced reference at SH orders 3, 5, 8 and 10 and, on the order-8 transfer,
# with CPCA at three settings; on the Cornell box open to a sky and on the glossy spheres, under
# two real maps. Per point: transfer size, frame time, beauty relRMSE (per pixel and on 2x2
# block means) and the mean ratio.
#
#   bench/env_accuracy.sh                  ~15 min on 2 cores (defaults below)
#   ORDERS="3 8" CPCA="64x8" MAPS=interior SCENES=cornell ...    a subset
#
# Scenes (bench/scenes/; no local lights, so beauty = env): `cornell` (cornell_open.json: the
# Cornell box's floor, back and side walls and blocks, no ceiling; the walls raised to 1 m and
# brought 0.1 m forward so that no pixel of the box's own camera sees the sky: relit frames show
# the map's SH projection there, the reference the map itself; square film) and `spheres`
# (glossy_spheres_env.json: scenes/glossy_spheres.json, lights removed, an environment added;
# its film's 8:5); and, for the issue's diffuse target, `lambert` (lambert_open.json: bench/env.sh's
# Lambertian spheres and box on an open floor, framed without sky; 4:3). Maps: blender-data's `interior` and `courtyard`
# (/usr/share/blender/datafiles/studiolights/world; relight clamps their tiny negative texels).
#
# Per scene and order one precompute (the transfer does not depend on the map); CPCA transfers
# are the order-CPCA_ORDER transfer recompressed (`relight merge --env-cpca`, no new paths).
# Per map: `relight render --device cpu` against a reference (seed 11, REF_SPP) in beauty:
# relRMSE per pixel and on 2x2 block means (relight_make_env blocks), mean ratio. A second
# reference (seed 13, NOISE_SPP) gives the reference's own noise: their difference has
# variance s^2 (1/n_ref + 1/n_noise), so the reference's relRMSE is diff / sqrt(n_ref/n_noise + 1).
# Frame times: relight_env_frames (median of FRAMES frames through FrameEngine, the map turned
# each frame) at the bench film, CPU and GPU path; and at 640x480 for the Cornell box
# (ORDERS640; at CPCA_ORDER also with CPCA640; transfers of few paths, for timing only) through
# `relight bench --lights 1`: the GPU's "environment turned, lights unchanged" line (the
# window's frame: the local light's part cached) and the CPU's "environment PRT" line.
#
# Writes $OUT/env_accuracy.md (printed), $OUT/points.csv, $OUT/refs.csv, $OUT/frames640.csv.
# Outputs are reused when $OUT/inputs.key matches (binaries, settings; after editing this
# script, remove $OUT). Fails on a failed step, a metric that is not a number, two references
# that agree exactly, or a relit frame with relRMSE outside (0, 1) or a mean ratio outside (0.5, 2).
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/env_accuracy.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
R=${RELIGHT:-build/src/app/relight}
build=$(dirname "$R")/../..
MAKE_ENV=${MAKE_ENV:-$build/bench/relight_make_env}
ENV_FRAMES=${ENV_FRAMES:-$build/bench/relight_env_frames}
WORLD=${WORLD:-/usr/share/blender/datafiles/studiolights/world}
OUT=${OUT:-bench/out/env-accuracy}
SCENES=${SCENES:-"cornell spheres lambert"}
MAPS=${MAPS:-"interior courtyard"}
ORDERS=${ORDERS:-"3 5 8 10"}
CPCA=${CPCA:-"16x4 64x8 256x16"}
CPCA_ORDER=${CPCA_ORDER:-8}
W=${W:-160}                # spheres: W x W*5/8; cornell: CW x CW
CW=${CW:-128}
REF_SPP=${REF_SPP:-1024}
NOISE_SPP=${NOISE_SPP:-128}
ENV_PATHS=${ENV_PATHS:-512}
BOUNCES=${BOUNCES:-16}
FRAMES=${FRAMES:-9}
ORDERS640=${ORDERS640:-"3 5 8 10"}
CPCA640=${CPCA640:-64x8}
for x in "$R" "$MAKE_ENV" "$ENV_FRAMES"; do
  [ -x "$x" ] || { echo "bench/env_accuracy.sh: $x: not an executable (set RELIGHT, MAKE_ENV, ENV_FRAMES)" >&2; exit 2; }
done
for m in $MAPS; do
  [ -s "$WORLD/$m.exr" ] || { echo "bench/env_accuracy.sh: $WORLD/$m.exr: missing (apt-get install blender-data)" >&2; exit 2; }
done
mkdir -p "$OUT"
key=$( { sha256sum "$R" "$MAKE_ENV" "$ENV_FRAMES" bench/scenes/cornell_open.json bench/scenes/cornell_blocks.obj \
           bench/scenes/glossy_spheres_env.json bench/scenes/lambert_open.json | cut -d' ' -f1
         echo "W=$W CW=$CW REF_SPP=$REF_SPP NOISE_SPP=$NOISE_SPP ENV_PATHS=$ENV_PATHS BOUNCES=$BOUNCES"; } |
       sha256sum | cut -d' ' -f1)
if [ "$(cat "$OUT/inputs.key" 2>/dev/null || true)" != "$key" ]; then
  [ ! -e "$OUT/img" ] || echo "note: $OUT holds outputs of other binaries or settings: removed, remade"
  rm -rf "$OUT"/scenes "$OUT"/xfer "$OUT"/img "$OUT"/log "$OUT"/*.csv "$OUT"/env_accuracy.md
fi
echo "$key" >"$OUT/inputs.key"
mkdir -p "$OUT"/scenes "$OUT"/xfer "$OUT"/img "$OUT"/log
num() {  # num VALUE WHAT: VALUE when it is a number, else the run fails naming WHAT
  [[ $1 =~ ^-?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$ ]] || { echo "bench/env_accuracy.sh: $2: not a number: '$1'" >&2; return 1; }
  echo "$1"
}
run() {  # run LOG CMD...: CMD with its output in LOG, shown when it fails
  local log=$1
  shift
  nice -n 10 "$@" >"$log" 2>&1 || { cat "$log" >&2; echo "bench/env_accuracy.sh: failed: $*" >&2; return 1; }
}

# --- Scenes: one file per scene and map, geometry paths made absolute -------------------------
declare -A src=([cornell]=bench/scenes/cornell_open.json [spheres]=bench/scenes/glossy_spheres_env.json
  [lambert]=bench/scenes/lambert_open.json)
declare -A film=([cornell]="--width $CW --height $CW" [spheres]="--width $W --height $((W * 5 / 8))"
  [lambert]="--width $W --height $((W * 3 / 4))")
for s in $(tr ' ' '\n' <<<"$SCENES cornell" | sort -u); do  # (the 640x480 frames use cornell)
  [ -n "${src[$s]:-}" ] || { echo "bench/env_accuracy.sh: unknown scene '$s' (cornell, spheres, lambert)" >&2; exit 2; }
  for m in $MAPS; do
    python3 - "${src[$s]}" "$WORLD/$m.exr" "$OUT/scenes/${s}_$m.json" <<'EOF'
import json, os, sys
src, env, out = sys.argv[1:]
s = json.load(open(src))
base = os.path.dirname(os.path.abspath(src))
for g in s["geometry"]:
    if "file" in g:
        g["file"] = os.path.join(base, g["file"])
s["environment"]["file"] = env
json.dump(s, open(out, "w"), indent=1)
EOF
  done
done
first_map=${MAPS%% *}

compare() {  # compare TEST REF FIELD...: the beauty fields (finite numbers, or the run fails), comma-separated
  local json v f out=""
  json=$("$R" compare "$1" "$2" --channels beauty --json --failrelative 1e300)
  for f in "${@:3}"; do
    v=$(num "$(sed -nE "s/.*\"$f\": *([-+0-9.eE]+)[,}].*/\1/p" <<<"$json")" "compare $1 $2 $f")
    out="$out${out:+,}$v"
  done
  echo "$out"
}
errors() {  # errors TEST REF: beauty relRMSE per pixel, on 2x2 blocks; mean ratio
  local px
  [ -s "${1%.exr}_b2.exr" ] || "$MAKE_ENV" blocks "$1" 2 >/dev/null
  [ -s "${2%.exr}_b2.exr" ] || "$MAKE_ENV" blocks "$2" 2 >/dev/null
  px=$(compare "$1" "$2" relrmse mean_ratio)
  echo "${px%,*},$(compare "${1%.exr}_b2.exr" "${2%.exr}_b2.exr" relrmse),${px#*,}"
}
frame_ms() {  # frame_ms SCENE XFER DEVICE: median frame ms (relight_env_frames)
  local line
  line=$(nice -n 10 "$ENV_FRAMES" "$1" "$2" --device "$3" --frames $FRAMES 2>"$OUT/log/frames.err") ||
    { cat "$OUT/log/frames.err" >&2; return 1; }
  echo "$line" >>"$OUT/log/frames.txt"
  num "$(sed -nE 's/.*median ([0-9.]+) ms.*/\1/p' <<<"$line")" "relight_env_frames $1 $3: $line"
}
env_mib() {  # env_mib XFER: the environment part's size (uncompressed or CPCA)
  local info
  info=$("$R" info "$1")
  if grep -q '^environment CPCA:' <<<"$info"; then
    num "$(sed -nE 's/^environment CPCA: .*, ([0-9.]+) MiB$/\1/p' <<<"$info")" "relight info $1: the CPCA size"
  else
    num "$(sed -nE 's/^environment: .*, ([0-9.]+) MiB$/\1/p' <<<"$info")" "relight info $1: the environment's size"
  fi
}

# --- References (two independent ones per scene and map) --------------------------------------
refs="$OUT/refs.csv"
[ -s "$refs" ] || echo "scene,map,ref_s,noise_px,noise_b2" >"$refs"
scale=$(echo "sqrt($REF_SPP / $NOISE_SPP + 1)" | bc -l)
for s in $SCENES; do
  for m in $MAPS; do
    grep -q "^$s,$m," "$refs" && continue
    sc="$OUT/scenes/${s}_$m.json" ref="$OUT/img/ref_${s}_$m.exr" noise="$OUT/img/noise_${s}_$m.exr"
    run "$OUT/log/ref_${s}_$m.txt" "$R" reference "$sc" -o "$ref" --spp $REF_SPP --seed 11 --max-bounces $BOUNCES \
      --no-png ${film[$s]}
    tr=$(num "$(sed -nE 's/^reference: .* spp, ([0-9.]+) s,.*/\1/p' "$OUT/log/ref_${s}_$m.txt")" "reference time")
    run "$OUT/log/noise_${s}_$m.txt" "$R" reference "$sc" -o "$noise" --spp $NOISE_SPP --seed 13 \
      --max-bounces $BOUNCES --no-png ${film[$s]}
    e=$(errors "$noise" "$ref")
    IFS=, read -r d1 d2 _ <<<"$e"
    awk -v d="$d1" 'BEGIN { exit !(d > 0) }' ||
      { echo "bench/env_accuracy.sh: FAILED: $s $m: two references of independent seeds agree exactly" >&2; exit 1; }
    echo "$s,$m,$tr,$(echo "$d1 / $scale" | bc -l),$(echo "$d2 / $scale" | bc -l)" >>"$refs"
  done
done

# --- Transfers (orders, then CPCA of one order), frames, renders ------------------------------
csv="$OUT/points.csv"
[ -s "$csv" ] || echo "scene,map,order,cpca,xfer_mib,frame_cpu_ms,frame_gpu_ms,beauty_px,beauty_b2,mean_ratio" >"$csv"
# (Every call below stands alone or in an `if` body: a function called on the right of || or
# inside $(...) as an argument runs with set -e off, so a failure there would not stop the run.)
point() {  # point SCENE ORDER CPCA XFER: its frame times and, per map, its render and errors
  local s=$1 n=$2 c=$3 x=$4 mib fc fg m out e
  mib=$(env_mib "$x")
  fc=$(frame_ms "$OUT/scenes/${s}_$first_map.json" "$x" cpu)
  fg=$(frame_ms "$OUT/scenes/${s}_$first_map.json" "$x" gpu)
  for m in $MAPS; do
    out="$OUT/img/${m}_$(basename "${x%.xfer}").exr"
    run "$OUT/log/render_${m}_$(basename "${x%.xfer}").txt" "$R" render "$OUT/scenes/${s}_$m.json" --transfer "$x" \
      -o "$out" --device cpu --no-png
    e=$(errors "$out" "$OUT/img/ref_${s}_$m.exr")
    echo "$s,$m,$n,$c,$mib,$fc,$fg,$e" >>"$csv"
  done
}
for s in $SCENES; do
  for n in $ORDERS; do
    x="$OUT/xfer/${s}_$n.xfer"
    [ -s "$x" ] || run "$OUT/log/pre_${s}_$n.txt" "$R" precompute "$OUT/scenes/${s}_$first_map.json" -o "$x" \
      ${film[$s]} --gather 512 --paths 16 --gather-paths 8 --env-order $n --env-paths $ENV_PATHS --env-bounces $BOUNCES
    if ! grep -q "^$s,[^,]*,$n,none," "$csv"; then point "$s" "$n" none "$x"; fi
  done
  for c in $CPCA; do
    x0="$OUT/xfer/${s}_$CPCA_ORDER.xfer" x="$OUT/xfer/${s}_${CPCA_ORDER}_$c.xfer"
    [ -s "$x0" ] || { echo "bench/env_accuracy.sh: CPCA needs order $CPCA_ORDER in ORDERS" >&2; exit 2; }
    [ -s "$x" ] || run "$OUT/log/cpca_${s}_$c.txt" "$R" merge -o "$x" --env-cpca "$c" "$x0"
    if ! grep -q "^$s,[^,]*,$CPCA_ORDER,$c," "$csv"; then point "$s" "$CPCA_ORDER" "$c" "$x"; fi
  done
done
bad=$(awk -F, 'NR > 1 && !($9 > 0 && $9 < 1 && $10 > 0.5 && $10 < 2) { printf "%s %s order %s %s: relRMSE %s, mean ratio %s\n", $1, $2, $3, $4, $9, $10 }' "$csv")
[ -z "$bad" ] || { echo "$bad" >&2; echo "bench/env_accuracy.sh: FAILED: relit frames that are not images of the scene" >&2; exit 1; }

# --- Frame times at 640x480 (the open Cornell box; transfers of 4 paths, 1 bounce: timing only) --
f640="$OUT/frames640.csv"
[ -s "$f640" ] || echo "order,cpca,xfer_mib,frame_gpu_ms,frame_cpu_ms" >"$f640"
bench_ms() {  # bench_ms XFER DEVICE PATTERN: the median ms of relight bench's line matching PATTERN
  local log="$OUT/log/bench640_$(basename "${1%.xfer}")_$2.txt" frames=--frames
  [ "$2" = gpu ] || frames=--cpu-frames
  run "$log" "$R" bench "$OUT/scenes/cornell_$first_map.json" --transfer "$1" --device "$2" $frames $FRAMES --lights 1
  num "$(grep -m1 "$3" "$log" | sed -nE 's/.*: ([0-9.]+) ms median.*/\1/p')" "$log: '$3'"
}
for n in $ORDERS640; do
  x0="$OUT/xfer/cornell640_$n.xfer"
  [ -s "$x0" ] || run "$OUT/log/pre_cornell640_$n.txt" "$R" precompute "$OUT/scenes/cornell_$first_map.json" -o "$x0" \
    --width 640 --height 480 --gather 64 --paths 1 --gather-paths 1 --env-order $n --env-paths 4 --env-bounces 1
  cs=none
  [ "$n" != "$CPCA_ORDER" ] || cs="none $CPCA640"  # (CPCA at the CPCA order only: ~100 s a merge here)
  for c in $cs; do
    grep -q "^$n,$c," "$f640" && continue
    x=$x0
    if [ $c != none ]; then
      x="$OUT/xfer/cornell640_${n}_$c.xfer"
      [ -s "$x" ] || run "$OUT/log/cpca_cornell640_${n}_$c.txt" "$R" merge -o "$x" --env-cpca "$c" "$x0"
    fi
    mib=$(env_mib "$x")
    fg=$(bench_ms "$x" gpu 'environment turned')
    fc=$(bench_ms "$x" cpu 'environment PRT')
    echo "$n,$c,$mib,$fg,$fc" >>"$f640"
  done
done

# --- Report -----------------------------------------------------------------------------------
gpu_name=$(sed -nE 's/^env frames: gpu: (.*), (prt|irradiance), .*/\1/p' "$OUT/log/frames.txt" | head -1)
{
  echo "# Environment PRT accuracy: orders and CPCA against the path-traced reference"
  echo
  echo "Films: cornell ${CW}x${CW}, spheres ${W}x$((W * 5 / 8)), lambert ${W}x$((W * 3 / 4)); references ${REF_SPP} spp (seed 11), noise references"
  echo "${NOISE_SPP} spp (seed 13); transfers ${ENV_PATHS} paths/pixel; ${BOUNCES} bounces in both; CPCA on the order-${CPCA_ORDER}"
  echo "transfer (clusters x vectors). Machine: $(sed -nE 's/^model name\s*: //p' /proc/cpuinfo | head -1), $(nproc) cores;"
  echo "GPU path: ${gpu_name:-?}. Frame: median of ${FRAMES} frames through FrameEngine, the map turned each"
  echo "frame, at the film above. Errors in beauty (= env: no local lights): relRMSE per pixel and on 2x2 block"
  echo "means; mean ratio relit / reference."
  echo
  echo "| scene | map | order | CPCA | env MiB | frame CPU ms | frame GPU ms | relRMSE px | relRMSE 2x2 | mean ratio |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  tail -n +2 "$csv" | while IFS=, read -r s m n c mib fc fg e1 e2 mr; do
    printf '| %s | %s | %s | %s | %.2f | %.2f | %.2f | %.2f %% | %.2f %% | %.4f |\n' "$s" "$m" "$n" "${c/none/-}" "$mib" \
      "$fc" "$fg" "$(echo "100 * $e1" | bc -l)" "$(echo "100 * $e2" | bc -l)" "$mr"
  done
  echo
  echo "The references' own noise (relRMSE, from the independent one) and time:"
  echo
  echo "| scene | map | reference s | noise px | noise 2x2 |"
  echo "|---|---|---|---|---|"
  tail -n +2 "$refs" | while IFS=, read -r s m tr n1 n2; do
    printf '| %s | %s | %.1f | %.2f %% | %.2f %% |\n' "$s" "$m" "$tr" "$(echo "100 * $n1" | bc -l)" "$(echo "100 * $n2" | bc -l)"
  done
  echo
  echo "Frame at 640x480, the open Cornell box (\`relight bench --lights 1\`, median of ${FRAMES}: GPU the"
  echo "\"environment turned, lights unchanged\" frame, CPU the \"environment PRT\" step):"
  echo
  echo "| order | CPCA | env MiB | frame GPU ms | frame CPU ms |"
  echo "|---|---|---|---|---|"
  tail -n +2 "$f640" | sort -t, -k1,1n -k2,2r | while IFS=, read -r n c mib fg fc; do
    printf '| %s | %s | %.2f | %.2f | %.2f |\n' "$n" "${c/none/-}" "$mib" "$fg" "$fc"
  done
} >"$OUT/env_accuracy.md"
cat "$OUT/env_accuracy.md"
