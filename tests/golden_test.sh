#!/usr/bin/env bash
# Regression goldens: small renders of the bundled scenes compared against tests/golden/.
#
#   golden_test.sh RELIGHT SOURCE_DIR WORK_DIR
#   GOLDEN_CASES="a b"            only these cases (default: the CPU cases; ctest's golden_gpu runs
#                                 relight_cornell_gpu and relight_cornell_gpu_maps)
#   RELIGHT_UPDATE_GOLDENS=1      regenerate the goldens of these cases and measure their tolerances
#                                 (needs GOLDEN_EMBREE_SHIM and a host with AVX-512; ctest sets the shim)
#   GOLDEN_DIR=DIR                compare against another folder (the self-test uses a copy)
#   GOLDEN_SCENES=DIR             render the scenes of another folder (the self-test's 1 % albedo change)
#   GOLDEN_THREADS=N              every relight run with --threads N
#   GOLDEN_EMBREE_ISA=ISA         trace with Embree's ISA kernels (avx512, avx2, avx, sse4.2, sse2: what
#   GOLDEN_EMBREE_SHIM=LIB        another host's CPU selects) through LD_PRELOAD of LIB (embree_config_shim)
#
# Exit status: 0 every case passed; 1 a case failed; 77 none failed but a case could not run here
# (a GPU case without a Vulkan device: ctest reports it as skipped).
#
# Every case renders with a fixed seed, and each one is deterministic on one device: on the CPU the
# pixels are the same to the bit for any thread count and from run to run (measured). What differs
# between hosts is Embree's kernels: it dispatches on the CPU (AVX-512; AVX2 with FMA; SSE or AVX
# without FMA) and their rounding differs, which the update measures by running each case with the
# other kernels (GOLDEN_EMBREE_SHIM). Each case's tolerance (relRMSE over beauty, direct and indirect
# light) is twice the largest spread measured when its golden was made, and at least 1e-6:
# round-off level, so that any change to what the estimator computes fails (a 1 % change of the
# Cornell box's white reflectance moves these images by relRMSE 0.01-0.05; golden_selftest checks
# it). tolerances.tsv holds, per case, the tolerance for hosts with AVX2 and FMA (every x86-64 CPU
# since 2013-2015) and for hosts without them, the device the tolerance was measured on and the
# measured spreads. A GPU case is compared with its own golden and with the CPU render of the same
# transfer made in the same run, each with the tolerance measured for it; on another device than
# its golden's, its own golden is held to the GPU-vs-CPU tolerance (another device rounds
# otherwise) and a line says so.
#
# Nothing is reused from an earlier run: WORK_DIR is emptied first and the transfers are
# precomputed by this binary in this run. A failure leaves |test - golden| as EXR and an amplified
# PNG, and an HTML page of every case side by side, in WORK_DIR/report.
set -euo pipefail
if [ $# -ne 3 ]; then echo "usage: golden_test.sh RELIGHT SOURCE_DIR WORK_DIR" >&2; exit 2; fi
relight=$1
src=$2
work=$3
golden=${GOLDEN_DIR:-$src/tests/golden}
scenes=${GOLDEN_SCENES:-$src/scenes}
update=${RELIGHT_UPDATE_GOLDENS:-0}
threads=${GOLDEN_THREADS:-}
isa=${GOLDEN_EMBREE_ISA:-}
shim=${GOLDEN_EMBREE_SHIM:-}
cpu_cases="reference_cornell reference_spheres relight_cornell_cpu relight_spheres_cpu shot_cornell_frame24"
gpu_cases="relight_cornell_gpu relight_cornell_gpu_maps"
cases=${GOLDEN_CASES:-$cpu_cases}
tsv=$golden/tolerances.tsv
floor=1e-6

die() { echo "golden_test.sh: $*" >&2; exit 2; }
case $update in 0 | 1) ;; *) die "RELIGHT_UPDATE_GOLDENS: '$update' is not 0 or 1" ;; esac
[[ -z $threads || $threads =~ ^[1-9][0-9]*$ ]] || die "GOLDEN_THREADS: '$threads' is not a positive count"
case $isa in "" | avx512 | avx2 | avx | sse4.2 | sse2) ;; *) die "GOLDEN_EMBREE_ISA: '$isa' is not avx512, avx2, avx, sse4.2 or sse2" ;; esac
[ -z "$isa" ] || [ -f "$shim" ] || die "GOLDEN_EMBREE_ISA=$isa needs GOLDEN_EMBREE_SHIM, the embree_config_shim library ('$shim' is not a file)"
[ -x "$relight" ] || die "$relight: not an executable"
for c in $cases; do
  case " $cpu_cases $gpu_cases " in *" $c "*) ;; *) die "GOLDEN_CASES: unknown case '$c'" ;; esac
