#pragma once
// The interpolation kernel w_g(y): spreads a path's hit point y onto nearby gather samples on
// the same surface. Weights are (1 - d^2/R^2)^2 over gather samples within R whose normal is
// within ~75 degrees of the surface normal at y, normalized so they sum to exactly 1: a partition
// of unity on every surface, so interpolation neither loses nor creates energy. Where no sample
// lies within R the radius doubles (up to 8 R), then the nearest compatible sample takes it all.
#include <cstdint>

#include "gather/gather_samples.h"
#include "gather/grid.h"

namespace relight {

struct KernelWeights {
  static constexpr int kMax = 24;
  int count = 0;
  uint32_t sample[kMax];
  float weight[kMax];
};

class GatherKernel {
 public:
  GatherKernel(const GatherSamples& gs, float radius);  // radius in scene units
  // n: the front-facing (by winding) normal of the surface at y.
  KernelWeights weights(const Vec3& y, const Vec3& n) const;
  float radius() const { return radius_; }

 private:
  const GatherSamples& gs_;
  std::vector<Vec3> points_;
  Grid grid_;
  float radius_;
};

}  // namespace relight
