#!/usr/bin/env bash
# End-to-end checks of the relight CLI: exit codes, one-line errors naming the file/key,
# outputs complete or absent (never half-written).
# Every relight run's exit status is checked: through expect_ok / expect_error / expect_rc, or by
# set -e (a command that fails outside them ends the script, naming its line).
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: cli_test.sh RELIGHT SOURCE_DIR" >&2; exit 2; fi
relight=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
trap 'echo "FAIL: cli_test.sh line $LINENO: exit $?: $BASH_COMMAND"' ERR
fails=0
pass=0

# expect_error CODE REGEX -- command...: non-zero exit, exactly one stderr line matching REGEX.
expect_error() {
  local regex=$1; shift
  local rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  local lines
  lines=$(grep -cv '^warning:' "$tmp/err" || true)
  if [ $rc -eq 0 ] || [ "$lines" -ne 1 ] || ! grep -Eq -- "$regex" "$tmp/err"; then
    echo "FAIL: $* -> rc=$rc, stderr:"; cat "$tmp/err"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
}

expect_ok() {
  local rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  if [ $rc -ne 0 ]; then
    echo "FAIL (rc=$rc): $*"; cat "$tmp/err"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
}

# expect_rc CODE DESCRIPTION command...: exactly exit status CODE (stdout in out, stderr in err).
expect_rc() {
  local want=$1 what=$2 rc=0; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  if [ $rc -ne "$want" ]; then
    echo "FAIL: $what: exit $rc, not $want: $*"; cat "$tmp/err"; fails=$((fails + 1))
  else
    pass=$((pass + 1))
  fi
}
not() { ! "$@"; }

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
# More than the memory there is: one line that says so (not "std::bad_alloc"), nothing written.
expect_error 'out of memory: relight reference' bash -c "ulimit -v 4000000; exec '$relight' -q reference '$cornell' -o '$tmp/huge.exr' --spp 1 --width 32768 --height 32768 --no-png"
check "nothing written when out of memory" test ! -e "$tmp/huge.exr"

expect_ok "$relight" -q reference "$cornell" -o "$tmp/ok.exr" --spp 2 --width 24 --height 16 --seed 3
check "EXR written" test -s "$tmp/ok.exr"
check "PNG written beside it" test -s "$tmp/ok.png"
check "no temporaries left" test -z "$(ls -A "$tmp" | grep '\.tmp' || true)"
# (determinism for a seed is checked pixel by pixel in Reference.DeterministicForASeed)
expect_ok "$relight" -q reference "$cornell" -o "$tmp/ok2.exr" --spp 2 --width 24 --height 16 --seed 3 --no-png
check "--no-png" test ! -e "$tmp/ok2.png"
# --resume adds samples to a reference (its spp, seed and scene hash are in the header).
cp "$tmp/ok2.exr" "$tmp/res.exr"
expect_ok "$relight" -q reference "$cornell" -o "$tmp/res.exr" --spp 6 --width 24 --height 16 --seed 3 --no-png --resume
check "--resume added 4 spp" grep -q '6 spp (4 added)' "$tmp/err"
check "--resume changed the image" not cmp -s "$tmp/res.exr" "$tmp/ok2.exr"
cp "$tmp/res.exr" "$tmp/res.before"
expect_ok "$relight" -q reference "$cornell" -o "$tmp/res.exr" --spp 6 --width 24 --height 16 --seed 3 --no-png --resume
check "--resume at the asked count leaves the file" cmp -s "$tmp/res.exr" "$tmp/res.before"
expect_error 'res\.exr.*--seed 3, not 4' "$relight" -q reference "$cornell" -o "$tmp/res.exr" --spp 8 --width 24 --height 16 --seed 4 --no-png --resume
expect_error 'res\.exr.*another scene' "$relight" -q reference "$cornell" -o "$tmp/res.exr" --spp 8 --width 24 --height 24 --seed 3 --no-png --resume
check "a refused --resume leaves the file" cmp -s "$tmp/res.exr" "$tmp/res.before"
# --standins (the transfer's model of light) is another estimate: --resume refuses to mix the two,
# and it has no bidirectional form.
expect_error 'res\.exr.*stand-ins off, not 0\.06' "$relight" -q reference "$cornell" -o "$tmp/res.exr" --spp 8 --width 24 --height 16 --seed 3 --no-png --resume --standins
check "a refused --resume leaves the file" cmp -s "$tmp/res.exr" "$tmp/res.before"
expect_error 'standins: is for --strategy pt' "$relight" -q reference "$cornell" -o "$tmp/st.exr" --spp 1 --width 8 --height 8 --standins --strategy bidir

expect_ok "$relight" samples "$cornell" --width 16 --height 16 --view-spp 2 --gather 500 \
  --ply "$tmp/g.ply" --view-out "$tmp/v.bin" --gather-out "$tmp/g.bin"