done
case $work in "" | /) die "WORK_DIR '$work' would be emptied: give a folder of its own" ;; esac
rm -rf "$work"
mkdir -p "$work/out" "$work/report"

# The tolerance column for this host: Embree's AVX2 and AVX-512 kernels use FMA, the others not.
host_class() {
  local i=${1:-}
  case $i in avx512 | avx2) echo fma; return ;; avx | sse4.2 | sse2) echo nofma; return ;; esac
  local flags
  flags=$(grep -m1 '^flags' /proc/cpuinfo) || die "/proc/cpuinfo: no CPU flags to choose the tolerance column by"
  if [[ " $flags " == *" avx2 "* && " $flags " == *" fma "* ]]; then echo fma; else echo nofma; fi
}

# rl ARGS...: relight with this run's configuration (cfg_threads, cfg_isa, cfg_env).
cfg_threads=$threads cfg_isa=$isa
cfg_env=()
rl() {
  local pre=() t=()
  [ -z "$cfg_isa" ] || pre=(LD_PRELOAD="$shim" RELIGHT_EMBREE_CONFIG="isa=$cfg_isa")
  [ -z "$cfg_threads" ] || t=(--threads "$cfg_threads")
  env "${pre[@]}" "${cfg_env[@]}" "$relight" -q "${t[@]}" "$@"
}

# The shim must really select the kernels asked for (Embree names them in its verbose banner).
check_isa() {
  local want=$1 banner selected
  banner=$(env LD_PRELOAD="$shim" RELIGHT_EMBREE_CONFIG="isa=$want,verbose=1" "$relight" -q reference \
    "$scenes/cornell_box.json" -o "$work/isa_check.exr" --spp 1 --width 4 --height 4 --no-png 2>&1) ||
    die "Embree ISA $want: relight failed: $banner"
  selected=$(sed -nE 's/^ +ISA +: (.*)$/\1/p' <<<"$banner" | sed -n 2p)
  local ok=0
  case $want in
    avx512) [[ $selected == *AVX512F* ]] && ok=1 ;;
    avx2) [[ $selected == *AVX2* && $selected != *AVX512F* ]] && ok=1 ;;
    avx) [[ " $selected " == *" AVX "* && $selected != *AVX2* ]] && ok=1 ;;
    sse4.2) [[ $selected == *SSE4.2* && " $selected " != *" AVX "* ]] && ok=1 ;;
    sse2) [[ $selected == *SSE2* && $selected != *SSE3* ]] && ok=1 ;;
  esac
  [ $ok = 1 ] || die "Embree ISA $want: the shim did not select it (Embree selected: '${selected:-nothing}')"
}
[ -z "$isa" ] || check_isa "$isa"

cs=(--width 48 --height 48)
ss=(--width 40 --height 25)
pre=(--gather 1024 --gather-paths 32 --coeffs 128 --coeffs-m 128 --seed 1)
# xfer NAME DIR: DIR/NAME.xfer, precomputed once in this run (DIR is new in this run).
xfer() {
  local d=$2
  [ -e "$d/$1.xfer" ] && return 0
  case $1 in
    cornell) rl precompute "$scenes/cornell_box.json" -o "$d/cornell.xfer" "${pre[@]}" --paths 256 "${cs[@]}" ;;
    spheres) rl precompute "$scenes/glossy_spheres.json" -o "$d/spheres.xfer" "${pre[@]}" --paths 512 --view-spp 16 "${ss[@]}" ;;
  esac
}
# render CASE DIR: DIR/CASE.exr.
render() {
  local c=$1 d=$2 out=$2/$1.exr
  mkdir -p "$d"
  case $c in
    reference_cornell) rl reference "$scenes/cornell_box.json" -o "$out" --spp 256 --seed 1 "${cs[@]}" --no-png || return 1 ;;
    reference_spheres) rl reference "$scenes/glossy_spheres.json" -o "$out" --spp 256 --seed 1 "${ss[@]}" --no-png || return 1 ;;
    relight_cornell_cpu | relight_cornell_gpu | relight_cornell_gpu_maps)
      xfer cornell "$d" || return 1
      local dev=(--device cpu)
      [ "$c" = relight_cornell_gpu ] && dev=(--device gpu --gpu-shadows rays)
      [ "$c" = relight_cornell_gpu_maps ] && dev=(--device gpu --gpu-shadows maps)
      rl render "$scenes/cornell_box.json" --transfer "$d/cornell.xfer" -o "$out" "${dev[@]}" "${cs[@]}" --no-png || return 1 ;;
    relight_spheres_cpu)
      xfer spheres "$d" || return 1
      rl render "$scenes/glossy_spheres.json" --transfer "$d/spheres.xfer" -o "$out" --device cpu "${ss[@]}" --no-png || return 1 ;;
    shot_cornell_frame24)
      xfer cornell "$d" || return 1
      rl render "$scenes/cornell_sweep.shot.json" --transfer "$d/cornell.xfer" --frames 24 --force \
        -o "$d/shot.####.exr" "${cs[@]}" --no-png --device cpu || return 1
      mv "$d/shot.0024.exr" "$out" || return 1 ;;
  esac
  [ -s "$out" ] || { echo "render $c: no output $out"; return 1; }
}
# For a GPU case, the CPU render of the same transfer (made in DIR, in this run, if not yet).
cpu_of() {
  [ -s "$2/relight_cornell_cpu.exr" ] || render relight_cornell_cpu "$2"
}

