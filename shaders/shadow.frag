#version 450
// Depth = the fragment's distance from the view's eye (radial for a cube face, along forward
// for an orthographic view) over depth_range(), so a cube's faces agree at their seams.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(std430, binding = SHADOW_BIND_VIEWS) readonly buffer Views { ShadowView views[]; };
layout(location = 0) in vec3 from_eye;
layout(location = 1) flat in uint view_index;

#include "shadow_common.glsl"

void main() {
  ShadowView v = views[view_index];
  gl_FragDepth = shadow_distance(v, from_eye) / depth_range(v);
}
