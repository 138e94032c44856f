#!/usr/bin/env bash
# Accuracy benchmark of the transfer: CPU relighting against the path-traced reference on the
# bundled Cornell box (its bundled lights, and a moved-light setup with a rect light), for
# K = 1024, 256, 128, 64, 32 coefficients per F row (render-time prefixes of one K = 1024
# precompute: rows are stored most-important-first, so a prefix is exactly the top-K row),
# plus the default precompute and, at 128x128, K = all (no truncation).
#
# And (issue 26, item 6: accuracy beyond the Lambertian Cornell box) the furnished glTF rooms of
# bench/scenes (written by bench/tools/make_gltf_room.cpp): `gltf_room` (gltf_room.gltf, every
# material glTF's default dielectric: roughness 1, specular 1), `gltf_metal` (gltf_room_metal.gltf,
# the furniture rough metals) and, on request, `gltf_lambert` (gltf_room_lambert.json: the same
# room with specular 0). Each at the precompute defaults (seed 0), its frame on the CPU path
# against a reference (seed 11): beauty, direct and indirect relRMSE per pixel and on 2x2 block
# means (relight_make_env blocks), mean ratios; the reference's own noise from an independent
# render (seed 13) and the relit frame's own noise from a second precompute (seed 1). Issue 26's
# targets for these rooms: beauty relRMSE on 2x2 blocks <= 3 % and mean ratio within 1.5 %
# (stated met or not in the report, against the converged reference: reference noise removed).
#
#   bench/accuracy.sh            full: Cornell 512x512, references at 16384 spp (about 1.5 h on 2
#                                cores); glTF rooms 160x120, references at 4096 spp (~10 min)
#   bench/accuracy.sh --quick    smoke test of the harness: 64x64 (rooms 64x48), tiny settings
#   SIDE=256 WALL=256 ...        a 256x256 film, K = all at the same size (its references are
#                                then shared with the K rows)
#   CASES="gltf_room gltf_metal gltf_lambert"   the cases to run (default: cornell gltf_room gltf_metal)
#   GLTF_W=160 GLTF_H=120 SPP_GLTF=4096 SPP_GLTF_NOISE=1024   the rooms' film and reference counts
#   MAKE_ENV=build/bench/relight_make_env                      the block-means tool (glTF cases)
#
# References, transfers and renders in $OUT are reused only when $OUT/inputs.key says they were
# made by this relight binary (its checksum), from these scenes (every file of scenes/ and
# bench/scenes/) and with these settings; otherwise they are removed first (the quick run always
# starts from nothing; the glTF rooms' outputs are in $OUT/gltf with their own key). A longer
# reference resumes a shorter one (`relight reference --resume` checks its seed and scene).
# Writes $OUT/accuracy.csv and $OUT/accuracy.md (Cornell), $OUT/accuracy-gltf.csv and
# $OUT/accuracy-gltf.md (the rooms); fails (non-zero) on
# a failed command, a metric that is not a number, two independent renders that agree exactly
# (a pair that measures nothing: a black image gives that) or a relit frame further than relRMSE
# 0.5 from its reference (a black frame is 1; measured: quick <= 0.12, full <= 0.03).
set -euo pipefail
trap 'rc=$?; [ $rc -eq 0 ] || echo "bench/accuracy.sh: FAILED (exit $rc)" >&2' EXIT
cd "$(dirname "$0")/.."
R=${RELIGHT:-build/src/app/relight}
quick=0
[ "${1:-}" = "--quick" ] && quick=1
CASES=${CASES:-cornell gltf_room gltf_metal}
gltf_cases=""
for c in $CASES; do
  case $c in
    cornell) ;;
    gltf_room | gltf_metal | gltf_lambert) gltf_cases="$gltf_cases${gltf_cases:+ }$c" ;;
    *) echo "bench/accuracy.sh: CASES: unknown case '$c' (cornell, gltf_room, gltf_metal, gltf_lambert)" >&2; exit 2 ;;
  esac
done
want_cornell=0
[[ " $CASES " == *" cornell "* ]] && want_cornell=1
if [ $quick = 1 ]; then
  OUT=${OUT:-bench/out/accuracy-quick}; W=64; H=64; SPP=64; SPP_NOISE=16
  PRE="--gather 512 --paths 64 --gather-paths 16"; KS="64 32"; KMAX=64; WALL=32
  GW=64; GH=48; GSPP=64; GSPP_NOISE=16; GPRE="--gather 512 --paths 64 --gather-paths 16"
