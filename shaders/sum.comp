#version 450
// Sums the cached per-light direct contributions of every point, each scaled by its light's
// radiance (see SumPush).
#extension GL_GOOGLE_include_directive : require
#include "common.h"
#include "light_sum.glsl"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = SUM_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(std140, binding = SUM_BIND_SCALES) uniform Scales { vec4 scales[RELIGHT_CACHE_SLOTS]; };
// The number of lights, fixed per variant (SUM_SPEC_LIGHTS): the loop unrolls, every scale
// a uniform load.
layout(constant_id = SUM_SPEC_LIGHTS) const uint kLights = 0u;
#ifdef RELIGHT_TEXEL  // the texel-buffer variant (CPU devices, see ComputePipeline)
layout(binding = SUM_BIND_CACHE) uniform samplerBuffer cache_t;
#define CACHE(i) texelFetch(cache_t, int(i))
#else
layout(std430, binding = SUM_BIND_CACHE) readonly buffer Cache { vec4 cache[]; };
#define CACHE(i) cache[i]
#endif
layout(push_constant) uniform Push { SumPush pc; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  vec3 s = vec3(0.0);
  for (uint j = 0u; j < kLights; ++j) {
    vec4 sc = scales[j];
    add_light(s, sc.xyz, CACHE(uint(sc.w) * pc.count + i).xyz);
  }
  result[i] = vec4(s, 0.0);
}