check "PLY dump" grep -q "element vertex 500" "$tmp/g.ply"
check "view samples saved" test -s "$tmp/v.bin"
# Without options, the samples a precompute makes by default (4 a pixel, 8192 gather samples;
# not the film's 512 reference samples a pixel).
"$relight" -q samples "$cornell" --width 8 --height 8 2>"$tmp/err"
check "samples: precompute's defaults" grep -q 'view samples: 8x8 x 4 = 256' "$tmp/err"
check "... 8192 gather samples" grep -q 'gather samples: 8192 ' "$tmp/err"
# Outputs named like inputs would replace them: refused, the input kept.
cp "$cornell" "$tmp/victim.json"
expect_error 'victim\.json: --view-out: must be a \.bin file' "$relight" -q samples "$tmp/victim.json" --width 8 --height 8 --gather 16 --view-out "$tmp/victim.json"
expect_error 'v2\.bin: --gather-out: is --view-out too' "$relight" -q samples "$tmp/victim.json" --width 8 --height 8 --gather 16 --view-out "$tmp/v2.bin" --gather-out "$tmp/./v2.bin"
expect_error 'victim\.json: --json: is an input of the bench' "$relight" bench "$tmp/victim.json" --transfer "$tmp/nothere.xfer" --json "$tmp/victim.json"
check "outputs named like inputs leave them" cmp -s "$cornell" "$tmp/victim.json"

