// A point's direct light: the sum of its lights' unit-radiance contributions, each scaled by its
// light's radiance, in the order of the scales (relighter_gpu.cpp). Written once for sum.comp
// (contributions read back from the cache) and direct.comp's fused total (contributions just
// shaded), which must agree to the bit, so that a frame's image does not depend on which of its
// lights were cached: precise keeps every multiply and add as written (no fused multiply-add).
#ifndef RELIGHT_LIGHT_SUM_GLSL
#define RELIGHT_LIGHT_SUM_GLSL

void add_light(inout vec3 sum, vec3 scale, vec3 contribution) {
  precise vec3 scaled = scale * contribution;
  precise vec3 total = sum + scaled;
  sum = total;
}

#endif
