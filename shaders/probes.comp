#version 450
// Truncation probes (src/transfer/probes.h), one invocation per cell: the ratio of its probes'
// long values (the sums of their chunks, which rows.comp wrote) to their pixels' cut values (the
// F multiply's), both clamped at 0, per channel, over every probe for a cell that has none; 1
// where the cut sum is 0; clamped to
// [RELIGHT_PROBE_RATIO_MIN, RELIGHT_PROBE_RATIO_MAX]. The composite multiplies every pixel's
// indirect light by them (probe_ratio_at in common.h).
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = PROBES_BIND_VALUES) readonly buffer Values { vec4 probe_value[]; };
layout(std430, binding = PROBES_BIND_PIXELS) readonly buffer Pixels { uint probe_pixel[]; };
layout(std430, binding = PROBES_BIND_CELLS) readonly buffer Cells { uint cell_first[]; };
layout(std430, binding = PROBES_BIND_RATIOS) writeonly buffer Ratios { vec4 ratio[]; };
layout(std430, binding = PROBES_BIND_INDIRECT) readonly buffer Indirect { vec4 indirect[]; };
layout(std430, binding = PROBES_BIND_CHUNKS) readonly buffer Chunks { uint chunk_first[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(RELIGHT_PROBE_CELLS * RELIGHT_PROBE_CELLS)) return;
  vec3 num = vec3(0.0), den = vec3(0.0);
  // The cell's probes, or every probe for a cell that has none.
  bool empty = cell_first[i + 1u] == cell_first[i];
  uint begin = empty ? 0u : cell_first[i], end = empty ? cell_first[RELIGHT_PROBE_CELLS * RELIGHT_PROBE_CELLS] : cell_first[i + 1u];
  for (uint k = begin; k < end; ++k) {
    vec3 v = vec3(0.0);  // (the probe's chunks: rows.comp's unclamped sums)
    for (uint j = chunk_first[k]; j < chunk_first[k + 1u]; ++j) v += probe_value[j].xyz;
    num += max(v, vec3(0.0));
    den += max(indirect[probe_pixel[k]].xyz, vec3(0.0));
  }
  vec3 r = vec3(1.0);
  for (int c = 0; c < 3; ++c)
    if (den[c] > 0.0) r[c] = clamp(num[c] / den[c], RELIGHT_PROBE_RATIO_MIN, RELIGHT_PROBE_RATIO_MAX);
  ratio[i] = vec4(r, 0.0);
}
