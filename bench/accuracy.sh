#!/usr/bin/env bash
# Accuracy benchmark of the transfer: CPU relighting against the path-traced reference on the
# bundled Cornell box (its bundled lights, and a moved-light setup with a rect light), for
# K = 1024, 256, 128, 64, 32 coefficients per F row (render-time prefixes of one K = 1024
# precompute: rows are stored most-important-first, so a prefix is exactly the top-K row),
# plus the default precompute and, at 128x128, K = all (no truncation).
#
# And (issue 26, item 6: accuracy beyond the Lambertian Cornell box) the scene cases, each in a
# group with its own folder, film, block size, reference counts and targets:
#   group gltf (outputs in $OUT/gltf, report $OUT/accuracy-gltf.{md,csv}): the furnished glTF
#     rooms of bench/scenes (written by bench/tools/make_gltf_room.cpp): `gltf_room`
#     (gltf_room.gltf, every material glTF's default dielectric: roughness 1, specular 1),
#     `gltf_metal` (gltf_room_metal.gltf, the furniture rough metals), `gltf_textured`
#     (gltf_room_textured.gltf: the metal room on a floor of polished-metal and rough tiles from a
#     metallicRoughnessTexture, tiled by KHR_texture_transform) and, on request,
#     `gltf_lambert` (gltf_room_lambert.json: the same room with specular 0); film 160x120,
#     2x2 block means. Issue 26's targets: beauty relRMSE on 2x2 blocks <= 3 % and beauty mean
#     ratio within 1.5 %.
#   group glossy (outputs in $OUT/glossy, report $OUT/accuracy-glossy.{md,csv}):
#     `glossy_spheres` (scenes/glossy_spheres.json: gold, copper, plastic and ceramic under a
#     softbox, a rim spot and a fill); film 320x200, 4x4 block means. Issue 26's targets: beauty
#     relRMSE on 4x4 blocks <= 5 % and indirect relRMSE on 4x4 blocks <= 6 %.
# Each case at the precompute defaults (seed 0), its frame on the CPU path against a reference
# (seed 11): beauty, direct and indirect relRMSE per pixel and on block means (relight_make_env
# blocks), mean ratios; the reference's own noise from an independent render (seed 13) and the
# relit frame's own noise from a second precompute (seed 1). The targets are stated met or not in
# the report, against the converged reference (the reference noise removed in quadrature).
# The scene cases' references are bidirectional (`relight reference --strategy bidir`: light
# paths connected to the camera by MIS, which converges where light reaches diffuse surfaces by
# way of glossy ones and camera paths alone do not); the Cornell box's are pt, as before
# (Lambertian: pt converges there, at 1/1.4 of bidir's time a sample). REF_STRATEGY=pt|bidir
# sets both; the reports state the strategy read from the references' headers. Each scene case
# also has the transfer's own model of light rendered (`relight reference --standins`, pt, at the
# noise render's count): the report splits the relit frame's error into relit vs that model (what
# a denser representation would gain) and the model vs the reference (what stand-ins cannot
# carry at any density).
#
#   bench/accuracy.sh            full: Cornell 512x512, references at 16384 spp (about 1.5 h on 2
#                                cores); glTF rooms 160x120, references at 4096 spp (~15 min with
#                                bidir); glossy spheres 320x200, 1024 spp (~6 min)
#   bench/accuracy.sh --quick    smoke test of the harness: 64x64 (rooms 64x48, glossy spheres
#                                64x40 with 4x4 blocks and 64-spp references), tiny settings
#   SIDE=256 WALL=256 ...        a 256x256 film, K = all at the same size (its references are
#                                then shared with the K rows)
#   CASES="gltf_room glossy_spheres"   the cases to run (cornell, gltf_room, gltf_metal, gltf_textured,
#                                gltf_lambert, glossy_spheres; default: all but gltf_lambert)
#   GLTF_W=160 GLTF_H=120 SPP_GLTF=4096 SPP_GLTF_NOISE=1024   the rooms' film and reference counts
#   GLOSSY_W=320 GLOSSY_H=200 SPP_GLOSSY=1024 SPP_GLOSSY_NOISE=1024   the glossy spheres' (the film
#                                in multiples of 4: the blocks cut the rest off)
#   REF_STRATEGY=pt|bidir        every reference's strategy (default: Cornell pt, the others bidir)
#   MAKE_ENV=build/bench/relight_make_env                      the block-means tool (scene cases)
#
# References, transfers and renders in $OUT are reused only when $OUT/inputs.key says they were
# made by this relight binary (its checksum), from these scenes (every file of scenes/ and
# bench/scenes/) and with these settings, the reference strategy among them; otherwise they are
# removed first (the quick run always starts from nothing). Each scene case has its own key,
# $OUT/GROUP/CASE.key (relight, relight_make_env, the case's scene files, its group's settings and
# the strategy), and only its own outputs are removed when that key does not match. A longer
# reference resumes a shorter one (`relight reference --resume` checks its seed, scene and
# strategy).
# Writes $OUT/accuracy.csv and $OUT/accuracy.md (Cornell), $OUT/accuracy-gltf.{csv,md} (the
# rooms) and $OUT/accuracy-glossy.{csv,md} (the glossy spheres); fails (non-zero) on
# a failed command, a metric that is not a number, two independent renders that agree exactly
# (a pair that measures nothing: a black image gives that) or a relit frame further than relRMSE
# 0.5 from its reference (a black frame is 1; measured per pixel: quick <= 0.17; full: the Cornell
# box <= 0.03, the rooms and the glossy spheres 0.04-0.13).
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/accuracy.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
R=${RELIGHT:-build/src/app/relight}
quick=0
[ "${1:-}" = "--quick" ] && quick=1
CASES=${CASES:-cornell gltf_room gltf_metal gltf_textured glossy_spheres}
scene_cases=""  # every case but the Cornell box, each once, in the order given
for c in $CASES; do
  case $c in
    cornell) ;;
    gltf_room | gltf_metal | gltf_textured | gltf_lambert | glossy_spheres)
      [[ " $scene_cases " == *" $c "* ]] || scene_cases="$scene_cases${scene_cases:+ }$c" ;;
    *) echo "bench/accuracy.sh: CASES: unknown case '$c' (cornell, gltf_room, gltf_metal, gltf_textured, gltf_lambert, glossy_spheres)" >&2; exit 2 ;;
  esac