# Transfer: precompute, info, render on both paths, slices + merge, compare's exit codes.
tiny="--width 16 --height 16 --gather 200 --paths 8 --gather-paths 4 --coeffs 32 --coeffs-m 32"
expect_ok "$relight" -q precompute "$cornell" -o "$tmp/t.xfer" $tiny
expect_ok "$relight" info "$tmp/t.xfer"
cp "$tmp/t.xfer" "$tmp/r.xfer"
"$relight" -q precompute "$cornell" -o "$tmp/r.xfer" $tiny --reuse 2>"$tmp/err"
check "precompute --reuse keeps a valid transfer" grep -q 'reused' "$tmp/err"
check "... unchanged" cmp -s "$tmp/r.xfer" "$tmp/t.xfer"
"$relight" -q precompute "$cornell" -o "$tmp/r.xfer" $tiny --seed 9 --reuse 2>"$tmp/err"
check "precompute --reuse recomputes for other settings" grep -q 'other settings or rows; recomputing' "$tmp/err"
printf 'XXXX' | dd of="$tmp/r.xfer" bs=1 seek=3000 conv=notrunc status=none
"$relight" -q precompute "$cornell" -o "$tmp/r.xfer" $tiny --seed 9 --reuse 2>"$tmp/err"
check "precompute --reuse recomputes a corrupted file" grep -q 'not usable.*recomputing' "$tmp/err"
"$relight" -q render "$cornell" --transfer "$tmp/r.xfer" -o "$tmp/r.exr" --width 16 --height 16 --no-png 2>/dev/null
check "... and the result is valid" test -s "$tmp/r.exr"
check "info names the film" grep -q "16x16" "$tmp/out"
expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/cpu.exr" --width 16 --height 16 --device cpu
expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/auto.exr" --width 16 --height 16
check "render PNG" test -s "$tmp/cpu.png"
expect_error 't\.xfer: this transfer was made at 16x16, not at the 17x16 asked for' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 17 --height 16
expect_error 't\.xfer: this transfer was made for another scene.*glossy_spheres\.json' "$relight" -q render "$src/scenes/glossy_spheres.json" --transfer "$tmp/t.xfer" -o "$tmp/x.exr"
# Without --width/--height a render takes the transfer's film (16x16; the scene's is 512x512).
"$relight" render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/own.exr" --no-png 2>"$tmp/err"
check "a render without a size takes the transfer's" grep -q '): 16x16, frame' "$tmp/err"
expect_error 'device' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --device tpu
expect_error 'gpu-shadows' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --gpu-shadows raster
expect_error 'shading-rate' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --shading-rate half
expect_error 'shadow-map-size' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --shadow-map-size 32
expect_error 'map-lookups' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --map-lookups pixel
# Floating-point options refuse NaN and infinities (every comparison with NaN is false: a range
# check alone lets it through).
expect_error 'exposure.*nan.*not a finite number' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --exposure nan
expect_error 'kernel.*inf.*not a finite number' "$relight" -q precompute "$cornell" -o "$tmp/x.xfer" --width 16 --height 16 --kernel inf
check "nothing written after refused options" test ! -e "$tmp/x.exr" -a ! -e "$tmp/x.xfer"
# A preview named like the EXR would replace it: --png must name a .png file.
expect_error 'x\.exr: --png: must be a \.png file' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --png "$tmp/x.exr"
check "nothing written for a refused --png" test ! -e "$tmp/x.exr"
# A scene with an environment: precompute adds the environment's part (SH transfer vectors)
# and render adds env.R/G/B; with --env-order 0 neither carries it, and both say so.
sed 's|"cornell_box.obj"|"'"$src"'/scenes/cornell_box.obj"|; s|^  "lights": \[|  "environment": { "file": "'"$tmp"'/ok.exr" },\n  "lights": [|' "$cornell" >"$tmp/env.json"
"$relight" -q precompute "$tmp/env.json" -o "$tmp/env.xfer" $tiny --env-paths 8 2>"$tmp/err"
check "an environment: precompute makes its part without a warning" bash -c "! grep -q warning \"$tmp/err\" && grep -q \"environment SH order 4\" \"$tmp/err\""
"$relight" info "$tmp/env.xfer" >"$tmp/out"
check "info shows the environment part" grep -q 'environment: *SH order 4' "$tmp/out"
"$relight" -q render "$tmp/env.json" --transfer "$tmp/env.xfer" -o "$tmp/env.exr" --no-png 2>"$tmp/err"
check "... and render adds env.R/G/B" "$relight" -q compare "$tmp/env.exr" "$tmp/env.exr" --channels env.R,env.G,env.B
"$relight" -q precompute "$tmp/env.json" -o "$tmp/noenv.xfer" $tiny --env-order 0 2>"$tmp/err"
check "--env-order 0: precompute warns the environment is not in the transfer" grep -q '^warning: .*env\.json: environment: not precomputed' "$tmp/err"
"$relight" -q render "$tmp/env.json" --transfer "$tmp/noenv.xfer" -o "$tmp/noenv.exr" --no-png 2>"$tmp/err"
check "... and so does the render" grep -q '^warning: .*env\.json: environment: the transfer has no environment part' "$tmp/err"
expect_error 'env-order' "$relight" -q precompute "$tmp/env.json" -o "$tmp/x.xfer" $tiny --env-order 17
# The irradiance preview needs no environment part (and no warning), but an environment.
"$relight" -q render "$tmp/env.json" --transfer "$tmp/noenv.xfer" -o "$tmp/preview.exr" --no-png --env-mode irradiance 2>"$tmp/err"
check "--env-mode irradiance: no warning" bash -c "! grep -q warning \"$tmp/err\""
check "--env-mode irradiance: env.R/G/B written" "$relight" -q compare "$tmp/preview.exr" "$tmp/preview.exr" --channels env.R,env.G,env.B
expect_error 'cornell_box\.json: --env-mode: irradiance: the scene has no environment' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 --env-mode irradiance
expect_error 'env-mode' "$relight" -q render "$tmp/env.json" --transfer "$tmp/env.xfer" -o "$tmp/x.exr" --env-mode sh
# CPCA: stored compressed, shown by info, rendered.
"$relight" -q precompute "$tmp/env.json" -o "$tmp/cpca.xfer" $tiny --env-paths 8 --env-cpca 4x3 2>"$tmp/err"
"$relight" info "$tmp/cpca.xfer" >"$tmp/out"
check "--env-cpca: info shows the clusters" grep -q 'environment CPCA: 4 clusters x 3 vectors' "$tmp/out"
expect_ok "$relight" -q render "$tmp/env.json" --transfer "$tmp/cpca.xfer" -o "$tmp/cpca.exr" --no-png
expect_error 'env-cpca.*not CLUSTERSxVECTORS' "$relight" -q precompute "$tmp/env.json" -o "$tmp/x.xfer" $tiny --env-cpca 4
expect_error 'env-cpca.*slice' "$relight" -q precompute "$tmp/env.json" -o "$tmp/x.xfer" $tiny --env-cpca 4x3 --rows 0:10
# The reference does include it: a brighter environment is another reference (--resume refuses it).
expect_ok "$relight" -q reference "$tmp/env.json" -o "$tmp/envref.exr" --spp 2 --width 8 --height 8 --no-png
sed 's|"environment": { "file": "\([^"]*\)" }|"environment": { "file": "\1", "intensity": 2 }|' "$tmp/env.json" >"$tmp/env2.json"
check "(the second environment is brighter)" grep -q '"intensity": 2 }' "$tmp/env2.json"
expect_error 'envref\.exr: --resume: made for another scene' "$relight" -q reference "$tmp/env2.json" -o "$tmp/envref.exr" --spp 4 --width 8 --height 8 --no-png --resume
# ... with the environment's share as env.R/G/B after the usual channels (a scene without one
# has none), so a relit frame's env channels compare with the reference's.
expect_rc 0 "reference: env.R/G/B with an environment" "$relight" compare "$tmp/envref.exr" "$tmp/envref.exr" --channels env.R,env.G,env.B
expect_error "channel 'env\.R' missing" "$relight" compare "$tmp/ok.exr" "$tmp/ok.exr" --channels env.R
expect_ok "$relight" -q reference "$tmp/env.json" -o "$tmp/envref16.exr" --spp 2 --width 16 --height 16 --no-png
expect_rc 0 "compare: a relit frame's env channels against the reference's" "$relight" compare "$tmp/env.exr" "$tmp/envref16.exr" --channels env.R,env.G,env.B --failrelative 1e300
# An axis-and-angle rotation is in the reference's hash: --resume refuses another axis.
sed 's|"environment": { "file": "\([^"]*\)" }|"environment": { "file": "\1", "rotation": { "axis": [1, 0, 0], "angle": 30 } }|' "$tmp/env.json" >"$tmp/envx.json"
sed 's|"axis": \[1, 0, 0\]|"axis": [0, 0, 1]|' "$tmp/envx.json" >"$tmp/envz.json"
check "(the two rotations differ in their axis alone)" grep -q '"axis": \[0, 0, 1\], "angle": 30' "$tmp/envz.json"
expect_ok "$relight" -q reference "$tmp/envx.json" -o "$tmp/envrefx.exr" --spp 2 --width 8 --height 8 --no-png
expect_error 'envrefx\.exr: --resume: made for another scene' "$relight" -q reference "$tmp/envz.json" -o "$tmp/envrefx.exr" --spp 4 --width 8 --height 8 --no-png --resume
# A shot keys the environment: its rotation turns over 3 frames, so env.R differs frame to frame;
# a rerun skips the complete frames, a changed key re-renders the frames it changes.
cat >"$tmp/envshot.json" <<EOF
{ "scene": "$tmp/env.json", "transfer": "$tmp/env.xfer", "frames": { "start": 1, "end": 3 },
  "output": "envseq/f.####.exr", "aovs": ["beauty", "env"],
  "environment": { "intensity": 1.5, "tint": [1, 0.9, 0.8],
                   "rotation": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 3, "value": 180 } ] } } }
