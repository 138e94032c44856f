#version 450
// Environment PRT for the fixed view (docs/DESIGN.md, "Environment lighting"): each pixel's
// environment radiance is the dot product of its SH transfer vector with the frame's lighting
// coefficients, channel by channel (env/env_lighting.cpp's env_radiance on the host).
// Storage-buffer variant: the transfer's own layout (n² x 3 floats a pixel, R, G, B innermost).
// Texel variant (RELIGHT_TEXEL, CPU devices, whose storage loads go one lane and one component at
// a time): per pixel three planes (R, G, B) of pc.planes RGBA32F texels (n² coefficients, zero
// padded to a multiple of 4), the lighting in the same planes in a uniform block.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(push_constant) uniform Push { uint pixels; uint stride; uint planes; uint pad0; } pc;
#ifdef RELIGHT_TEXEL
layout(binding = 0) uniform samplerBuffer t;                       // pixels x 3 x planes texels
layout(std140, binding = 1) uniform Lighting { vec4 l[192]; };     // 3 x planes (order <= 16)
#else
layout(std430, binding = 0) readonly buffer Transfer { float t[]; };  // pixels x n² x 3
layout(std430, binding = 1) readonly buffer Lighting { float l[]; };  // n² x 3, the frame's (scaled)
#endif
layout(std430, binding = 2) writeonly buffer Env { vec4 env[]; };     // per pixel: RGB, 0

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
  vec3 acc = vec3(0.0);
#ifdef RELIGHT_TEXEL
  int base = int(p * 3u * pc.planes);
  for (uint c = 0u; c < 3u; ++c) {
    float s = 0.0;
    for (uint j = 0u; j < pc.planes; ++j) s += dot(texelFetch(t, base + int(c * pc.planes + j)), l[c * pc.planes + j]);
    acc[c] = s;
  }
#else
  uint base = p * pc.stride;
  for (uint k = 0u; k < pc.stride; k += 3u)
    acc += vec3(t[base + k], t[base + k + 1u], t[base + k + 2u]) * vec3(l[k], l[k + 1u], l[k + 2u]);
#endif
  env[p] = vec4(max(acc, vec3(0.0)), 0.0);  // (ringing clamped, as env_radiance does)
}