done
want_cornell=0
[[ " $CASES " == *" cornell "* ]] && want_cornell=1
case ${REF_STRATEGY:-} in
  "" | pt | bidir) ;;
  *) echo "bench/accuracy.sh: REF_STRATEGY: unknown strategy '$REF_STRATEGY' (pt, bidir)" >&2; exit 2 ;;
esac
CSTRAT=${REF_STRATEGY:-pt}     # the Cornell box's references
SSTRAT=${REF_STRATEGY:-bidir}  # the scene cases' (the glTF rooms, the glossy spheres)
if [ $quick = 1 ]; then
  OUT=${OUT:-bench/out/accuracy-quick}; W=64; H=64; SPP=64; SPP_NOISE=16
  PRE="--gather 512 --paths 64 --gather-paths 16"; KS="64 32"; KMAX=64; WALL=32
  GW=64; GH=48; GSPP=64; GSPP_NOISE=16; GPRE="--gather 512 --paths 64 --gather-paths 16"
  SW=64; SH=40; SSPP=64; SSPP_NOISE=64; SPRE="--gather 512 --paths 64 --gather-paths 16"
else
  OUT=${OUT:-bench/out/accuracy}; W=${SIDE:-512}; H=$W; SPP=${SPP_BUNDLED:-16384}; SPP_NOISE=${SPP_NOISE:-1024}
  PRE=""; KS="1024 512 256 128 64 32"; KMAX=1024; WALL=${WALL:-128}
  GW=${GLTF_W:-160}; GH=${GLTF_H:-120}; GSPP=${SPP_GLTF:-4096}; GSPP_NOISE=${SPP_GLTF_NOISE:-1024}; GPRE=""
  SW=${GLOSSY_W:-320}; SH=${GLOSSY_H:-200}; SSPP=${SPP_GLOSSY:-1024}; SSPP_NOISE=${SPP_GLOSSY_NOISE:-1024}; SPRE=""
