#version 450
// Shadow maps: triangle corners into one layer of a light slot's depth array (each layer is
// its own rendering), through that layer's ShadowView, the draw's instance (firstInstance =
// the layer); the depth stored is shadow_common.glsl's (no fragment shader: depth only).
// (Not gl_Layer from the vertex shader into every layer at once: it needs shaderOutputLayer,
// and lavapipe at 128-bit vectors, a CPU without AVX2, corrupts its heap with it.)
// Corners come in as a vertex attribute and the views as a uniform block: CPU devices fetch
// both across SIMD lanes (they load storage buffers lane by lane).
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(location = SHADOW_BIND_CORNERS) in vec4 corner;
layout(std140, binding = SHADOW_BIND_VIEWS) uniform Views {
  ShadowView views[RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT];
};
layout(push_constant) uniform Push { ShadowPush pc; };

#include "shadow_common.glsl"

void main() {
  uint vi = pc.view_first + uint(gl_InstanceIndex);
  ShadowView v = views[vi];
  vec3 d = corner.xyz - v.eye;
  float x = dot(d, v.right), y = dot(d, v.up), z = dot(d, v.forward);
  if (v.half_size > 0.0)
    gl_Position = vec4(x / v.half_size, y / v.half_size, shadow_clip_z(v, z), 1.0);
  else
    gl_Position = vec4(x, y, shadow_clip_z(v, z), z);  // clipped at the near and far planes
}
