#!/bin/bash
# The shading math and the decode of packed F and M rows have one definition, in the headers
# written in the common subset of C++ and GLSL (src/core/cpu_gpu.h): scene/shading_common.h and
# transfer/rows_common.h. Fails, naming file and line, where a shader or a C++ source (tests
# aside) defines them again: a function of theirs by name, or one of their formulas' telltale
# terms. usage: one_shading_definition.sh SOURCE_DIR
set -u
root=${1:?usage: one_shading_definition.sh SOURCE_DIR}
cd "$root" || exit 2
shared='src/core/cpu_gpu.h|src/scene/shading_common.h|src/scene/light_types.h|src/transfer/rows_common.h'

# Transcriptions of the shading text into SIMD lanes (GCC does not vectorise it), exempt from the
# shading checks (not from the row-decode ones) because a test holds each to the shared text bit
# for bit: "SOURCE:TEST:FUNCTION", where TEST must be built by tests/CMakeLists.txt and call
# FUNCTION of scene/shading_common.h, the definition it compares against.
transcribed='src/transfer/direct_lanes.cpp:src/transfer/direct_lanes_test.cpp:unshadowed_light'
lanes=$(echo "$transcribed" | tr ' ' '\n' | cut -d: -f1 | paste -sd'|')

files=$( (ls shaders/*; find src -name '*.h' -o -name '*.cpp') | grep -Ev "^($shared)$|_test\.cpp$")
status=0
for entry in $transcribed; do
  IFS=: read -r source test function <<<"$entry"
  if [ ! -f "$source" ]; then continue; fi
  if ! grep -q "$function(" "$test" 2>/dev/null || ! grep -q "same_bits" "$test" 2>/dev/null ||
     ! grep -q "$test" tests/CMakeLists.txt; then
    echo "FAIL: $source is exempt as a transcription, but $test (built by tests/CMakeLists.txt) does not compare it with $function bit for bit"
    status=1
  fi
done
# check NAME REGEX [EXEMPT]: no line of the files (but EXEMPT, a regex of paths) matches REGEX.
check() {
  local name=$1 regex=$2 exempt=${3:-^$}
  local hits
  hits=$(grep -EnH -- "$regex" $(echo "$files" | grep -Ev -- "$exempt") 2>/dev/null)
  if [ -n "$hits" ]; then
    echo "FAIL: $name outside the shared headers:"
    echo "$hits" | sed 's/^/  /'
    status=1
  fi
}

# The BRDF: its functions, the dielectric Fresnel F_d = 0.04 + 0.96 (1 - c)^5, GGX's and Smith's
# (a2 - 1) and (1 - a2).
check "a BRDF function defined" \
  '^\s*(inline\s+|static\s+)?(float|vec3|Vec3|bool)\s+(brdf_eval|ggx_d|smith_vis|smith_g1|pow5|fresnel|diffuse_share|has_specular)\s*\(' "^($lanes)$"
check "the Fresnel of the diffuse lobe" '0\.96f?\s*\*' "^($lanes)$"
check "a GGX or Smith term" '\ba2\s*-\s*1\b|\b1(\.0f?)?\s*-\s*a2\b' "^($lanes)$"
# The lights: the shared sample_light/spot_falloff/unshadowed_light (C++ wrappers for a
# relight::Light in scene/shading.cpp are allowed), the spot ramp, 1/r^2, the rect's cos/area.
check "a light function defined" \
  '^\s*(inline\s+)?(bool|float|vec3)\s+(sample_light|spot_falloff|unshadowed_light|light_jitter|light_stratum|hash32)\s*\((GpuLight|ShadedLight|uint|vec3|float)' "^($lanes)$"
check "the spot cone's ramp" 'cos_inner\s*-\s*cos_outer' "^($lanes)$"
check "a light's falloff" 'att\s*/\s*d2|area\s*/\s*d2' "^($lanes)$"
check "the light jitter's hash" '0x7feb352d|0x846ca68b' "^($lanes)$"
# The row decode: halves of row words read with unpackHalf2x16 or half_to_float, or their index
# and halves cut out by hand. (rows_tiles.comp reads halves of its own tile layout, which
# gpu/transfer_gpu.cpp builds from row_half(); half.h is the binary16 conversion itself.)
check "a half decoded" 'unpackHalf2x16\s*\(|half_to_float\s*\(' 'shaders/rows_tiles\.comp|src/transfer/half\.h'
check "a row word cut by hand" 'words\s*\[[^]]*\]\s*(>>\s*16|&\s*0xffff)|\b[ab]\s*>>\s*16\b|\b[ab]\s*&\s*0xffffu?\b'

# And the shared headers define what is checked for (so the patterns above stay meaningful).
for f in brdf_eval ggx_d smith_vis sample_light spot_falloff unshadowed_light light_jitter; do
  grep -q "RL_INLINE .* $f(" src/scene/shading_common.h || { echo "FAIL: $f not in src/scene/shading_common.h"; status=1; }
done
for f in row_index row_half row_scalar row_rgb; do
  grep -q "RL_INLINE .* $f(" src/transfer/rows_common.h || { echo "FAIL: $f not in src/transfer/rows_common.h"; status=1; }
done
[ $status = 0 ] && echo "one definition: the shared headers only"
exit $status