fi
MAKE_ENV=${MAKE_ENV:-$(dirname "$R")/../../bench/relight_make_env}
mkdir -p "$OUT"
# The quick run is a smoke test of the harness: it starts from nothing, so outputs left by an
# older build (a reference without the headers --resume needs, a transfer of another format)
# cannot fail it. Only the files it makes are removed.
clean() {
  rm -f "$OUT"/*.exr "$OUT"/*.exr.log "$OUT"/*.xfer "$OUT"/*.xfer.seconds "$OUT"/*.log "$OUT"/*.seconds \
    "$OUT"/accuracy.csv "$OUT"/accuracy.md "$OUT"/inputs.key
}
[ -x "$R" ] || { echo "bench/accuracy.sh: $R: not an executable (set RELIGHT)" >&2; exit 2; }
if [ -n "$scene_cases" ] && [ ! -x "$MAKE_ENV" ]; then
  echo "bench/accuracy.sh: $MAKE_ENV: not an executable (set MAKE_ENV: the scene cases' block means)" >&2; exit 2
fi
# What every output here depends on (the reference sample counts aside: --resume adds to them).
if [ $want_cornell = 1 ]; then
  key=$( { sha256sum "$R" scenes/* bench/scenes/* | cut -d' ' -f1
           echo "W=$W H=$H PRE=$PRE KS=$KS KMAX=$KMAX WALL=$WALL SPP_NOISE=$SPP_NOISE DEVICE=${DEVICE:-cpu} STRATEGY=$CSTRAT"; } |
         sha256sum | cut -d' ' -f1)
  if [ $quick = 1 ]; then
    clean
  elif [ "$(cat "$OUT/inputs.key" 2>/dev/null || true)" != "$key" ]; then
    if ls "$OUT"/*.exr "$OUT"/*.xfer >/dev/null 2>&1; then
      echo "note: $OUT holds outputs of another relight binary, other scenes or other settings: removed, remade"
    fi
    clean
  fi
  echo "$key" >"$OUT/inputs.key"
fi

# The scene cases. Each belongs to a group (its folder $OUT/GROUP and report $OUT/accuracy-GROUP.*)
# whose settings it takes: film, block size (BxB block means: IMAGE_bB.exr), reference and noise
# render sample counts, precompute settings, and issue 26's targets (CHANNEL:MEASURE:LIMIT, the
# measure `blocks`, the relRMSE on block means against the converged reference, or `ratio`, the
# mean ratio's distance from 1).
declare -A cscene=([gltf_room]=bench/scenes/gltf_room.gltf [gltf_metal]=bench/scenes/gltf_room_metal.gltf
  [gltf_textured]=bench/scenes/gltf_room_textured.gltf
  [gltf_lambert]=bench/scenes/gltf_room_lambert.json [glossy_spheres]=scenes/glossy_spheres.json)
declare -A cfiles=([gltf_room]=bench/scenes/gltf_room.gltf [gltf_metal]=bench/scenes/gltf_room_metal.gltf
  [gltf_textured]=bench/scenes/gltf_room_textured.gltf
  [gltf_lambert]="bench/scenes/gltf_room_lambert.json bench/scenes/gltf_room.gltf"
  [glossy_spheres]=scenes/glossy_spheres.json)  # (what the key hashes: the scene and the files it names)
declare -A cgroup=([gltf_room]=gltf [gltf_metal]=gltf [gltf_textured]=gltf [gltf_lambert]=gltf [glossy_spheres]=glossy)
declare -A gtitle=([gltf]="the glTF rooms" [glossy]="the glossy spheres")
declare -A gwidth=([gltf]=$GW [glossy]=$SW) gheight=([gltf]=$GH [glossy]=$SH) gblock=([gltf]=2 [glossy]=4)
declare -A gspp=([gltf]=$GSPP [glossy]=$SSPP) gnoise=([gltf]=$GSPP_NOISE [glossy]=$SSPP_NOISE)
declare -A gpre=([gltf]=$GPRE [glossy]=$SPRE)
declare -A gtargets=([gltf]="beauty:blocks:0.03 beauty:ratio:0.015" [glossy]="beauty:blocks:0.05 indirect:blocks:0.06")
groups=""  # the groups of the cases asked for
for c in $scene_cases; do [[ " $groups " == *" ${cgroup[$c]} "* ]] || groups="$groups${groups:+ }${cgroup[$c]}"; done
cclean() {  # cclean CASE: removes what CASE made in its group's folder, its key among them
  local d=$OUT/${cgroup[$1]} f
  for f in "ref_$1" "ref_${1}_noise" "ref_${1}_standins" "${1}_default" "${1}_seed1"; do
    rm -f "$d/$f.exr" "$d/$f.exr.log" "$d/$f.log" "$d/$f.seconds" "$d/${f}"_b[0-9]*.exr
  done
  rm -f "$d/$1.xfer" "$d/$1.xfer.seconds" "$d/$1.xfer.log" "$d/${1}_seed1.xfer" "$d/${1}_seed1.xfer.seconds" \
    "$d/${1}_seed1.xfer.log" "$d/$1.key"
}
if [ $quick = 1 ]; then
  for c in "${!cgroup[@]}"; do cclean "$c"; done
  for g in "${!gtitle[@]}"; do rm -f "$OUT/$g/inputs.key" "$OUT/accuracy-$g.csv" "$OUT/accuracy-$g.md"; done
fi
for c in $scene_cases; do
  g=${cgroup[$c]}
  d=$OUT/$g
  mkdir -p "$d"
  rm -f "$d/inputs.key"  # (the rooms' one key, from before each case had its own)
  # shellcheck disable=SC2086
  ckey=$( { sha256sum "$R" "$MAKE_ENV" ${cfiles[$c]} | cut -d' ' -f1
            echo "W=${gwidth[$g]} H=${gheight[$g]} PRE=${gpre[$g]} SPP_NOISE=${gnoise[$g]} BLOCK=${gblock[$g]} STRATEGY=$SSTRAT"; } |
          sha256sum | cut -d' ' -f1)
  if [ "$(cat "$d/$c.key" 2>/dev/null || true)" != "$ckey" ]; then
    if ls "$d/ref_$c.exr" "$d/$c.xfer" "$d/${c}_default.exr" >/dev/null 2>&1; then
      echo "note: $d holds outputs of $c made by other binaries, from another scene or with other settings: removed, remade"
    fi
    cclean "$c"
    rm -f "$OUT/accuracy-$g.csv" "$OUT/accuracy-$g.md"
  fi
  echo "$ckey" >"$d/$c.key"
done
size="--width $W --height $H"
declare -A scene=([bundled]=scenes/cornell_box.json [moved]=bench/scenes/cornell_moved.json)

metric() {  # metric TEST REF CHANNELS FIELD: a finite number, or the run fails
  # (measuring, not gating: --failrelative 1e300 passes any finite difference; a non-finite one fails)
  local json v
  json=$("$R" compare "$1" "$2" --channels "$3" --json --failrelative 1e300)
  v=$(sed -nE "s/.*\"$4\": *([-+0-9.eE]+)[,}].*/\1/p" <<<"$json")
  [[ $v =~ ^-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$ ]] || { echo "bench/accuracy.sh: compare $1 $2: no $4 in: $json" >&2; return 1; }
  echo "$v"
}

