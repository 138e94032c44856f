#version 450
// Environment PRT from a CPCA-compressed transfer (Sloan et al. 2003; env/cpca.h): the host
// projects each cluster's mean and N vectors on the frame's lighting once (cpca_project); each
// pixel adds its cluster's mean term and its N weighted vector terms, as cpca_radiance does.
// Texel variant (RELIGHT_TEXEL, CPU devices): the ids and weights through texel buffers (the
// weights four to an RGBA32F texel, zero padded), the projections as RGB0 texels.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(push_constant) uniform Push { uint pixels; uint vectors; uint quads; uint pad0; } pc;
#ifdef RELIGHT_TEXEL
layout(binding = 0) uniform usamplerBuffer cluster_t;  // per pixel; 0xffff: none
layout(binding = 1) uniform samplerBuffer weights_t;   // per pixel, pc.quads texels
layout(binding = 2) uniform samplerBuffer proj_t;      // clusters x (N + 1) texels: RGB, 0
#else
layout(std430, binding = 0) readonly buffer Cluster { uint cluster[]; };     // per pixel; 0xffff: none
layout(std430, binding = 1) readonly buffer Weights { float weights[]; };    // per pixel, N
layout(std430, binding = 2) readonly buffer Projected { float proj[]; };     // clusters x (N + 1) x 3
#endif
layout(std430, binding = 3) writeonly buffer Env { vec4 env[]; };            // per pixel: RGB, 0

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
#ifdef RELIGHT_TEXEL
  uint k = texelFetch(cluster_t, int(p)).x;
  if (k == 0xffffu) {
    env[p] = vec4(0.0);
    return;
  }
  uint base = k * (pc.vectors + 1u);
  vec3 acc = texelFetch(proj_t, int(base)).rgb;
  for (uint q = 0u; q < pc.quads; ++q) {
    vec4 w = texelFetch(weights_t, int(p * pc.quads + q));
    int j = int(base + 1u + 4u * q);
    acc += w.x * texelFetch(proj_t, j).rgb;
    if (4u * q + 1u < pc.vectors) acc += w.y * texelFetch(proj_t, j + 1).rgb;
    if (4u * q + 2u < pc.vectors) acc += w.z * texelFetch(proj_t, j + 2).rgb;
    if (4u * q + 3u < pc.vectors) acc += w.w * texelFetch(proj_t, j + 3).rgb;
  }
  env[p] = vec4(max(acc, vec3(0.0)), 0.0);  // (ringing clamped, as cpca_radiance does)
#else
  uint k = cluster[p];
  if (k == 0xffffu) {
    env[p] = vec4(0.0);
    return;
  }
  uint base = k * (pc.vectors + 1u) * 3u;
  vec3 acc = vec3(proj[base], proj[base + 1u], proj[base + 2u]);
  for (uint j = 0u; j < pc.vectors; ++j) {
    float w = weights[p * pc.vectors + j];
    uint b = base + (j + 1u) * 3u;
    acc += w * vec3(proj[b], proj[b + 1u], proj[b + 2u]);
  }
  env[p] = vec4(max(acc, vec3(0.0)), 0.0);  // (ringing clamped, as cpca_radiance does)
#endif
}
