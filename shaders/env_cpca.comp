#version 450
// Environment PRT from a CPCA-compressed transfer (Sloan et al. 2003; env/cpca.h): the host
// projects each cluster's mean and N vectors on the frame's lighting once (cpca_project); each
// pixel adds its cluster's mean term and its N weighted vector terms, as cpca_radiance does.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = 0) readonly buffer Cluster { uint cluster[]; };     // per pixel; 0xffff: none
layout(std430, binding = 1) readonly buffer Weights { float weights[]; };    // per pixel, N
layout(std430, binding = 2) readonly buffer Projected { float proj[]; };     // clusters x (N + 1) x 3
layout(std430, binding = 3) writeonly buffer Env { vec4 env[]; };            // per pixel: RGB, 0
layout(push_constant) uniform Push { uint pixels; uint vectors; uint pad0; uint pad1; } pc;

void main() {
  uint p = gl_GlobalInvocationID.x;
  if (p >= pc.pixels) return;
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
  env[p] = vec4(acc, 0.0);
}