# References (and a low-spp one of the bundled setup to measure the reference's own noise).
# PHASE=outputs precomputes and renders only; PHASE=report renders missing references and
# compares; default: both. Existing .xfer files (and their recorded precompute times) and
# renders are reused, so a run can be split around long reference renders.
PHASE=${PHASE:-all}

precompute() {  # precompute XFER [args...]: writes XFER and XFER.seconds
  local xfer=$1; shift
  [ -s "$xfer" ] && [ -s "$xfer.seconds" ] && return 0
  local t0 t1
  t0=$(date +%s.%N)
  "$R" -q precompute scenes/cornell_box.json -o "$xfer" $PRE "$@" >/dev/null 2>&1
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc >"$xfer.seconds"
}

render() {  # render NAME XFER SIZE_ARGS [args...]: writes $OUT/SETUP_NAME.exr and .log
  local name=$1 xfer=$2 sz=$3; shift 3
  for setup in bundled moved; do
    local out="$OUT/${setup}_${name}.exr" t0 t1
    [ -s "$out" ] && continue
    t0=$(date +%s.%N)
    "$R" -q render "${scene[$setup]}" --transfer "$xfer" -o "$out" --device "${DEVICE:-cpu}" --no-png --stats "$@" $sz \
      2>"$OUT/${setup}_${name}.log"
    t1=$(date +%s.%N)
    echo "$t1 - $t0" | bc >"$OUT/${setup}_${name}.seconds"
  done
}

# Also the default and K = 128 at the pixel shading rate (direct light once per pixel and
# surface, for previews): what it costs in error against the same reference. And K = 128 at
# the pixel rate on the GPU path (Vulkan: lavapipe here) with raster shadow maps at the
# default 1024^2 and at 512^2 faces (the interactive preview the bench's fps figures are
# for): what the maps cost in error (the CPU rows trace shadow rays).
variants="default default_pixel"
for K in $KS; do variants="$variants K$K"; done
case " $KS " in *" 128 "*) variants="$variants K128_pixel K128_pixel_gpu K128_pixel_gpu512" ;; esac
if [ $want_cornell = 1 ] && [ "$PHASE" != report ]; then
  precompute "$OUT/default.xfer" $size
  render default "$OUT/default.xfer" "$size"
  render default_pixel "$OUT/default.xfer" "$size" --shading-rate pixel
  precompute "$OUT/kmax.xfer" $size --coeffs $KMAX
  for K in $KS; do render "K$K" "$OUT/kmax.xfer" "$size" --coeffs $K; done
  case " $KS " in *" 128 "*)
    render K128_pixel "$OUT/kmax.xfer" "$size" --coeffs 128 --shading-rate pixel
    DEVICE=gpu render K128_pixel_gpu "$OUT/kmax.xfer" "$size" --coeffs 128 --shading-rate pixel --gpu-shadows maps
    DEVICE=gpu render K128_pixel_gpu512 "$OUT/kmax.xfer" "$size" --coeffs 128 --shading-rate pixel --gpu-shadows maps \
      --shadow-map-size 512 ;;
  esac
  small="--width $WALL --height $WALL"
  precompute "$OUT/all.xfer" $small --coeffs 0 --coeffs-m 0
  render "all_${WALL}px" "$OUT/all.xfer" "$small"
fi

# The scene cases: the default precompute (seed 0) and its frame, and a second precompute (seed 1)
# whose frame measures the relit frame's own noise (its transfer is removed once rendered); each
# at its group's film and precompute settings.
csize() {  # csize CASE: its group's film as relight arguments
  echo "--width ${gwidth[${cgroup[$1]}]} --height ${gheight[${cgroup[$1]}]}"
}
cprecompute() {  # cprecompute XFER CASE [args...]: writes XFER and XFER.seconds
  local xfer=$1 c=$2 t0 t1; shift 2
  [ -s "$xfer" ] && [ -s "$xfer.seconds" ] && return 0
  t0=$(date +%s.%N)
  # shellcheck disable=SC2046,SC2086
  "$R" -q precompute "${cscene[$c]}" -o "$xfer" ${gpre[${cgroup[$c]}]} $(csize "$c") "$@" >"$xfer.log" 2>&1 ||
    { cat "$xfer.log" >&2; return 1; }
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc >"$xfer.seconds"
}
crender() {  # crender OUT.exr XFER CASE: the CPU path's frame, OUT.log (--stats) and OUT.seconds
  local out=$1 xfer=$2 c=$3 t0 t1
  [ -s "$out" ] && return 0
  t0=$(date +%s.%N)
  # shellcheck disable=SC2046,SC2086
  "$R" -q render "${cscene[$c]}" --transfer "$xfer" -o "$out" --device cpu --no-png --stats $(csize "$c") \
    2>"${out%.exr}.log" || { cat "${out%.exr}.log" >&2; return 1; }
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc >"${out%.exr}.seconds"
}
if [ -n "$scene_cases" ] && [ "$PHASE" != report ]; then
  for c in $scene_cases; do
    d=$OUT/${cgroup[$c]}
    cprecompute "$d/$c.xfer" "$c"
    crender "$d/${c}_default.exr" "$d/$c.xfer" "$c"
    if [ ! -s "$d/${c}_seed1.exr" ]; then
      cprecompute "$d/${c}_seed1.xfer" "$c" --seed 1
      crender "$d/${c}_seed1.exr" "$d/${c}_seed1.xfer" "$c"
      rm -f "$d/${c}_seed1.xfer"
    fi
  done
