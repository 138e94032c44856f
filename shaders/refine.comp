#version 450
// A progressive refine's blend (relighter_gpu.cpp, record_refine): the pass a rect light just
// shaded (into the frame's direct-light buffer, which the sum of lights overwrites next) joins
// the mean of its earlier passes in the light's cache slot, refine_mean() as the CPU path
// blends. Its own pass: reading the cache in the fused direct pass (a buffer it also writes) cost
// lavapipe 16x that pass's time.
#extension GL_GOOGLE_include_directive : require
#include "common.h"
#include "scene/shading_common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = REFINE_BIND_CACHE) buffer Cache { vec4 cache[]; };
layout(std430, binding = REFINE_BIND_PASS) readonly buffer Pass { vec4 pass_value[]; };
layout(push_constant) uniform Push { RefinePush pc; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  uint at = pc.slot * pc.count + i;
  cache[at] = vec4(refine_mean(cache[at].xyz, pass_value[i].xyz, pc.pass), 0.0);
}