EOF
expect_ok "$relight" -q render "$tmp/envshot.json"
check "env shot: 3 frames written" test -s "$tmp/envseq/f.0001.exr" -a -s "$tmp/envseq/f.0002.exr" -a -s "$tmp/envseq/f.0003.exr"
expect_rc 1 "env shot: the keyed rotation changes env.R (frames 1, 2)" "$relight" compare "$tmp/envseq/f.0001.exr" "$tmp/envseq/f.0002.exr" --channels env.R --failrelative 0
expect_rc 1 "env shot: ... and again (frames 2, 3)" "$relight" compare "$tmp/envseq/f.0002.exr" "$tmp/envseq/f.0003.exr" --channels env.R --failrelative 0
"$relight" -q render "$tmp/envshot.json" --progress-json >"$tmp/lines" 2>&1
check "env shot: a rerun skips the complete frames" test "$(grep -c '"status":"skipped"' "$tmp/lines")" -eq 3
sed 's/"value": 180/"value": 90/' "$tmp/envshot.json" >"$tmp/envshot2.json"
"$relight" -q render "$tmp/envshot2.json" --progress-json >"$tmp/lines" 2>&1
check "env shot: a changed rotation key re-renders frames 2 and 3" test "$(grep -c '"status":"done"' "$tmp/lines")" -eq 2
check "... and keeps frame 1" grep -q '"frame":1,.*"status":"skipped"' "$tmp/lines"
cp "$tmp/envseq/f.0001.exr" "$tmp/envseq1.exr"
sed 's|"intensity": 1.5,|"file": "'"$tmp"'/cpu.exr",|' "$tmp/envshot2.json" >"$tmp/envshot3.json"
"$relight" -q render "$tmp/envshot3.json" --frames 1 --progress-json >"$tmp/lines" 2>&1
check "env shot: another map (\"file\") re-renders" grep -q '"frame":1,.*"status":"done"' "$tmp/lines"
expect_rc 1 "env shot: ... with another env.R" "$relight" compare "$tmp/envseq/f.0001.exr" "$tmp/envseq1.exr" --channels env.R --failrelative 0
# The shot's rotation is the scene's, in the same convention: a shot keying 30 degrees about +X
# gives the frame of the scene that has that rotation itself.
"$relight" -q render "$tmp/envx.json" --transfer "$tmp/env.xfer" -o "$tmp/envx.exr" --no-png 2>/dev/null
sed 's|"frames": { "start": 1, "end": 3 }|"frames": { "start": 1, "end": 1 }|; s|envseq/f|envrot/f|; s|"intensity": 1.5, "tint": \[1, 0.9, 0.8\],||; s|"rotation": {.*|"rotation": { "axis": [3, 0, 0], "angle": 30 } } }|' "$tmp/envshot.json" >"$tmp/envrot.json"
expect_ok "$relight" -q render "$tmp/envrot.json"
expect_rc 0 "env shot: a keyed axis-and-angle rotation is the scene's own" "$relight" compare "$tmp/envrot/f.0001.exr" "$tmp/envx.exr" --channels env.R,env.G,env.B --failrelative 1e-5
sed 's|"scene": "[^"]*"|"scene": "'"$cornell"'"|; s|"transfer": "[^"]*"|"transfer": "'"$tmp"'/t.xfer"|' "$tmp/envshot.json" >"$tmp/envshot_noenv.json"
expect_error 'envshot_noenv\.json: environment: the scene .*cornell_box\.json has no environment' "$relight" -q render "$tmp/envshot_noenv.json"
sed 's/"tint": \[1, 0.9, 0.8\]/"tint": [1, 0.9]/' "$tmp/envshot.json" >"$tmp/envshot_bad.json"
expect_error 'envshot_bad\.json: environment\.tint: must be an array of 3 numbers' "$relight" -q render "$tmp/envshot_bad.json"
# More enabled lights than the GPU path holds (1024): auto takes the CPU path and says so, gpu is refused.
{
  sed -n '1,/"lights"/p' "$cornell" | sed 's|"cornell_box.obj"|"'"$src"'/scenes/cornell_box.obj"|'
  for i in $(seq 1 1025); do printf '{ "type": "point", "position": [0.278, 0.45, 0.28], "intensity": 0.0002 },\n'; done
  printf '{ "type": "point", "position": [0.278, 0.45, 0.28], "intensity": 0.0002 } ] }\n'
} >"$tmp/many.json"
expect_rc 0 "1026 lights: auto renders on the cpu path" "$relight" -q render "$tmp/many.json" --transfer "$tmp/t.xfer" -o "$tmp/many.exr" --no-png
check "... and writes it" test -s "$tmp/many.exr"
check "... and says why" grep -q 'many\.json: 1026 enabled lights in a frame, over the GPU path.s 1024; using the cpu path' "$tmp/err"
expect_error 'many\.json: lights: 1026 enabled lights in a frame, over the GPU path.s 1024' "$relight" -q render "$tmp/many.json" --transfer "$tmp/t.xfer" -o "$tmp/many2.exr" --device gpu
# The GPU path's own settings would do nothing with --device cpu: refused.
expect_error '--map-lookups: is for the GPU path; --device cpu traces' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --device cpu --map-lookups sample
expect_error '--gpu-shadows: is for the GPU path' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --device cpu --gpu-shadows rays
# Rect lights' samples form a side x side grid: a count that is not a square is refused (it was
# rounded to the nearest square silently).
expect_error '--rect-samples: Value 15 is not a square .*: 9 or 16' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --rect-samples 15
# An option given twice is refused in plain words (not taken last-wins, not CLI11's "At Most 1").
expect_error '^relight: error: --exposure: given 2 times \(give it once\)' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --exposure 1 --exposure 2
expect_error '--png excludes --no-png' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --png "$tmp/x.png" --no-png
expect_error '--single-bounce excludes --coeffs-m' "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --single-bounce --coeffs-m 8
# The global options may follow the subcommand.
expect_ok "$relight" render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/q.exr" --width 16 --height 16 --no-png -q --threads 1
for d in cpu auto; do
  expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/px_$d.exr" --width 16 --height 16 --no-png --device $d --shading-rate pixel
