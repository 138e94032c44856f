#pragma once
// Importance sampling of an environment map (the reference's next-event estimation of the
// environment). The density is piecewise constant over the map's texels and proportional to
// their luminance: texel (x, y) is picked with probability ∝ luminance · Ω(y), Ω(y) its solid
// angle, by a marginal distribution over rows and one conditional per row (pbrt's 2D
// piecewise-constant scheme), then a direction uniform in solid angle inside the texel. So the
// solid-angle pdf is luminance(x, y) / Σ luminance · Ω: the same for every direction of a texel,
// and exactly the density of sample()'s directions. The environment's rotation is applied to
// both.
#include <vector>

#include "scene/scene.h"

namespace relight {

struct EnvSample {
  Vec3 wi;        // world, unit, towards the environment
  Vec3 radiance;  // Environment::radiance in that direction (intensity included)
  float pdf = 0;  // solid angle
  bool valid = false;
};

class EnvSampler {
 public:
  // Builds the distributions (O(texels)); keeps a reference to `env`, which must outlive it and
  // not change. Immutable afterwards: safe to share between threads.
  explicit EnvSampler(const Environment& env);
  // False for a black map (nothing to sample: sample() is invalid, pdf() is 0).
  bool valid() const { return total_ > 0; }
  // A direction for (u0, u1) in [0, 1)^2: u0 picks the row (and the position in it), u1 the
  // column (and the position in it).
  EnvSample sample(float u0, float u1) const;
  // The solid-angle density of sample()'s directions at world direction `wi` (unit).
  float pdf(const Vec3& wi) const;

 private:
  float texel_pdf(int x, int y) const;

  const Environment& env_;
  int width_ = 0, height_ = 0;
  double total_ = 0;                // Σ luminance · Ω over texels
  std::vector<double> row_cdf_;     // height + 1 entries, 0 … 1
  std::vector<double> column_cdf_;  // per row width + 1 entries, 0 … 1 (all 0 for a black row)
  std::vector<double> cos_theta_;   // height + 1 row edges: cos(π y / height)
};

}  // namespace relight
