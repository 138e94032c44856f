#version 450
// Sparse row multiply in the Haar domain, one subgroup per target (pixel or gather sample),
// its lanes striding over the row's words so reads are contiguous (CSR-vector SpMV):
//   out[t] = sum over the target's rows of multiplier * sum_k value_k * coef[index_k]
// F (targets = pixels, clamp_negative = 1) gives indirect radiance; M (targets = gather
// samples, clamp_negative = 0) gives D' = D + M D with the addend D. Words are packed as in
// src/transfer/transfer.h: scalar rows index << 16 | half(v); RGB rows add half(G) << 16 | half(B).
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = ROWS_BIND_HEADERS) readonly buffer Headers { RowHeader rows[]; };
layout(std430, binding = ROWS_BIND_WORDS) readonly buffer Words { uint words[]; };
layout(std430, binding = ROWS_BIND_COEFS) readonly buffer Coefs { vec4 coef[]; };
layout(std430, binding = ROWS_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(std430, binding = ROWS_BIND_ADDEND) readonly buffer Addend { vec4 addend[]; };
layout(std430, binding = ROWS_BIND_TARGET_ROWS) readonly buffer TargetRows { uint target_rows[]; };
layout(push_constant) uniform Push { RowsPush pc; };

void main() {
  uint lane = gl_SubgroupInvocationID, width = gl_SubgroupSize;
  uint t = gl_WorkGroupID.x * gl_NumSubgroups + gl_SubgroupID;
  if (t >= pc.targets) return;  // uniform across the subgroup
  vec3 total = vec3(0.0);
  for (uint r = target_rows[t]; r < target_rows[t + 1u]; ++r) {
    RowHeader h = rows[r];
    vec3 acc = vec3(0.0);
    if (h.channels == 1u) {
      for (uint w = h.word_begin + lane; w < h.word_end; w += width) {
        uint a = words[w];
        acc += coef[a >> 16].xyz * unpackHalf2x16(a & 0xffffu).x;
      }
    } else {
      for (uint w = h.word_begin + 2u * lane; w < h.word_end; w += 2u * width) {
        uint a = words[w], b = words[w + 1u];
        vec3 v = vec3(unpackHalf2x16(a & 0xffffu).x, unpackHalf2x16(b >> 16).x,
                      unpackHalf2x16(b & 0xffffu).x);
        acc += coef[a >> 16].xyz * v;
      }
    }
    total += subgroupAdd(acc) * vec3(h.mr, h.mg, h.mb);
  }
  if (lane != 0u) return;
  if (pc.clamp_negative != 0u)
    result[t] = vec4(max(total, vec3(0.0)), 0.0);
  else
    result[t] = vec4(addend[t].xyz + total, 0.0);
}