fi
[ "$PHASE" = outputs ] && exit 0

# References (and a low-spp one of the bundled setup to measure the reference's own noise).
# SPP_BUNDLED, SPP_MOVED, SPP_SMALL (the K = all film) and SPP_NOISE may lower reference sample counts to
# fit a time budget; the report states the counts used.
# Long references are made in steps of STEP spp with `relight reference --resume`: each step
# leaves a complete image with its sample count in the header, so a killed run goes on from
# the last step (and an existing reference is only ever added to).
STEP=${STEP:-2048}
reference() {  # reference OUT SCENE SPP STRATEGY SIZE_ARGS...
  local out=$1 sc=$2 spp=$3 strategy=$4; shift 4
  local n
  for ((n = STEP; ; n += STEP)); do
    [ $n -gt "$spp" ] && n=$spp
    "$R" -q reference "$sc" -o "$out" --spp $n --seed 11 --strategy "$strategy" --resume --no-png "$@" 2>>"$out.log"
    [ $n -ge "$spp" ] && break
  done
}
header_attr() {  # header_attr EXR NAME VALUE_REGEX: a string attribute of EXR's header (nothing if none)
  # (read with the non-printing bytes blanked)
  LC_ALL=C tr -c '[:print:]' ' ' <"$1" | sed -nE "s/.*$2 +string +($3).*/\1/p" | head -1
}
spp_of() {  # the sample count in a reference's header (what was rendered, whatever was asked)
  local n
  n=$(header_attr "$1" relight:spp '[0-9]+')
  [ -n "$n" ] || { echo "bench/accuracy.sh: $1: no relight:spp in its header" >&2; return 1; }
  echo "$n"
}
strategy_of() {  # the strategy in a reference's header (none: from before there were strategies, pt)
  local s
  s=$(header_attr "$1" relight:strategy 'pt|bidir')
  echo "${s:-pt}"
}
if [ $want_cornell = 1 ]; then
  declare -A ref_spp=([bundled]=$SPP [moved]=${SPP_MOVED:-$SPP})
  for setup in bundled moved; do
    reference "$OUT/ref_${setup}.exr" "${scene[$setup]}" ${ref_spp[$setup]} "$CSTRAT" $size
    ref="$OUT/ref_${setup}_small.exr"
    [ "$WALL" = "$W" ] && [ ! -e "$ref" ] && ln -s "ref_${setup}.exr" "$ref"
    [ -L "$ref" ] || reference "$ref" "${scene[$setup]}" ${SPP_SMALL:-$SPP} "$CSTRAT" --width $WALL --height $WALL
  done
  for setup in bundled moved; do
    [ -s "$OUT/ref_${setup}_noise.exr" ] ||
      "$R" -q reference "${scene[$setup]}" -o "$OUT/ref_${setup}_noise.exr" --spp $SPP_NOISE --seed 13 \
        --strategy "$CSTRAT" $size --no-png
  done

  csv="$OUT/accuracy.csv"
  echo "setup,variant,beauty_relrmse,direct_relrmse,indirect_relrmse,indirect_mean_ratio,precompute_s,frame_s,xfer_mib,negative_pixels,negative_energy_pct" >"$csv"
  for v in $variants "all_${WALL}px"; do
    case $v in
      default | default_*) xfer=default; suffix="" ;;
      all_*) xfer=all; suffix="_small" ;;
      *) xfer=kmax; suffix="" ;;
    esac
    for setup in bundled moved; do
      out="$OUT/${setup}_${v}.exr"
      ref="$OUT/ref_${setup}${suffix}.exr"
      neg=$(sed -nE 's/.*clamped at ([0-9]+) pixels, ([0-9.e+-]+)%.*/\1,\2/p' "$OUT/${setup}_${v}.log")
      case $v in
        *_gpu*) ;;  # (the GPU path's --stats has no clamp count)
        *) [ -n "$neg" ] || { echo "bench/accuracy.sh: $OUT/${setup}_${v}.log: no clamped-pixels line from --stats" >&2; exit 1; } ;;
      esac
      mib=$(du -m "$OUT/$xfer.xfer" | cut -f1)
      printf '%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n' "$setup" "$v" \
        "$(metric "$out" "$ref" beauty relrmse)" "$(metric "$out" "$ref" direct relrmse)" \
        "$(metric "$out" "$ref" indirect relrmse)" "$(metric "$out" "$ref" indirect mean_ratio)" \
        "$(cat "$OUT/$xfer.xfer.seconds")" "$(cat "$OUT/${setup}_${v}.seconds")" "$mib" "$neg" >>"$csv"
    done
  done
  # The metrics measure something: each relit frame is near its reference but not equal to it.
  bad=$(awk -F, 'NR > 1 && !($3 > 0 && $3 < 0.5) { printf "%s %s: beauty relRMSE %s against the reference, not in (0, 0.5)\n", $1, $2, $3 }' "$csv")
  [ -z "$bad" ] || { echo "$bad" >&2; echo "bench/accuracy.sh: FAILED: relit frames that are not images of the scene (a black frame is relRMSE 1)" >&2; exit 1; }

  ref_spp[bundled]=$(spp_of "$OUT/ref_bundled.exr")
  ref_spp[moved]=$(spp_of "$OUT/ref_moved.exr")
  SPP_SMALL=$(spp_of "$OUT/ref_bundled_small.exr")
  SPP_NOISE=$(spp_of "$OUT/ref_bundled_noise.exr")
  # Each reference's own noise, from an independent low-spp render: their difference has variance
  # sigma^2 (1/n_ref + 1/n_noise), so the reference's own relRMSE is diff / sqrt(n_ref / n_noise + 1).
  declare -A n_bty n_ind
  for setup in bundled moved; do
    scale=$(echo "sqrt(${ref_spp[$setup]} / $SPP_NOISE + 1)" | bc -l)
    n_ind[$setup]=$(echo "$(metric "$OUT/ref_${setup}_noise.exr" "$OUT/ref_${setup}.exr" indirect relrmse) / $scale" | bc -l)
    n_bty[$setup]=$(echo "$(metric "$OUT/ref_${setup}_noise.exr" "$OUT/ref_${setup}.exr" beauty relrmse) / $scale" | bc -l)
    # Two references of independent seeds never agree exactly: if they do, they measure nothing.
    awk -v b="${n_bty[$setup]}" -v i="${n_ind[$setup]}" 'BEGIN { exit !(b > 0 && i > 0) }' ||
      { echo "bench/accuracy.sh: FAILED: $setup: the reference and its independent noise render agree exactly (beauty ${n_bty[$setup]}, indirect ${n_ind[$setup]}): no measurement" >&2; exit 1; }
  done
  {
    echo "# Accuracy: relighting vs path-traced reference (CPU path; rows *_gpu*: the GPU path)"
    echo
    echo "Cornell box ${W}x${H}; references (\`relight reference --strategy $(strategy_of "$OUT/ref_bundled.exr")\`): bundled lights ${ref_spp[bundled]} spp, moved lights ${ref_spp[moved]} spp"
    echo "(K = all: ${WALL}x${WALL}, ${SPP_SMALL:-$SPP} spp); machine: $(nproc) cores, $(uname -m)."
    printf 'Reference noise (relRMSE, measured against an independent %s-spp render): bundled beauty %.4f, indirect %.4f; moved beauty %.4f, indirect %.4f.\n' \
      "$SPP_NOISE" "${n_bty[bundled]}" "${n_ind[bundled]}" "${n_bty[moved]}" "${n_ind[moved]}"
    echo "The 'noise removed' columns subtract it in quadrature: sqrt(e^2 - noise^2), the error against a converged reference."
    echo
    echo "| setup | variant | beauty relRMSE | (noise removed) | direct | indirect | (noise removed) | indirect mean ratio | precompute s | render s (incl. load) | .xfer MiB | negative px (energy %) |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
    tail -n +2 "$csv" | while IFS=, read -r setup v b d i m p f x np ne; do
      bc_=- ic_=-
      if [ "${v#all_}" = "$v" ]; then
        bc_=$(awk -v e="$b" -v n="${n_bty[$setup]}" 'BEGIN { d = e * e - n * n; printf "%.4f", (d > 0 ? sqrt(d) : 0) }')
        ic_=$(awk -v e="$i" -v n="${n_ind[$setup]}" 'BEGIN { d = e * e - n * n; printf "%.4f", (d > 0 ? sqrt(d) : 0) }')
      fi
      printf '| %s | %s | %.4f | %s | %.4f | %.4f | %s | %.4f | %.0f | %.2f | %s | %s (%s) |\n' \
        "$setup" "$v" "$b" "$bc_" "$d" "$i" "$ic_" "$m" "$p" "$f" "$x" "${np:--}" "${ne:--}"
    done
  } >"$OUT/accuracy.md"
  cat "$OUT/accuracy.md"
