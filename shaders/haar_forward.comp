#version 450
// One level of the forward Haar transform on the gather tree (see src/transfer/haar.h):
//   s = a s_L + b s_R,  d = b s_L - a s_R,  out[coef] = d; the root's s is coefficient 0.
// Levels run bottom-up, one dispatch each; leaves first copy the input.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = HAAR_BIND_NODES) readonly buffer Nodes { HaarNode nodes[]; };
layout(std430, binding = HAAR_BIND_LEVEL) readonly buffer Level { uint level[]; };
layout(std430, binding = HAAR_BIND_INPUT) readonly buffer Input { vec4 d_in[]; };
layout(std430, binding = HAAR_BIND_SCRATCH) buffer Scratch { vec4 s[]; };
layout(std430, binding = HAAR_BIND_OUTPUT) buffer Output { vec4 coef[]; };
layout(push_constant) uniform Push { HaarPush pc; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  uint id = level[pc.first + i];
  HaarNode n = nodes[id];
  if (pc.leaves != 0u) {
    s[id] = d_in[n.leaf];
    return;
  }
  vec4 sl = s[n.left], sr = s[n.right];
  s[id] = n.a * sl + n.b * sr;
  coef[n.coef] = n.b * sl - n.a * sr;
  if (id == 0u) coef[0] = s[0];
}