done
check "--shading-rate pixel: cpu and auto agree" "$relight" compare "$tmp/px_auto.exr" "$tmp/px_cpu.exr" --channels beauty --failrelative 0.05
expect_rc 1 "--shading-rate pixel changes the direct light" "$relight" compare "$tmp/px_cpu.exr" "$tmp/cpu.exr" --channels direct --failrelative 0
# (captured first: grep -q ending the pipe early would fail it under pipefail)
devices_out=$("$relight" devices 2>/dev/null || true)
if grep -q '^shadows: raster' <<<"$devices_out"; then
  expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/maps.exr" --width 16 --height 16 --no-png --gpu-shadows maps --stats
  check "--gpu-shadows maps renders through shadow maps" grep -q 'through shadow maps' "$tmp/err"
  check "--gpu-shadows maps: the Cornell box's two lights mapped" grep -q '(2 through shadow maps, 1024^2 faces, ' "$tmp/err"
  # Walls, floor and ceiling shadow no shaded point: fewer than the 2 x 30 triangles drawn.
  drawn=$(sed -n 's/.*faces, \([0-9]*\) triangles drawn, .*/\1/p' "$tmp/err" | head -1)
  check "--stats: the triangles drawn into the maps, walls left out ($drawn)" test "${drawn:-0}" -gt 0 -a "${drawn:-0}" -lt 60
  # A single frame's maps are new images: every texel of them is cleared.
  rendered=$(sed -n 's/.*triangles drawn, \([0-9.]*\)% of their texels rendered).*/\1/p' "$tmp/err" | head -1)
  check "--stats: the share of the maps' texels rendered ($rendered)" test "${rendered:-none}" = "100.0"
  check "--stats at 1024^2 faces: every sample looks up its own" sh -c "! grep -q 'once per surface' '$tmp/err'"
  expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/maps64.exr" --width 16 --height 16 --no-png --gpu-shadows maps --shadow-map-size 64
  expect_rc 1 "--shadow-map-size changes the shadow maps" "$relight" compare "$tmp/maps64.exr" "$tmp/maps.exr" --channels direct --failrelative 0
  # 64^2 texels span these pixels' samples: looked up once per pixel and surface, unless
  # --map-lookups sample.
  expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/maps64.exr" --width 16 --height 16 --no-png --gpu-shadows maps --shadow-map-size 64 --stats
  check "--stats: the maps looked up once per surface" grep -q 'shadow maps looked up once per surface: [0-9]* surfaces' "$tmp/err"
  expect_ok "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/maps64s.exr" --width 16 --height 16 --no-png --gpu-shadows maps --shadow-map-size 64 --map-lookups sample --stats
  check "--map-lookups sample: no surface lookups" sh -c "! grep -q 'once per surface' '$tmp/err'"
  expect_rc 1 "--map-lookups sample changes the shadow edges" "$relight" compare "$tmp/maps64s.exr" "$tmp/maps64.exr" --channels direct --failrelative 0
  expect_ok "$relight" bench "$cornell" --transfer "$tmp/t.xfer" --width 16 --height 16 --lights 2 --frames 1 --device gpu \
    --gpu-shadows maps --shadow-map-size 256 --json "$tmp/bench_maps.json"
  check "bench --json: the shadow-map size" grep -q '"shadow_map_size": 256' "$tmp/bench_maps.json"
  check "bench --json: the GPU frame's error against the CPU path" grep -q '"gpu_vs_cpu_direct_over_5pct": ' "$tmp/bench_maps.json"
  check "bench: the GPU frame's error printed" grep -q 'against the CPU path (Embree.s shadow rays)' "$tmp/out"
