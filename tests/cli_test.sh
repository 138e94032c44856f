#!/usr/bin/env bash
# End-to-end checks of the relight CLI: exit codes, one-line errors naming the file/key,
# outputs complete or absent (never half-written).
set -u
relight=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass=0

# expect_error CODE REGEX -- command...: non-zero exit, exactly one stderr line matching REGEX.
expect_error() {
  local regex=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  local lines
  lines=$(grep -cv '^warning:' "$tmp/err")
  if [ $rc -eq 0 ] || [ "$lines" -ne 1 ] || ! grep -Eq "$regex" "$tmp/err"; then
    echo "FAIL: $* -> rc=$rc, stderr:"; cat "$tmp/err"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
}

expect_ok() {
  if ! "$@" >"$tmp/out" 2>"$tmp/err"; then
    echo "FAIL (rc=$?): $*"; cat "$tmp/err"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
}

check() {  # check DESCRIPTION test-expression...
  local what=$1; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAIL: $what"; fails=$((fails + 1)); fi
}

cornell=$src/scenes/cornell_box.json
expect_error 'nothere\.json.*not found' "$relight" reference "$tmp/nothere.json" -o "$tmp/a.exr"
expect_error 'a\.png.*\.exr' "$relight" reference "$cornell" -o "$tmp/a.png"
echo '{ "camera": ' >"$tmp/broken.json"
expect_error 'broken\.json.*malformed JSON' "$relight" reference "$tmp/broken.json" -o "$tmp/b.exr"
check "no output after a failed run" test ! -e "$tmp/b.exr"
sed 's/"fov": 39.3077/"fov": 200/' "$cornell" >"$tmp/fov.json"
cp "$src/scenes/cornell_box.obj" "$src/scenes/cornell_box.mtl" "$tmp/"
expect_error 'fov\.json: camera\.fov' "$relight" reference "$tmp/fov.json" -o "$tmp/c.exr"
expect_error 'view' "$relight" reference "$cornell" -o "$tmp/d.exr" --view NoSuchView --spp 1 --width 4 --height 4
expect_error '' "$relight" reference "$cornell" -o "$tmp/e.exr" --width 0

expect_ok "$relight" -q reference "$cornell" -o "$tmp/ok.exr" --spp 2 --width 24 --height 16 --seed 3
check "EXR written" test -s "$tmp/ok.exr"
check "PNG written beside it" test -s "$tmp/ok.png"
check "no temporaries left" test -z "$(ls -A "$tmp" | grep '\.tmp')"
# (determinism for a seed is checked pixel by pixel in Reference.DeterministicForASeed)
expect_ok "$relight" -q reference "$cornell" -o "$tmp/ok2.exr" --spp 2 --width 24 --height 16 --seed 3 --no-png
check "--no-png" test ! -e "$tmp/ok2.png"

expect_ok "$relight" samples "$cornell" --width 16 --height 16 --view-spp 2 --gather 500 \
  --ply "$tmp/g.ply" --view-out "$tmp/v.bin" --gather-out "$tmp/g.bin"
check "PLY dump" grep -q "element vertex 500" "$tmp/g.ply"
check "view samples saved" test -s "$tmp/v.bin"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ]