channels=beauty,direct,indirect
# relrmse TEST REF: the relRMSE (a finite number; anything else is a failure). Measuring, not
# gating: --failrelative 1e300 passes any finite difference (a non-finite value still fails).
relrmse() {
  local json v
  if ! json=$("$relight" compare "$1" "$2" --channels $channels --json --failrelative 1e300 2>&1); then
    echo "compare $1 $2 failed: $json" >&2; return 1
  fi
  v=$(sed -nE 's/.*"relrmse":([-+0-9.eE]+)[,}].*/\1/p' <<<"$json")
  [[ $v =~ ^[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$ ]] || { echo "compare $1 $2: no relRMSE in '$json'" >&2; return 1; }
  echo "$v"
}
max() { awk 'BEGIN { m = 0 } { if ($1 + 0 > m) m = $1 + 0 } END { printf "%.3g\n", m }'; }
tolerance_of() { awk -v s="$1" -v f="$floor" 'BEGIN { t = 2 * s; if (t < f) t = f; printf "%.2g\n", t }'; }

# The Vulkan device's name's first word (llvmpipe, NVIDIA, ...), or a skip, or a failure.
gpu_state=unknown gpu_name="" gpu_why=""
probe_gpu() {
  [ $gpu_state = unknown ] || return 0
  local out rc=0
  out=$("$relight" devices 2>&1) || rc=$?
  if [ $rc = 0 ]; then
    gpu_name=$(sed -nE 's/^\* ([^ :]+).*/\1/p' <<<"$out" | head -1)
    if [ -n "$gpu_name" ]; then gpu_state=ok; else gpu_state=broken gpu_why="relight devices names no chosen device: $out"; fi
  elif [ $rc = 1 ] && [[ $out == "no usable Vulkan device: "* ]]; then
    gpu_state=none gpu_why=${out#no usable Vulkan device: }
  else
    gpu_state=broken gpu_why="relight devices failed (exit $rc): ${out:-no output}"
  fi
}

fails=0 skipped=0
fail_case() { echo "FAIL $1: $2"; fails=$((fails + 1)); }

if [ "$update" = 1 ]; then
  # Regenerate: the golden, and the spread of the case across thread counts, a rerun, the
  # other Embree kernels (AVX2 on this AVX-512 host, AVX without FMA) and, for a GPU case,
  # lavapipe's 128-bit vectors; for a GPU case also its difference from the CPU path.
  [ -z "$threads$isa" ] || die "RELIGHT_UPDATE_GOLDENS=1 measures its own configurations: unset GOLDEN_THREADS and GOLDEN_EMBREE_ISA"
  [ -f "$shim" ] || die "RELIGHT_UPDATE_GOLDENS=1 measures the spread across Embree's kernels: GOLDEN_EMBREE_SHIM must name the embree_config_shim library (ctest sets it)"
  grep -m1 '^flags' /proc/cpuinfo | grep -qw avx512f ||
    die "RELIGHT_UPDATE_GOLDENS=1: this host has no AVX-512, so Embree's AVX-512 kernels cannot be measured: regenerate on a host with AVX-512"
  check_isa avx2
  check_isa avx
  mkdir -p "$golden"
  [ -s "$tsv" ] || printf 'case\tagainst\ttolerance\ttolerance_nofma\tdevice\tmeasured\n' >"$tsv"
  head -1 "$tsv" | grep -q $'^case\tagainst\ttolerance\ttolerance_nofma\tdevice\tmeasured$' ||
    die "$tsv: not the format case, against, tolerance, tolerance_nofma, device, measured (delete it to start anew)"
  for c in $cases; do
    gpu=0
    case " $gpu_cases " in *" $c "*) gpu=1 ;; esac
    device=cpu
    if [ $gpu = 1 ]; then
      probe_gpu
      [ $gpu_state = ok ] || die "$c: cannot be regenerated here: ${gpu_why}"
      device=$gpu_name
    fi
    variants="base threads1 threads7 rerun avx2 avx"
    [ $gpu = 1 ] && variants="$variants w128"
    for v in $variants; do
      cfg_threads="" cfg_isa="" cfg_env=()
      case $v in
        threads1) cfg_threads=1 ;; threads7) cfg_threads=7 ;;
        avx2) cfg_isa=avx2 ;; avx) cfg_isa=avx ;; w128) cfg_env=(LP_NATIVE_VECTOR_WIDTH=128 GALLIUM_OVERRIDE_CPU_CAPS=avx) ;;
      esac
      if ! { render "$c" "$work/u_$v" && { [ $gpu = 0 ] || cpu_of "$c" "$work/u_$v"; }; } >"$work/$c.$v.log" 2>&1; then
        cat "$work/$c.$v.log"; die "$c: the $v render failed"
      fi
    done
    cfg_threads="" cfg_isa="" cfg_env=()
    b=$work/u_base/$c.exr
    declare -A s=() d=()
    for v in $variants; do
      [ $v = base ] || s[$v]=$(relrmse "$work/u_$v/$c.exr" "$b")
      [ $gpu = 0 ] || d[$v]=$(relrmse "$work/u_$v/$c.exr" "$work/u_$v/relight_cornell_cpu.exr")
    done
    fma_keys="threads1 threads7 rerun avx2"
    [ $gpu = 1 ] && fma_keys="$fma_keys w128"
    spread_fma=$(for k in $fma_keys; do echo "${s[$k]}"; done | max)
    spread_nofma=$(printf '%s\n' "$spread_fma" "${s[avx]}" | max)
    names() {  # names ARRAY KEYS...: "threads 1 X, ..." for the measured text
      local -n a=$1; shift
      local k out="" label
      for k; do
        case $k in base) label="as made" ;; threads1) label="--threads 1" ;; threads7) label="--threads 7" ;;
          rerun) label="rerun" ;; avx2) label="Embree AVX2" ;; avx) label="Embree AVX (no FMA)" ;;
          w128) label="LP_NATIVE_VECTOR_WIDTH=128 (AVX-512 off)" ;; esac
        out="$out${out:+, }$label $(printf '%.2g' "${a[$k]}")"
      done
      echo "$out"
    }
    rows=$(printf '%s\tgolden\t%s\t%s\t%s\tspread against the golden: %s\n' "$c" "$(tolerance_of "$spread_fma")" \
      "$(tolerance_of "$spread_nofma")" "$device" "$(names s $fma_keys avx)")
    if [ $gpu = 1 ]; then
      d_fma=$(for k in base $fma_keys; do echo "${d[$k]}"; done | max)
      d_nofma=$(printf '%s\n' "$d_fma" "${d[avx]}" | max)
      rows=$rows$'\n'$(printf '%s\trelight_cornell_cpu\t%s\t%s\t%s\tGPU against the CPU render of the same transfer: %s\n' \
        "$c" "$(tolerance_of "$d_fma")" "$(tolerance_of "$d_nofma")" "$device" "$(names d base $fma_keys avx)")
    fi
    cp "$b" "$golden/$c.exr"
    { awk -F'\t' -v c="$c" '$1 != c' "$tsv"; echo "$rows"; } >"$work/tol.tsv"
    mv "$work/tol.tsv" "$tsv"
    echo "updated $c:"
    sed 's/^/  /' <<<"$rows"
    unset s d
  done
  exit 0
