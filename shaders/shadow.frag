#version 450
// Depth = the fragment's distance from the view's eye (radial for a cube face, along forward
// for an orthographic view) over depth_range(), so a cube's faces agree at their seams. The
// view's constants come from the vertex shader (flat): no buffer reads per fragment.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(location = 0) in vec3 from_eye;
layout(location = 1) flat in vec4 axis;
layout(location = 2) flat in uint ortho;

#include "shadow_common.glsl"

void main() { gl_FragDepth = view_distance(ortho != 0u, axis.xyz, from_eye) * axis.w; }
