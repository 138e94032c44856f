#version 450
// Environment PRT for the fixed view (docs/DESIGN.md, "Environment lighting"): each pixel's
// environment radiance is the dot product of its SH transfer vector with the frame's lighting
// coefficients, channel by channel, in the order the CPU path sums them (env/env_lighting.cpp).
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = 0) readonly buffer Transfer { float t[]; };  // pixels x n² x 3 (R, G, B innermost)
layout(std430, binding = 1) readonly buffer Lighting { float l[]; };  // n² x 3, the frame's (scaled)
layout(std430, binding = 2) writeonly buffer Env { vec4 env[]; };     // per pixel: RGB, 0
layout(push_constant) uniform Push { uint pixels; uint stride; uint pad0; uint pad1; } pc;

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
  uint base = p * pc.stride;
  vec3 acc = vec3(0.0);
  for (uint k = 0u; k < pc.stride; k += 3u)
    acc += vec3(t[base + k], t[base + k + 1u], t[base + k + 2u]) * vec3(l[k], l[k + 1u], l[k + 2u]);
  env[p] = vec4(acc, 0.0);
}