else
  OUT=${OUT:-bench/out/accuracy}; W=${SIDE:-512}; H=$W; SPP=${SPP_BUNDLED:-16384}; SPP_NOISE=${SPP_NOISE:-1024}
  PRE=""; KS="1024 512 256 128 64 32"; KMAX=1024; WALL=${WALL:-128}
  GW=${GLTF_W:-160}; GH=${GLTF_H:-120}; GSPP=${SPP_GLTF:-4096}; GSPP_NOISE=${SPP_GLTF_NOISE:-1024}; GPRE=""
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
if [ -n "$gltf_cases" ] && [ ! -x "$MAKE_ENV" ]; then
  echo "bench/accuracy.sh: $MAKE_ENV: not an executable (set MAKE_ENV: the glTF cases' block means)" >&2; exit 2
fi
# What every output here depends on (the reference sample counts aside: --resume adds to them).
if [ $want_cornell = 1 ]; then
  key=$( { sha256sum "$R" scenes/* bench/scenes/* | cut -d' ' -f1
           echo "W=$W H=$H PRE=$PRE KS=$KS KMAX=$KMAX WALL=$WALL SPP_NOISE=$SPP_NOISE DEVICE=${DEVICE:-cpu}"; } |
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
# The glTF rooms: their own folder and key (the binaries, the room files, the settings).
GOUT=$OUT/gltf
gsize="--width $GW --height $GH"
declare -A gscene=([gltf_room]=bench/scenes/gltf_room.gltf [gltf_metal]=bench/scenes/gltf_room_metal.gltf
  [gltf_lambert]=bench/scenes/gltf_room_lambert.json)
gclean() {
  rm -f "$GOUT"/*.exr "$GOUT"/*.exr.log "$GOUT"/*.xfer "$GOUT"/*.xfer.seconds "$GOUT"/*.log "$GOUT"/*.seconds \
    "$GOUT"/inputs.key "$OUT"/accuracy-gltf.csv "$OUT"/accuracy-gltf.md
}
if [ -n "$gltf_cases" ]; then
  mkdir -p "$GOUT"
  gkey=$( { sha256sum "$R" "$MAKE_ENV" bench/scenes/gltf_room.gltf bench/scenes/gltf_room_metal.gltf \
              bench/scenes/gltf_room_lambert.json | cut -d' ' -f1
            echo "GW=$GW GH=$GH GPRE=$GPRE GSPP_NOISE=$GSPP_NOISE"; } | sha256sum | cut -d' ' -f1)
  if [ $quick = 1 ]; then
    gclean
  elif [ "$(cat "$GOUT/inputs.key" 2>/dev/null || true)" != "$gkey" ]; then
    if ls "$GOUT"/*.exr "$GOUT"/*.xfer >/dev/null 2>&1; then
      echo "note: $GOUT holds outputs of other binaries, other rooms or other settings: removed, remade"
    fi
    gclean
  fi
  echo "$gkey" >"$GOUT/inputs.key"
fi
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

# The glTF rooms: the default precompute (seed 0) and its frame, and a second precompute (seed 1)
# whose frame measures the relit frame's own noise (its transfer is removed once rendered).
gprecompute() {  # gprecompute XFER SCENE [args...]: writes XFER and XFER.seconds
  local xfer=$1 sc=$2; shift 2
  [ -s "$xfer" ] && [ -s "$xfer.seconds" ] && return 0
  local t0 t1
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$R" -q precompute "$sc" -o "$xfer" $GPRE $gsize "$@" >"$xfer.log" 2>&1 || { cat "$xfer.log" >&2; return 1; }
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc >"$xfer.seconds"
}
grender() {  # grender OUT.exr XFER SCENE: the CPU path's frame, OUT.log (--stats) and OUT.seconds
  local out=$1 xfer=$2 sc=$3 t0 t1
  [ -s "$out" ] && return 0
  t0=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$R" -q render "$sc" --transfer "$xfer" -o "$out" --device cpu --no-png --stats $gsize 2>"${out%.exr}.log" ||
    { cat "${out%.exr}.log" >&2; return 1; }
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc >"${out%.exr}.seconds"
}
if [ -n "$gltf_cases" ] && [ "$PHASE" != report ]; then
  for c in $gltf_cases; do
    gprecompute "$GOUT/$c.xfer" "${gscene[$c]}"
    grender "$GOUT/${c}_default.exr" "$GOUT/$c.xfer" "${gscene[$c]}"
    if [ ! -s "$GOUT/${c}_seed1.exr" ]; then
      gprecompute "$GOUT/${c}_seed1.xfer" "${gscene[$c]}" --seed 1
      grender "$GOUT/${c}_seed1.exr" "$GOUT/${c}_seed1.xfer" "${gscene[$c]}"
      rm -f "$GOUT/${c}_seed1.xfer"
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
reference() {  # reference OUT SCENE SPP SIZE_ARGS...
  local out=$1 sc=$2 spp=$3; shift 3
  local n
  for ((n = STEP; ; n += STEP)); do
    [ $n -gt "$spp" ] && n=$spp
    "$R" -q reference "$sc" -o "$out" --spp $n --seed 11 --resume --no-png "$@" 2>>"$out.log"
    [ $n -ge "$spp" ] && break
  done
}
spp_of() {  # the sample count in a reference's header (what was rendered, whatever was asked)
  # (the EXR header's string attribute relight:spp, read with the non-printing bytes blanked)
  local n
  n=$(LC_ALL=C tr -c '[:print:]' ' ' <"$1" | sed -nE 's/.*relight:spp +string +([0-9]+).*/\1/p' | head -1)
  [ -n "$n" ] || { echo "bench/accuracy.sh: $1: no relight:spp in its header" >&2; return 1; }
  echo "$n"
}
if [ $want_cornell = 1 ]; then
  declare -A ref_spp=([bundled]=$SPP [moved]=${SPP_MOVED:-$SPP})
  for setup in bundled moved; do
    reference "$OUT/ref_${setup}.exr" "${scene[$setup]}" ${ref_spp[$setup]} $size
    ref="$OUT/ref_${setup}_small.exr"
    [ "$WALL" = "$W" ] && [ ! -e "$ref" ] && ln -s "ref_${setup}.exr" "$ref"
    [ -L "$ref" ] || reference "$ref" "${scene[$setup]}" ${SPP_SMALL:-$SPP} --width $WALL --height $WALL
  done
  for setup in bundled moved; do
    [ -s "$OUT/ref_${setup}_noise.exr" ] ||
      "$R" -q reference "${scene[$setup]}" -o "$OUT/ref_${setup}_noise.exr" --spp $SPP_NOISE --seed 13 $size --no-png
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
    echo "Cornell box ${W}x${H}; references: bundled lights ${ref_spp[bundled]} spp, moved lights ${ref_spp[moved]} spp"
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

# --- The glTF rooms: references, block means, the report ------------------------------------
if [ -n "$gltf_cases" ]; then
  for c in $gltf_cases; do
    # shellcheck disable=SC2086
    reference "$GOUT/ref_$c.exr" "${gscene[$c]}" "$GSPP" $gsize
    # shellcheck disable=SC2086
    [ -s "$GOUT/ref_${c}_noise.exr" ] ||
      "$R" -q reference "${gscene[$c]}" -o "$GOUT/ref_${c}_noise.exr" --spp "$GSPP_NOISE" --seed 13 $gsize --no-png
    for f in "ref_$c" "ref_${c}_noise" "${c}_default" "${c}_seed1"; do
      # (made again when the image is newer than its block means: a reference resumed to more samples)
      [ "$GOUT/${f}_b2.exr" -nt "$GOUT/$f.exr" ] || "$MAKE_ENV" blocks "$GOUT/$f.exr" 2 >/dev/null
    done
  done
  # Per case and channel: the relit frame against the reference per pixel and on 2x2 block means,
  # the mean ratio; the reference's own noise (its difference from the independent render has
  # variance s^2 (1/n_ref + 1/n_noise), so it is diff / sqrt(n_ref / n_noise + 1)) and the relit
  # frame's (two precomputes of equal settings: diff / sqrt 2).
  gcsv="$OUT/accuracy-gltf.csv"
  echo "case,channel,relrmse,relrmse_b2,mean_ratio,ref_noise,ref_noise_b2,relit_noise,relit_noise_b2,ref_spp,noise_spp,precompute_s,frame_s,xfer_mib" >"$gcsv"
  for c in $gltf_cases; do
    d=$GOUT/${c}_default s1=$GOUT/${c}_seed1 r=$GOUT/ref_$c n=$GOUT/ref_${c}_noise
    rs=$(spp_of "$r.exr")
    ns=$(spp_of "$n.exr")
    for ch in beauty direct indirect; do
      e=$(metric "$d.exr" "$r.exr" $ch relrmse)
      eb=$(metric "${d}_b2.exr" "${r}_b2.exr" $ch relrmse)
      m=$(metric "$d.exr" "$r.exr" $ch mean_ratio)
      rn=$(metric "$n.exr" "$r.exr" $ch relrmse)
      rnb=$(metric "${n}_b2.exr" "${r}_b2.exr" $ch relrmse)
      sn=$(metric "$s1.exr" "$d.exr" $ch relrmse)
      snb=$(metric "${s1}_b2.exr" "${d}_b2.exr" $ch relrmse)
      awk -v c="$c" -v ch="$ch" -v e="$e" -v eb="$eb" -v m="$m" -v rn="$rn" -v rnb="$rnb" -v sn="$sn" -v snb="$snb" \
        -v rs="$rs" -v ns="$ns" -v p="$(cat "$GOUT/$c.xfer.seconds")" -v f="$(cat "$d.seconds")" \
        -v x="$(du -m "$GOUT/$c.xfer" | cut -f1)" 'BEGIN {
          k = sqrt(rs / ns + 1);
          printf "%s,%s,%s,%s,%s,%.6g,%.6g,%.6g,%.6g,%s,%s,%s,%s,%s\n", c, ch, e, eb, m, rn / k, rnb / k,
                 sn / sqrt(2), snb / sqrt(2), rs, ns, p, f, x }' >>"$gcsv"
    done
  done
  # The metrics measure something: each relit frame is near its reference but not equal to it, and
  # each pair of independent renders differs.
  bad=$(awk -F, 'NR > 1 && $2 == "beauty" && !($3 > 0 && $3 < 0.5) { printf "%s: beauty relRMSE %s against the reference, not in (0, 0.5)\n", $1, $3 }
                 NR > 1 && $2 == "beauty" && !($6 > 0 && $8 > 0) { printf "%s: two independent renders agree exactly (reference pair %s, relit pair %s): no measurement\n", $1, $6, $8 }' "$gcsv")
  [ -z "$bad" ] || { echo "$bad" >&2; echo "bench/accuracy.sh: FAILED: glTF rooms: relit frames that are not images of the scene, or pairs that measure nothing" >&2; exit 1; }
  cpu=$(sed -nE 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1)
  {
    echo "# Accuracy: the glTF rooms, relit on the CPU path vs the path-traced reference"
    echo
    echo "Film ${GW}x${GH}; precompute ${GPRE:-defaults} (seed 0); references seed 11, spp below. Machine: $(nproc) cores, ${cpu:-$(uname -m)}."
    echo "Reference noise: its relRMSE from an independent seed-13 render; relit noise: the relit frame's own"
    echo "relRMSE from a second precompute (seed 1). '2x2 vs converged' is the 2x2-block relRMSE with the"
    echo "reference noise removed in quadrature, sqrt(e^2 - noise^2). Issue 26's targets for these rooms: beauty"
    echo "relRMSE on 2x2 blocks <= 3 % and beauty mean ratio within 1.5 %."
    echo
    echo "| case | channel | relRMSE | 2x2 blocks | 2x2 vs converged | mean ratio | relit noise (px / 2x2) | reference noise (px / 2x2) |"
    echo "|---|---|---|---|---|---|---|---|"
    tail -n +2 "$gcsv" | while IFS=, read -r c ch e eb m rn rnb sn snb rs ns p f x; do
      awk -v c="$c" -v ch="$ch" -v e="$e" -v eb="$eb" -v m="$m" -v rn="$rn" -v rnb="$rnb" -v sn="$sn" -v snb="$snb" 'BEGIN {
        v = eb * eb - rnb * rnb;
        printf "| %s | %s | %.4f | %.4f | %.4f | %.4f | %.4f / %.4f | %.4f / %.4f |\n", c, ch, e, eb, (v > 0 ? sqrt(v) : 0), m, sn, snb, rn, rnb }'
    done
    echo
    echo "| case | reference spp (noise render) | precompute s | frame s (incl. load) | .xfer MiB | beauty 2x2 vs converged <= 3 % | beauty mean ratio within 1.5 % |"
    echo "|---|---|---|---|---|---|---|"
    awk -F, 'NR > 1 && $2 == "beauty" {
      v = $4 * $4 - $7 * $7; b = v > 0 ? sqrt(v) : 0; d = $5 - 1;
      printf "| %s | %s (%s) | %.1f | %.2f | %s | %s (%.2f %%) | %s (%+.2f %%) |\n", $1, $10, $11, $12, $13, $14,
             (b <= 0.03 ? "met" : "not met"), 100 * b, (d <= 0.015 && d >= -0.015 ? "met" : "not met"), 100 * d }' "$gcsv"
  } >"$OUT/accuracy-gltf.md"
  cat "$OUT/accuracy-gltf.md"
fi
