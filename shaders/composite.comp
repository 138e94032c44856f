#version 450
// Per pixel: direct = mean of its S sub-samples (those not background are the pixel's shaded
// view samples [first[p], first[p + 1])) and indirect from the F multiply, exposure applied;
// the read-back adds them into beauty (one store fewer a pixel: CPU devices store lane by lane).
// A coarse-grid level (pc.upsample): F wrote the cells' corners, demodulated; each pixel takes
// up to four of them by its UpsampleEntry (two uvec4: the corners, then the unorm8 weights and
// its own directional albedo as halves) and multiplies by its albedo (transfer/coarse_grid.h).
#extension GL_GOOGLE_include_directive : require
#include "common.h"
#include "transfer/rows_common.h"

layout(local_size_x = RELIGHT_WG) in;
#ifdef RELIGHT_TEXEL  // the texel-buffer variant (CPU devices, see ComputePipeline)
layout(binding = COMP_BIND_DIRECT) uniform samplerBuffer direct_t;
layout(binding = COMP_BIND_INDIRECT) uniform samplerBuffer indirect_t;
layout(binding = COMP_BIND_FIRST) uniform usamplerBuffer first_t;
layout(binding = COMP_BIND_UPSAMPLE) uniform usamplerBuffer upsample_t;
#define DIRECT(i) texelFetch(direct_t, int(i))
#define UPSAMPLE(i) texelFetch(upsample_t, int(i))
#define FIRST(p) texelFetch(first_t, int(p)).x
#define INDIRECT(i) texelFetch(indirect_t, int(i))
#else
layout(std430, binding = COMP_BIND_DIRECT) readonly buffer Direct { vec4 direct[]; };
layout(std430, binding = COMP_BIND_INDIRECT) readonly buffer Indirect { vec4 indirect[]; };
layout(std430, binding = COMP_BIND_FIRST) readonly buffer First { uint first[]; };
layout(std430, binding = COMP_BIND_UPSAMPLE) readonly buffer Upsample { uvec4 upsample[]; };
#define DIRECT(i) direct[i]
#define UPSAMPLE(i) upsample[i]
#define FIRST(p) first[p]
#define INDIRECT(i) indirect[i]
#endif
layout(std430, binding = COMP_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(push_constant) uniform Push { CompositePush pc; };

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
  vec3 d = vec3(0.0);
  for (uint i = FIRST(p), end = FIRST(p + 1u); i < end; ++i) d += DIRECT(i).xyz;  // background: 0
  d /= float(pc.spp);
  vec3 ind;
  if (pc.upsample == 0u) {
    ind = INDIRECT(p).xyz;
  } else {
    uvec4 from = UPSAMPLE(2u * p), e = UPSAMPLE(2u * p + 1u);
    ind = vec3(0.0);
    for (uint k = 0u; k < 4u; ++k) ind += upsample_weight(e.x, k) * INDIRECT(from[k]).xyz;
    ind *= upsample_albedo(e.y, e.z);
  }
  result[2u * p] = vec4(d * pc.exposure_scale, 0.0);
  result[2u * p + 1u] = vec4(ind * pc.exposure_scale, 0.0);
}
