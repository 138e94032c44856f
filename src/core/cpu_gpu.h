// The common subset of C++ and GLSL that the per-element math both devices run is written in
// (scene/shading_common.h, transfer/rows_common.h), so that one text is compiled by the C++
// compiler for the CPU paths and by glslang for the shaders (the GLSL form of pbrt-v4's
// PBRT_CPU_GPU functions). C++ includes it as any header; GLSL through
// GL_GOOGLE_include_directive, with src/ on the include path (src/gpu/CMakeLists.txt).
//   vec2, vec3, uint       C++: relight::Vec2, Vec3, uint32_t
//   RL_INLINE              before each function (C++: inline, and always inlined: the CPU path
//                          calls them once a light term, and GCC kept brdf_eval out of line)
//   RL_IN(T), RL_OUT(T)    a parameter read / written (C++: const T&, T&; GLSL: T, out T)
//   RL_INIT(v)             a member's C++ default value (GLSL: none)
//   RL_INFINITY            +inf as a float
//   sqrt, min, max, dot, cross, length, clamp01, max_component, safe_normalize (0 for a zero
//   vector): C++'s std:: and core/math.h's; GLSL's built-ins and the definitions below.
// Float literals carry an f (C++ would otherwise evaluate 0.04 in double).
#ifndef RELIGHT_CORE_CPU_GPU_H
#define RELIGHT_CORE_CPU_GPU_H

#ifdef __cplusplus
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/math.h"

namespace relight {
using vec2 = Vec2;
using vec3 = Vec3;
using uint = uint32_t;
using std::max;
using std::min;
using std::sqrt;
// core/math.h's normalize already returns 0 for a zero vector.
inline Vec3 safe_normalize(const Vec3& v) { return normalize(v); }
}  // namespace relight

#define RL_INLINE inline __attribute__((always_inline))
#define RL_IN(T) const T&
#define RL_OUT(T) T&
#define RL_INIT(v) = v
#define RL_INFINITY INFINITY
#else
#define RL_INLINE
#define RL_IN(T) T
#define RL_OUT(T) out T
#define RL_INIT(v)
#define RL_INFINITY uintBitsToFloat(0x7f800000u)

const float kPi = 3.14159265358979323846;
const float kInvPi = 0.31830988618379067154;
float clamp01(float v) { return min(1.0, max(0.0, v)); }
float max_component(vec3 v) { return max(v.x, max(v.y, v.z)); }
vec3 safe_normalize(vec3 v) {
  float l = length(v);
  return l > 0.0 ? v / l : vec3(0.0);
}
#endif

#endif