fi
expect_ok "$relight" bench "$cornell" --transfer "$tmp/t.xfer" --width 16 --height 16 --lights 3 --moving 1 --frames 2 \
  --cpu-frames 1 --shading-rate pixel --json "$tmp/bench.json"
check "bench --json: the lights that move" grep -q '"moving": 1' "$tmp/bench.json"
expect_error 'moving.*more than the 2 lights' "$relight" bench "$cornell" --transfer "$tmp/t.xfer" --width 16 --height 16 --lights 2 --moving 3
expect_error '--shadow-map-size: is for the GPU path; --device cpu times the CPU path alone' "$relight" bench "$cornell" --transfer "$tmp/t.xfer" --device cpu --shadow-map-size 512
expect_error '--cpu-frames: is for the CPU path' "$relight" bench "$cornell" --transfer "$tmp/t.xfer" --device gpu --cpu-frames 2
check "bench --json: the shading rate" grep -q '"shading_rate": "pixel"' "$tmp/bench.json"
if grep -q '"gpu_fps"' "$tmp/bench.json"; then
  check "bench --moving 1: one light re-shadowed a frame, the others cached" grep -q '"gpu_lights_recomputed": 1' "$tmp/bench.json"
fi
total=$("$relight" info "$tmp/t.xfer" | sed -nE 's/^rows: +0:([0-9]+) of.*/\1/p')
half=$((total / 2))
expect_ok "$relight" -q precompute "$cornell" -o "$tmp/p1.xfer" $tiny --rows 0:$half
expect_ok "$relight" -q precompute "$cornell" -o "$tmp/p2.xfer" $tiny --rows $half:$total
# A farm's rerun of a finished slice with --reuse keeps it; other rows recompute it.
cp "$tmp/p1.xfer" "$tmp/p1.before"
"$relight" -q precompute "$cornell" -o "$tmp/p1.xfer" $tiny --rows 0:$half --reuse 2>"$tmp/err"
check "precompute --reuse keeps a finished slice" grep -q "up to date .*rows 0:$half): reused" "$tmp/err"
check "... unchanged" cmp -s "$tmp/p1.xfer" "$tmp/p1.before"
"$relight" -q precompute "$cornell" -o "$tmp/p1r.xfer" $tiny --rows 0:$half 2>/dev/null
cp "$tmp/p1r.xfer" "$tmp/p1s.xfer"
"$relight" -q precompute "$cornell" -o "$tmp/p1s.xfer" $tiny --rows 1:$half --reuse 2>"$tmp/err"
check "precompute --reuse recomputes a slice of other rows" grep -q 'other settings or rows; recomputing' "$tmp/err"
expect_error 'slice' "$relight" -q render "$cornell" --transfer "$tmp/p1.xfer" -o "$tmp/x.exr" --width 16 --height 16
expect_ok "$relight" merge -o "$tmp/m.xfer" "$tmp/p2.xfer" "$tmp/p1.xfer"
check "merge is bit-identical to one-shot" cmp -s "$tmp/m.xfer" "$tmp/t.xfer"
expect_error 'uncovered|not covered' "$relight" merge -o "$tmp/bad.xfer" "$tmp/p1.xfer"
expect_error 'p1\.xfer: -o: is one of the slices' "$relight" merge -o "$tmp/p1.xfer" "$tmp/p1.xfer" "$tmp/p2.xfer"
cp "$tmp/t.xfer" "$tmp/c.xfer"
printf 'XXXX' | dd of="$tmp/c.xfer" bs=1 seek=5000 conv=notrunc status=none
expect_error 'c\.xfer.*(checksum|corrupt)' "$relight" -q render "$cornell" --transfer "$tmp/c.xfer" -o "$tmp/x.exr" --width 16 --height 16
check "nothing written after a failed render" test ! -e "$tmp/x.exr"
expect_rc 0 "compare: identical images pass (exit 0)" "$relight" compare "$tmp/cpu.exr" "$tmp/cpu.exr" --failrelative 0
expect_rc 0 "compare: identical images pass with no tolerance given" "$relight" compare "$tmp/cpu.exr" "$tmp/cpu.exr"
expect_rc 2 "compare: different sizes are an error (exit 2)" "$relight" compare "$tmp/ok.exr" "$tmp/cpu.exr" --failrelative 0.001
expect_error 'ok\.exr against .*cpu\.exr: images differ in size: 24x16 vs 16x16' "$relight" compare "$tmp/ok.exr" "$tmp/cpu.exr"
expect_error 'cpu\.exr against .*auto\.exr: channel .nope. missing' "$relight" compare "$tmp/cpu.exr" "$tmp/auto.exr" --channels nope
"$relight" -q reference "$cornell" -o "$tmp/r16.exr" --spp 1 --width 16 --height 16 --no-png >/dev/null 2>&1
expect_rc 1 "compare: over the threshold fails (exit 1)" "$relight" compare "$tmp/cpu.exr" "$tmp/r16.exr" --failrelative 1e-6
# With no tolerance given, any difference over 1e-6 fails (a gate that forgets its tolerance).
expect_rc 1 "compare: no tolerance given: a difference fails" "$relight" compare "$tmp/cpu.exr" "$tmp/r16.exr"
check "... and says it is the default" grep -q 'FAIL: max |error| .* > 1e-6 (the default: no --fail, --failpercent or --failrelative given)' "$tmp/out"
# The relit frame is an image of the box, not a black one: its energy is a reference's within 2x
# (measured 0.92 against this 1-spp reference).
expect_rc 0 "compare --json, measuring" "$relight" compare "$tmp/cpu.exr" "$tmp/r16.exr" --json --failrelative 1e300
ratio=$(sed -nE 's/.*"mean_ratio":([-+0-9.eE]+)[,}].*/\1/p' "$tmp/out")
check "the relit frame's energy is the reference's within 2x (mean ratio '$ratio')" \
  awk -v r="$ratio" 'BEGIN { exit !(r != "" && r + 0 > 0.5 && r + 0 < 2) }'
