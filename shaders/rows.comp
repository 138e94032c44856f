#version 450
// Sparse row multiply in the Haar domain. On GPUs one subgroup per target (pixel or gather
// sample), its lanes striding over the row's words so reads are contiguous (CSR-vector SpMV);
// the texel variant for CPU devices gives each target one invocation (below):
//   out[t] = sum over the target's rows of multiplier * sum_k value_k * coef[index_k]
// F (targets = pixels, clamp_negative = 1) gives indirect radiance; M (targets = gather
// samples, clamp_negative = 0) gives D' = D + M D with the addend D. Words are packed as in
// src/transfer/transfer.h and decoded by src/transfer/rows_common.h (the CPU path's decode too).
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "common.h"
#include "transfer/rows_common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = ROWS_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(std430, binding = ROWS_BIND_ADDEND) readonly buffer Addend { vec4 addend[]; };
layout(push_constant) uniform Push { RowsPush pc; };
#ifdef RELIGHT_TEXEL
// The texel-buffer variant (CPU devices, see ComputePipeline): the same data read as texels,
// headers as two RGBA32UI texels each, words four to a texel.
layout(binding = ROWS_BIND_HEADERS) uniform usamplerBuffer headers_t;
layout(binding = ROWS_BIND_WORDS) uniform usamplerBuffer words_t;  // RGBA32UI: four words a texel
layout(binding = ROWS_BIND_COEFS) uniform samplerBuffer coef_t;
layout(binding = ROWS_BIND_TARGET_ROWS) uniform usamplerBuffer target_rows_t;
#define WORDS4(q) texelFetch(words_t, int(q))
#define COEF(i) texelFetch(coef_t, int(i)).xyz
#define TARGET_ROWS(i) texelFetch(target_rows_t, int(i)).x
RowHeader header(uint r) {
  uvec4 a = texelFetch(headers_t, int(2u * r)), b = texelFetch(headers_t, int(2u * r + 1u));
  return RowHeader(a.x, a.y, a.z, a.w, uintBitsToFloat(b.x), uintBitsToFloat(b.y), uintBitsToFloat(b.z), 0u);
}
#else
layout(std430, binding = ROWS_BIND_HEADERS) readonly buffer Headers { RowHeader rows[]; };
layout(std430, binding = ROWS_BIND_WORDS) readonly buffer Words { uint words[]; };
layout(std430, binding = ROWS_BIND_COEFS) readonly buffer Coefs { vec4 coef[]; };
layout(std430, binding = ROWS_BIND_TARGET_ROWS) readonly buffer TargetRows { uint target_rows[]; };
#define WORD(i) words[i]
#define COEF(i) coef[i].xyz
#define TARGET_ROWS(i) target_rows[i]
RowHeader header(uint r) { return rows[r]; }
#endif

// Target t's result: indirect radiance (clamped at 0) or D' (the addend plus the sum).
void store(uint t, vec3 total) {
  if (pc.clamp_negative != 0u)
    result[t] = vec4(max(total, vec3(0.0)), 0.0);
  else
    result[t] = vec4(addend[t].xyz + total, 0.0);
}

#ifdef RELIGHT_TEXEL
// CPU devices: one invocation per target, each walking its own rows (CSR-scalar), four words
// a fetch (each row padded to a multiple of four words with zero coefficients on upload): a
// CPU's SIMD lanes pay per fetch, not per byte, and a subgroup per target would pay for the
// row headers and a reduction per target.
vec3 coefficient(uint a) { return COEF(row_index(a)) * row_scalar(a); }
vec3 coefficient(uint a, uint b) { return COEF(row_index(a)) * row_rgb(a, b); }
void main() {
  uint t = gl_GlobalInvocationID.x;
  if (t >= pc.targets) return;
  vec3 total = vec3(0.0);
  for (uint r = TARGET_ROWS(t), r_end = TARGET_ROWS(t + 1u); r < r_end; ++r) {
    RowHeader h = header(r);
    vec3 acc = vec3(0.0);
    if (h.channels == 1u) {
      for (uint q = h.word_begin / 4u; q < h.word_end / 4u; ++q) {
        uvec4 a = WORDS4(q);
        acc += coefficient(a.x) + coefficient(a.y) + coefficient(a.z) + coefficient(a.w);
      }
    } else {
      for (uint q = h.word_begin / 4u; q < h.word_end / 4u; ++q) {
        uvec4 a = WORDS4(q);
        acc += coefficient(a.x, a.y) + coefficient(a.z, a.w);
      }
    }
    total += acc * vec3(h.mr, h.mg, h.mb);
  }
  store(t, total);
}
#else
void main() {
  uint lane = gl_SubgroupInvocationID, width = gl_SubgroupSize;
  uint t = gl_WorkGroupID.x * gl_NumSubgroups + gl_SubgroupID;
  if (t >= pc.targets) return;  // uniform across the subgroup
  vec3 total = vec3(0.0);
  for (uint r = TARGET_ROWS(t), r_end = TARGET_ROWS(t + 1u); r < r_end; ++r) {
    RowHeader h = header(r);
    vec3 acc = vec3(0.0);
    if (h.channels == 1u) {
      for (uint w = h.word_begin + lane; w < h.word_end; w += width) {
        uint a = WORD(w);
        acc += COEF(row_index(a)) * row_scalar(a);
      }
    } else {
      for (uint w = h.word_begin + 2u * lane; w < h.word_end; w += 2u * width) {
        uint a = WORD(w), b = WORD(w + 1u);
        acc += COEF(row_index(a)) * row_rgb(a, b);
      }
    }
    total += subgroupAdd(acc) * vec3(h.mr, h.mg, h.mb);
  }
  if (lane == 0u) store(t, total);
}
#endif
