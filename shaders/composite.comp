#version 450
// Per pixel: direct = mean of its S sub-samples (those not background are the pixel's shaded
// view samples [first[p], first[p + 1])) and indirect from the F multiply plus the direct light
// of its chains' ends ([first[pixels + 1 + p], first[pixels + 2 + p]): shading_points()'s
// chain_first), exposure applied;
// the read-back adds them into beauty (one store fewer a pixel: CPU devices store lane by lane).
// A coarse-grid level (pc.upsample): F wrote the cells' corners, demodulated; each pixel takes
// up to four of them by its UpsampleEntry (two uvec4: the corners, then the unorm8 weights and
// its own directional albedo as halves) and multiplies by its albedo (transfer/coarse_grid.h).
// F cut at render time (pc.probes): indirect times the truncation probes' ratios, interpolated
// (transfer/probes.h).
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
#ifdef RELIGHT_TEXEL
layout(binding = COMP_BIND_RATIOS) uniform samplerBuffer ratio_t;
#define RATIO(i) texelFetch(ratio_t, int(i)).xyz
#else
layout(std430, binding = COMP_BIND_RATIOS) readonly buffer Ratios { vec4 ratio[]; };
#define RATIO(i) ratio[i].xyz
#endif
layout(push_constant) uniform Push { CompositePush pc; };

// Cell (cx, cy)'s ratio, held at the film's edges.
vec3 cell_ratio(int cx, int cy) {
  cx = clamp(cx, 0, RELIGHT_PROBE_CELLS - 1), cy = clamp(cy, 0, RELIGHT_PROBE_CELLS - 1);
  return RATIO(cy * RELIGHT_PROBE_CELLS + cx);
}
// The probes' ratio at pixel p: bilinear between the cells' centres (transfer/probes.cpp's
// probe_ratio_at, the CPU path's).
vec3 probe_ratio(uint p) {
  int x = int(p % pc.width), y = int(p / pc.width);
  float gx = (float(x) + 0.5) * float(RELIGHT_PROBE_CELLS) / float(pc.width) - 0.5;
  float gy = (float(y) + 0.5) * float(RELIGHT_PROBE_CELLS) / float(pc.height) - 0.5;
  int x0 = int(floor(gx)), y0 = int(floor(gy));
  float fx = gx - float(x0), fy = gy - float(y0);
  return (cell_ratio(x0, y0) * (1.0 - fx) + cell_ratio(x0 + 1, y0) * fx) * (1.0 - fy) +
         (cell_ratio(x0, y0 + 1) * (1.0 - fx) + cell_ratio(x0 + 1, y0 + 1) * fx) * fy;
}

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
  vec3 d = vec3(0.0);
  for (uint i = FIRST(p), end = FIRST(p + 1u); i < end; ++i) d += DIRECT(i).xyz;  // background: 0
  d /= float(pc.spp);
  // The chains' ends (specular chains): their direct light is the pixel's indirect, after F's.
  vec3 chained = vec3(0.0);
  for (uint i = FIRST(pc.pixels + 1u + p), end = FIRST(pc.pixels + 2u + p); i < end; ++i) chained += DIRECT(i).xyz;
  vec3 ind;
  if (pc.upsample == 0u) {
    ind = INDIRECT(p).xyz;
  } else {
    uvec4 from = UPSAMPLE(2u * p), e = UPSAMPLE(2u * p + 1u);
    ind = vec3(0.0);
    for (uint k = 0u; k < 4u; ++k) ind += upsample_weight(e.x, k) * INDIRECT(from[k]).xyz;
    ind *= upsample_albedo(e.y, e.z);
  }
  if (pc.probes != 0u) ind *= probe_ratio(p);
  ind += chained / float(pc.spp);
  result[2u * p] = vec4(d * pc.exposure_scale, 0.0);
  result[2u * p + 1u] = vec4(ind * pc.exposure_scale, 0.0);
}