expect_rc 2 "compare: a missing file is an error (exit 2)" "$relight" compare "$tmp/nothere.exr" "$tmp/cpu.exr"
expect_error 'nothere\.exr: not found' "$relight" compare "$tmp/nothere.exr" "$tmp/cpu.exr"
expect_error 'cpu\.exr: is a file, the test a folder' "$relight" compare "$tmp/" "$tmp/cpu.exr"
for opt in --fail --failrelative --threshold --failpercent --amplify; do
  expect_error "$opt: Value nan is not a finite number" "$relight" compare "$tmp/cpu.exr" "$tmp/r16.exr" "$opt" nan
done
expect_error '--fail: Value -1 is below 0' "$relight" compare "$tmp/cpu.exr" "$tmp/r16.exr" --fail -1
# --diff naming an input would replace it: refused, the input kept.
cp "$tmp/cpu.exr" "$tmp/cpu_copy.exr"
expect_error 'cpu_copy\.exr: --diff: is the test image itself' "$relight" compare "$tmp/cpu_copy.exr" "$tmp/cpu.exr" --diff "$tmp/cpu_copy.exr"
# The other mode's options would do nothing: refused.
expect_error 'rep: --report: is for two folders' "$relight" compare "$tmp/cpu.exr" "$tmp/cpu.exr" --report "$tmp/rep"
expect_error '--display: is for the previews of two folders' "$relight" compare "$tmp/cpu.exr" "$tmp/cpu.exr" --display sRGB
expect_error '--amplify: is the gain of the diff PNG: give --diff too' "$relight" compare "$tmp/cpu.exr" "$tmp/cpu.exr" --amplify 4
mkdir -p "$tmp/fa" "$tmp/fb" && cp "$tmp/cpu.exr" "$tmp/fa/" && cp "$tmp/cpu.exr" "$tmp/fb/"
expect_error 'd\.exr: --diff: is for two files' "$relight" compare "$tmp/fa" "$tmp/fb" --diff "$tmp/d.exr"
check "nothing written for refused options" test ! -e "$tmp/rep" -a ! -e "$tmp/d.exr"
check "--diff onto the test image leaves it" cmp -s "$tmp/cpu.exr" "$tmp/cpu_copy.exr"

# Shots: a keyframed rig rendered to a sequence; skip complete frames; a failed frame.
cat >"$tmp/shot.json" <<EOF
{ "scene": "$cornell", "transfer": "$tmp/t.xfer", "frames": { "start": 1, "end": 6 },
  "output": "seq/f.####.exr", "png": true, "aovs": ["beauty", "indirect"],
  "lights": [ { "name": "warm_spot", "target": { "keys": [ { "frame": 1, "value": [0.1, 0, 0.3] },
                                                           { "frame": 6, "value": [0.5, 0, 0.3] } ] } },
              { "name": "ceiling_point", "intensity": { "keys": [ { "frame": 1, "value": 0.25 },
                                                                  { "frame": 6, "value": 0.05 } ] } } ] }
