#!/usr/bin/env bash
# A relight that renders black: it runs the real relight ($REAL_RELIGHT) with the same arguments,
# then overwrites every EXR it wrote (-o/--output; for a shot's pattern, every frame that matches
# it) with a black image of the same size, channels and header ($BLACK_EXR, tests/fake_relight/
# black_exr.cpp), and exits with the real one's status. Every harness must fail with it
# (tests/harness_fail_test.sh).
set -u
: "${REAL_RELIGHT:?the real relight binary}" "${BLACK_EXR:?the black_exr helper}"
out=""
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  case ${args[i]} in
    -o | --output) out=${args[i + 1]:-} ;;
    --output=*) out=${args[i]#--output=} ;;
  esac
done
rc=0
"$REAL_RELIGHT" "$@" || rc=$?
files=()
case $out in
  *'#'*.exr)
    shopt -s nullglob
    # shellcheck disable=SC2206
    files=(${out//\#/[0-9]}) ;;
  *.exr) [ ! -f "$out" ] || files=("$out") ;;
esac
for f in "${files[@]}"; do
  "$BLACK_EXR" "$f" || { echo "black_relight.sh: could not blacken $f" >&2; exit 3; }
done
exit $rc
