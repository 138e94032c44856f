#version 450
// Streaming-read probe (relight bench): every invocation reads pc.per_lane texels of the
// input, grid-strided so a subgroup's lanes read adjacent texels, and writes one
// word derived from all of them (so nothing is optimized away). The time it takes is the
// fastest a shader on this device streams memory, the bound a multiply's loads can reach.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = STREAM_BIND_OUTPUT) writeonly buffer Output { uint result[]; };
layout(push_constant) uniform Push { StreamPush pc; };
#ifdef RELIGHT_TEXEL
layout(binding = STREAM_BIND_INPUT) uniform usamplerBuffer input_t;
#define INPUT(i) texelFetch(input_t, int(i))
#else
layout(std430, binding = STREAM_BIND_INPUT) readonly buffer Input { uvec4 input_s[]; };
#define INPUT(i) input_s[i]
#endif

void main() {
  uint i = gl_GlobalInvocationID.x, stride = gl_NumWorkGroups.x * RELIGHT_WG;
  uvec4 acc = uvec4(0u);
  for (uint j = 0u; j < pc.per_lane; ++j) acc += INPUT(i + j * stride);
  result[i] = acc.x ^ acc.y ^ acc.z ^ acc.w;
}