EOF
expect_ok "$relight" -q render "$tmp/shot.json" --width 16 --height 16 --frames 1-6x2
check "shot: frames 1, 3, 5 written" test -s "$tmp/seq/f.0001.exr" -a -s "$tmp/seq/f.0003.exr" -a -s "$tmp/seq/f.0005.png"
check "shot: frame 2 not requested" test ! -e "$tmp/seq/f.0002.exr"
# A shot file that is not JSON is reported as such (it is not taken for a scene without -o).
printf '{ "scene": "%s", "lights": [nan] }' "$cornell" >"$tmp/broken.shot.json"
expect_error 'broken\.shot\.json: malformed JSON' "$relight" -q render "$tmp/broken.shot.json"
# (no size given: the transfer's, 16x16, so the frames above count as complete)
expect_rc 0 "shot: whole range exits 0" "$relight" -q render "$tmp/shot.json" --progress-json
cp "$tmp/out" "$tmp/lines"
check "shot: complete frames skipped" test "$(grep -c '"status":"skipped"' "$tmp/lines")" -eq 3
check "shot: the others rendered" test "$(grep -c '"status":"done"' "$tmp/lines")" -eq 3
check "shot: start and end events" grep -q '"event":"end".*"failed":0' "$tmp/lines"
"$relight" -q render "$tmp/shot.json" --width 16 --height 16 --frames 2 --force --progress-json >"$tmp/lines" 2>&1
check "shot: --force re-renders" grep -q '"frame":2.*"status":"done"' "$tmp/lines"
sed 's/"value": 0.05/"value": 0.5/' "$tmp/shot.json" >"$tmp/shot2.json"
"$relight" -q render "$tmp/shot2.json" --width 16 --height 16 --progress-json >"$tmp/lines" 2>&1
check "shot: a changed rig re-renders the frames it changes" test "$(grep -c '"status":"done"' "$tmp/lines")" -eq 5
"$relight" -q render "$tmp/shot2.json" --width 16 --height 16 --frames 1-2 --shading-rate pixel --progress-json >"$tmp/lines" 2>&1
check "shot: another shading rate re-renders" test "$(grep -c '"status":"done"' "$tmp/lines")" -eq 2
check "shot: the shading rate is in the EXR header" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seq/f.0001.exr' | grep -Eq 'relight:shadingRate string +pixel'"
sed 's|"lights"|"shadingRate": "pixel", "lights"|; s|seq/f|seqp/f|' "$tmp/shot.json" >"$tmp/shotp.json"
expect_ok "$relight" -q render "$tmp/shotp.json" --width 16 --height 16 --frames 1 --no-png
check "shot: its shadingRate key is used" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqp/f.0001.exr' | grep -Eq 'relight:shadingRate string +pixel'"
expect_ok "$relight" -q render "$tmp/shotp.json" --width 16 --height 16 --frames 1 --no-png --shading-rate sample
check "shot: --shading-rate overrides the shot's" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqp/f.0001.exr' | grep -Eq 'relight:shadingRate string +sample'"
if "$relight" devices >/dev/null 2>&1; then  # rendered on the GPU: the map size is in the header
  # 40 frames with PNG previews through the GPU's OCIO pass (one descriptor set for all of them:
  # a set a frame ran out of its pool of 32 on drivers that enforce it).
  sed 's|"end": 6|"end": 40|; s|seq/f|seq40/f|' "$tmp/shot.json" >"$tmp/shot40.json"
  expect_ok "$relight" -q render "$tmp/shot40.json" --width 16 --height 16 --device gpu
  check "shot: 40 GPU frames, 40 PNGs" test "$(ls "$tmp"/seq40/f.*.png | wc -l)" -eq 40
  sed 's|"lights"|"shadowMapSize": 256, "lights"|; s|seq/f|seqm/f|' "$tmp/shot.json" >"$tmp/shotm.json"
  expect_ok "$relight" -q render "$tmp/shotm.json" --width 16 --height 16 --frames 1 --no-png
  check "shot: its shadowMapSize key is used" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqm/f.0001.exr' | grep -Eq 'relight:shadowMapSize string +256'"
  "$relight" -q render "$tmp/shotm.json" --width 16 --height 16 --frames 1 --no-png --shadow-map-size 512 --progress-json >"$tmp/lines" 2>&1
  check "shot: another shadow-map size re-renders" grep -q '"status":"done"' "$tmp/lines"
  check "shot: --shadow-map-size overrides the shot's" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqm/f.0001.exr' | grep -Eq 'relight:shadowMapSize string +512'"
  check "shot: the map lookups in the header" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqm/f.0001.exr' | grep -Eq 'relight:mapLookups string +surface'"
  "$relight" -q render "$tmp/shotm.json" --width 16 --height 16 --frames 1 --no-png --shadow-map-size 512 --map-lookups sample --progress-json >"$tmp/lines" 2>&1
  check "shot: --map-lookups sample re-renders" grep -q '"status":"done"' "$tmp/lines"
  check "shot: --map-lookups sample in the header" sh -c "LC_ALL=C tr -c '[:print:]' ' ' <'$tmp/seqm/f.0001.exr' | grep -Eq 'relight:mapLookups string +sample'"
fi
rm "$tmp/seq/f.0004.exr"; mkdir "$tmp/seq/f.0004.exr"  # frame 4 cannot be written
expect_rc 1 "shot: a failed frame gives exit 1" "$relight" -q render "$tmp/shot.json" --width 16 --height 16 --force
check "shot: the failed frame is named" grep -q 'frames of .*failed: 4$' "$tmp/err"
check "shot: the other frames were still written" test -s "$tmp/seq/f.0006.exr"
expect_error 'shot\.json.*--frames.*outside' "$relight" -q render "$tmp/shot.json" --width 16 --height 16 --frames 5-9
expect_error "'1-x'" "$relight" -q render "$tmp/shot.json" --width 16 --height 16 --frames 1-x
expect_error '--frames: is empty' "$relight" -q render "$tmp/shot.json" --width 16 --height 16 --frames ""
for opt in "--frames 1-3" --force --progress-json; do
  expect_error "cornell_box\.json: ${opt%% *}: is for shot files" "$relight" -q render "$cornell" --transfer "$tmp/t.xfer" -o "$tmp/x.exr" --width 16 --height 16 $opt
done
sed 's/"value": 0.05/"value": -1/' "$tmp/shot.json" | sed 's|seq/f|bad/f|' >"$tmp/bad_shot.json"
expect_error "bad_shot\.json: lights 'ceiling_point'\.intensity at frame [0-9]+: must not be negative" "$relight" -q render "$tmp/bad_shot.json" --width 16 --height 16
check "shot: nothing written for an invalid rig" test ! -e "$tmp/bad"

echo "$pass passed, $fails failed"
[ $fails -eq 0 ] && [ $pass -gt 0 ]
