#pragma once
// Pinhole camera rays. Film coordinates (fx, fy) in pixels, (0, 0) the top-left corner of the
// image; the vertical field of view spans the film height.
#include "scene/raytracer.h"

namespace relight {

inline Ray camera_ray(const Camera& c, const Film& f, float fx, float fy) {
  float tan_half = std::tan(c.yfov * 0.5f);
  float aspect = static_cast<float>(f.width) / static_cast<float>(f.height);
  float sx = (2 * fx / f.width - 1) * tan_half * aspect;
  float sy = (1 - 2 * fy / f.height) * tan_half;
  Ray r;
  r.org = c.position;
  r.dir = normalize(c.forward + c.right * sx + c.up * sy);
  return r;
}

// Low-discrepancy 2D point i of a sequence (Roberts' R2), rotated by a per-pixel offset
// (Cranley-Patterson), for stratified sub-pixel positions at any sample count.
inline Vec2 r2_point(uint32_t i, Vec2 offset) {
  constexpr double a1 = 0.7548776662466927, a2 = 0.5698402909980532;
  double x = offset.x + a1 * (i + 1), y = offset.y + a2 * (i + 1);
  return {static_cast<float>(x - std::floor(x)), static_cast<float>(y - std::floor(y))};
}

// Radical inverse in base b, for Halton points.
inline double radical_inverse(uint32_t i, uint32_t base) {
  double inv = 1.0 / base, f = inv, r = 0;
  while (i > 0) {
    r += f * (i % base);
    i /= base;
    f *= inv;
  }
  return r;
}

// 2D Halton point i in bases (b0, b1), rotated by `offset` (Cranley-Patterson): a second
// low-discrepancy sequence, decorrelated from r2_point, for path directions.
inline Vec2 halton_point(uint32_t i, uint32_t b0, uint32_t b1, Vec2 offset) {
  double x = offset.x + radical_inverse(i, b0), y = offset.y + radical_inverse(i, b1);
  return {static_cast<float>(x - std::floor(x)), static_cast<float>(y - std::floor(y))};
}

}  // namespace relight