fi

[ -s "$tsv" ] || { echo "FAIL: $tsv is missing (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; exit 1; }
head -1 "$tsv" | grep -q $'^case\tagainst\ttolerance\ttolerance_nofma\tdevice\tmeasured$' ||
  { echo "FAIL: $tsv: not the format case, against, tolerance, tolerance_nofma, device, measured (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; exit 1; }
class=$(host_class "$isa")
col=3
[ "$class" = nofma ] && col=4
# tol CASE AGAINST: the tolerance for this host, or nothing; dev CASE AGAINST: its device.
tol() { awk -F'\t' -v c="$1" -v a="$2" -v k=$col '$1 == c && $2 == a { print $k }' "$tsv"; }
dev() { awk -F'\t' -v c="$1" -v a="$2" '$1 == c && $2 == a { print $5 }' "$tsv"; }
number() { [[ $1 =~ ^[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$ ]]; }
echo "host: Embree kernels ${isa:-of this CPU} ($class tolerances)${threads:+, --threads $threads}"

# gate CASE TEST REF TOLERANCE WHAT: one comparison, its verdict printed.
gate() {
  local c=$1 t=$2 r=$3 limit=$4 what=$5 rc=0 diff=$work/report/$1.diff.exr
  [ "$what" = golden ] || diff=$work/report/$1.vs_$what.diff.exr
  "$relight" compare "$t" "$r" --channels $channels --failrelative "$limit" --diff "$diff" >"$work/$c.cmp" 2>&1 || rc=$?
  local msg
  msg=$(cat "$work/$c.cmp")
  case $rc in
    0)
      local v
      v=$(sed -nE 's/.*relRMSE ([0-9.eE+-]+) .*/\1/p' <<<"$msg")
      if number "$v"; then echo "ok   $c against $what: relRMSE $v <= $limit"; else fail_case "$c" "no relRMSE in: $msg"; fi ;;
    1) fail_case "$c" "against $what: $msg (tolerance $limit; diff: ${diff%.exr}.png)" ;;
    *) if [ "$what" = golden ]; then
         fail_case "$c" "golden $r unusable: $msg (regenerate with RELIGHT_UPDATE_GOLDENS=1)"
       else
         fail_case "$c" "against $what: $msg"
       fi ;;
  esac
}