fi

# --- The scene cases: references, block means, a report per group ----------------------------
tlabel() {  # tlabel CHANNEL:MEASURE:LIMIT B: a target in words
  local ch m l
  IFS=: read -r ch m l <<<"$1"
  l=$(awk -v l="$l" 'BEGIN { printf "%g", 100 * l }')
  case $m in
    blocks) echo "$ch ${2}x$2 vs converged <= $l %" ;;
    ratio) echo "$ch mean ratio within $l %" ;;
  esac
}
cpu=$(sed -nE 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1)
for g in $groups; do
  B=${gblock[$g]} d=$OUT/$g gc=""
  for c in $scene_cases; do [ "${cgroup[$c]}" = "$g" ] && gc="$gc${gc:+ }$c"; done
  for c in $gc; do
    # shellcheck disable=SC2046
    reference "$d/ref_$c.exr" "${cscene[$c]}" "${gspp[$g]}" "$SSTRAT" $(csize "$c")
    # shellcheck disable=SC2046
    [ -s "$d/ref_${c}_noise.exr" ] ||
      "$R" -q reference "${cscene[$c]}" -o "$d/ref_${c}_noise.exr" --spp "${gnoise[$g]}" --seed 13 --strategy "$SSTRAT" \
        $(csize "$c") --no-png
    # The transfer's own model of light (\`--standins\`, pt): splits the relit frame's error into the
    # representation's (relit vs model) and what stand-ins cannot carry (model vs reference).
    # shellcheck disable=SC2046
    reference "$d/ref_${c}_standins.exr" "${cscene[$c]}" "${gnoise[$g]}" pt $(csize "$c") --standins
    for f in "ref_$c" "ref_${c}_noise" "ref_${c}_standins" "${c}_default" "${c}_seed1"; do
      # (made again when the image is newer than its block means: a reference resumed to more samples)
      [ "$d/${f}_b$B.exr" -nt "$d/$f.exr" ] || "$MAKE_ENV" blocks "$d/$f.exr" "$B" >/dev/null
    done
  done
  # Per case and channel: the relit frame against the reference per pixel and on BxB block means,
  # the mean ratio; the reference's own noise (its difference from the independent render has
  # variance s^2 (1/n_ref + 1/n_noise), so it is diff / sqrt(n_ref / n_noise + 1)) and the relit
  # frame's (two precomputes of equal settings: diff / sqrt 2).
  gcsv="$OUT/accuracy-$g.csv"
  echo "case,channel,relrmse,relrmse_b$B,mean_ratio,ref_noise,ref_noise_b$B,relit_noise,relit_noise_b$B,ref_spp,noise_spp,precompute_s,frame_s,xfer_mib,strategy,relit_vs_model_b$B,model_vs_ref_b$B,model_mean_ratio,model_spp" >"$gcsv"
  for c in $gc; do
    t=$d/${c}_default s1=$d/${c}_seed1 r=$d/ref_$c n=$d/ref_${c}_noise sm=$d/ref_${c}_standins
    rs=$(spp_of "$r.exr")
    ns=$(spp_of "$n.exr")
    st=$(strategy_of "$r.exr")
    for ch in beauty direct indirect; do
      e=$(metric "$t.exr" "$r.exr" $ch relrmse)
      eb=$(metric "${t}_b$B.exr" "${r}_b$B.exr" $ch relrmse)
      m=$(metric "$t.exr" "$r.exr" $ch mean_ratio)
      rn=$(metric "$n.exr" "$r.exr" $ch relrmse)
      rnb=$(metric "${n}_b$B.exr" "${r}_b$B.exr" $ch relrmse)
      sn=$(metric "$s1.exr" "$t.exr" $ch relrmse)
      snb=$(metric "${s1}_b$B.exr" "${t}_b$B.exr" $ch relrmse)
      emb=$(metric "${t}_b$B.exr" "${sm}_b$B.exr" $ch relrmse)
      mrb=$(metric "${sm}_b$B.exr" "${r}_b$B.exr" $ch relrmse)
      mm=$(metric "$sm.exr" "$r.exr" $ch mean_ratio)
      awk -v c="$c" -v ch="$ch" -v e="$e" -v eb="$eb" -v m="$m" -v rn="$rn" -v rnb="$rnb" -v sn="$sn" -v snb="$snb" \
        -v rs="$rs" -v ns="$ns" -v p="$(cat "$d/$c.xfer.seconds")" -v f="$(cat "$t.seconds")" \
        -v x="$(du -m "$d/$c.xfer" | cut -f1)" -v st="$st" -v emb="$emb" -v mrb="$mrb" -v mm="$mm" \
        -v ms="$(spp_of "$sm.exr")" 'BEGIN {
          k = sqrt(rs / ns + 1);
          printf "%s,%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", c, ch, e, eb, m, rn / k, rnb / k,
                 sn / sqrt(2), snb / sqrt(2), rs, ns, p, f, x, st, emb, mrb, mm, ms }' >>"$gcsv"
    done
  done
  # The metrics measure something: each relit frame is near its reference but not equal to it, and
  # each pair of independent renders differs.
  bad=$(awk -F, 'NR > 1 && $2 == "beauty" && !($3 > 0 && $3 < 0.5) { printf "%s: beauty relRMSE %s against the reference, not in (0, 0.5)\n", $1, $3 }
                 NR > 1 && $2 == "beauty" && !($6 > 0 && $8 > 0) { printf "%s: two independent renders agree exactly (reference pair %s, relit pair %s): no measurement\n", $1, $6, $8 }' "$gcsv")
  [ -z "$bad" ] || { echo "$bad" >&2; echo "bench/accuracy.sh: FAILED: ${gtitle[$g]}: relit frames that are not images of the scene, or pairs that measure nothing" >&2; exit 1; }
  tl=() theads="" tsep=""
  for tg in ${gtargets[$g]}; do tl+=("$(tlabel "$tg" "$B")"); theads="$theads ${tl[-1]} |"; tsep="$tsep---|"; done
  {
    echo "# Accuracy: ${gtitle[$g]}, relit on the CPU path vs the reference"
    echo
    echo "Film ${gwidth[$g]}x${gheight[$g]}; precompute ${gpre[$g]:-defaults} (seed 0); references \`relight reference --strategy $SSTRAT\`,"
    echo "seed 11, spp below. Machine: $(nproc) cores, ${cpu:-$(uname -m)}."
    echo "Reference noise: its relRMSE from an independent seed-13 render; relit noise: the relit frame's own"
    echo "relRMSE from a second precompute (seed 1). '${B}x$B vs converged' is the ${B}x$B-block relRMSE with the"
    echo "reference noise removed in quadrature, sqrt(e^2 - noise^2). Issue 26's targets for ${gtitle[$g]}:"
    tjoin=$(printf '%s; ' "${tl[@]}")
    echo "${tjoin%; }."
    echo
    echo "| case | channel | relRMSE | ${B}x$B blocks | ${B}x$B vs converged | mean ratio | relit noise (px / ${B}x$B) | reference noise (px / ${B}x$B) |"
    echo "|---|---|---|---|---|---|---|---|"
    tail -n +2 "$gcsv" | while IFS=, read -r c ch e eb m rn rnb sn snb _; do
      awk -v c="$c" -v ch="$ch" -v e="$e" -v eb="$eb" -v m="$m" -v rn="$rn" -v rnb="$rnb" -v sn="$sn" -v snb="$snb" 'BEGIN {
        v = eb * eb - rnb * rnb;
        printf "| %s | %s | %.4f | %.4f | %.4f | %.4f | %.4f / %.4f | %.4f / %.4f |\n", c, ch, e, eb, (v > 0 ? sqrt(v) : 0), m, sn, snb, rn, rnb }'
    done
    echo
    echo "What the gather samples cannot carry (docs/DESIGN.md): the relit frame against the transfer's own model"
    echo "of light (\`relight reference --standins\`, pt, seed 11: stand-ins after the first reflection, BRDFs along"
    echo "specular chains), and that model against the reference, on ${B}x$B blocks (neither noise removed):"
    echo
    echo "| case | channel | relit vs model | model vs reference | model's mean ratio | model spp |"
    echo "|---|---|---|---|---|---|"
    tail -n +2 "$gcsv" | while IFS=, read -r c ch _ _ _ _ _ _ _ _ _ _ _ _ _ emb mrb mm ms; do
      awk -v c="$c" -v ch="$ch" -v emb="$emb" -v mrb="$mrb" -v mm="$mm" -v ms="$ms" 'BEGIN {
        printf "| %s | %s | %.4f | %.4f | %.4f | %s |\n", c, ch, emb, mrb, mm, ms }'
    done
    echo
    echo "| case | reference spp (noise render) | strategy | precompute s | frame s (incl. load) | .xfer MiB |$theads"
    echo "|---|---|---|---|---|---|$tsep"
    # Each target per case: `blocks` against the converged reference, `ratio` as the mean ratio - 1.
    awk -F, -v targets="${gtargets[$g]}" 'NR > 1 {
        k = $1 SUBSEP $2; eb[k] = $4; rnb[k] = $7; m[k] = $5
        if (!($1 in row)) { order[++n] = $1; row[$1] = sprintf("| %s | %s (%s) | %s | %.1f | %.2f | %s |", $1, $10, $11, $15, $12, $13, $14) } }
      END {
        nt = split(targets, T, " ")
        for (i = 1; i <= n; i++) {
          c = order[i]; line = row[c]
          for (j = 1; j <= nt; j++) {
            split(T[j], q, ":"); k = c SUBSEP q[1]; l = q[3] + 0
            if (q[2] == "blocks") { v = eb[k] * eb[k] - rnb[k] * rnb[k]; x = v > 0 ? sqrt(v) : 0; ok = x <= l; s = sprintf("%.2f %%", 100 * x) }
            else { x = m[k] - 1; ok = x <= l && x >= -l; s = sprintf("%+.2f %%", 100 * x) }
            line = line sprintf(" %s (%s) |", ok ? "met" : "not met", s)
          }
          print line
        } }' "$gcsv"
  } >"$OUT/accuracy-$g.md"
  cat "$OUT/accuracy-$g.md"
done
