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
  // Whether the cells are a dense array (else the hash grid).
  bool dense_cells() const { return !start_.empty(); }

 private:
  // Calls f(g, p, n) for the gather samples in the cells within `ring` of y's, in Grid's order
  // (cells by x, then y, then z; a cell's samples by index).
  template <class F>
  void for_near(const Vec3& y, int ring, F&& f) const;

  const GatherSamples& gs_;
  std::vector<Vec3> points_;
  Grid grid_;
  float radius_;
  // The same cells as grid_ in a dense array where the samples' bounds hold few enough of them
  // (the precompute's hot loop: one contiguous run of samples per (x, y) column of cells instead
  // of a hash lookup per cell, and the samples' position and normal beside their index): cell
  // (x, y, z) is (x * dims[1] + y) * dims[2] + z, its samples packed_[start_[c], start_[c + 1]).
  struct Packed {
    Vec3 p, n;
    uint32_t g;
  };
  std::vector<Packed> packed_;
  std::vector<uint32_t> start_;
  int64_t dims_[3] = {0, 0, 0};
};

}  // namespace relight