for c in $cases; do
  gpu=0
  case " $gpu_cases " in *" $c "*) gpu=1 ;; esac
  if [ $gpu = 1 ]; then
    probe_gpu
    case $gpu_state in
      none) echo "SKIP $c: no usable Vulkan device: $gpu_why"; skipped=$((skipped + 1)); continue ;;
      broken) fail_case "$c" "$gpu_why"; continue ;;
    esac
  fi
  log=$work/$c.log
  if ! render "$c" "$work/out" >"$log" 2>&1; then
    fail_case "$c" "render failed: $(cat "$log")"; continue
  fi
  if [ ! -e "$golden/$c.exr" ]; then
    fail_case "$c" "golden $golden/$c.exr is missing (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; continue
  fi
  t=$(tol "$c" golden)
  if ! number "$t"; then
    fail_case "$c" "no tolerance against its golden in $tsv (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; continue
  fi
  if [ $gpu = 1 ]; then
    tc=$(tol "$c" relight_cornell_cpu)
    if ! number "$tc"; then
      fail_case "$c" "no tolerance against relight_cornell_cpu in $tsv (regenerate with RELIGHT_UPDATE_GOLDENS=1)"; continue
    fi
    made_on=$(dev "$c" golden)
    if [ "$made_on" != "$gpu_name" ]; then
      echo "note $c: its golden was made on $made_on, this device is $gpu_name: held to the GPU-vs-CPU tolerance $tc"
      t=$tc
    fi
  fi
  gate "$c" "$work/out/$c.exr" "$golden/$c.exr" "$t" golden
  if [ $gpu = 1 ]; then
    if ! cpu_of "$c" "$work/out" >>"$log" 2>&1; then
      fail_case "$c" "the CPU render of the same transfer failed: $(cat "$log")"; continue
    fi
    gate "$c" "$work/out/$c.exr" "$work/out/relight_cornell_cpu.exr" "$tc" relight_cornell_cpu
  fi
done

# One HTML page with every case side by side (viewing only: the verdicts are above; frames
# missing from this run or over 1e-6 make its exit 1, an unusable golden 2).
rc=0
"$relight" compare "$work/out" "$golden" --report "$work/report" --channels beauty >"$work/report.log" 2>&1 || rc=$?
if [ $rc -le 2 ] && [ -s "$work/report/index.html" ]; then
  echo "report: $work/report/index.html"
else
  fail_case report "relight compare of the folders: exit $rc: $(cat "$work/report.log")"
fi
if [ $fails -gt 0 ]; then echo "$fails failed"; exit 1; fi
if [ $skipped -gt 0 ]; then echo "$skipped skipped"; exit 77; fi
echo "all passed"
