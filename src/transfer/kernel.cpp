#include "transfer/kernel.h"

#include <algorithm>

namespace relight {

namespace {
constexpr float kMinNormalDot = 0.25f;

std::vector<Vec3> positions(const GatherSamples& gs) {
  std::vector<Vec3> p(gs.samples.size());
  for (size_t i = 0; i < p.size(); ++i) p[i] = gs.samples[i].p;
  return p;
}

Vec3 lower_corner(const std::vector<Vec3>& p) {
  Vec3 lo(INFINITY);
  for (const Vec3& v : p) lo = vmin(lo, v);
  return lo;
}
}  // namespace

// At most this many cells in the dense array (16 MiB of offsets); sparser scenes use the hash grid.
constexpr int64_t kMaxDenseCells = int64_t(1) << 22;

GatherKernel::GatherKernel(const GatherSamples& gs, float radius)
    : gs_(gs), points_(positions(gs)), grid_(points_, lower_corner(points_), radius), radius_(radius) {
  if (points_.empty()) return;
  Vec3 hi(-INFINITY);
  for (const Vec3& v : points_) hi = vmax(hi, v);
  const auto top = grid_.cell_of(hi);
  int64_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    dims_[a] = top[a] + 1;  // (the lowest sample is in cell 0 of every axis)
    if (dims_[a] <= 0 || dims_[a] > kMaxDenseCells) return;
    cells *= dims_[a];
    if (cells > kMaxDenseCells) return;
  }
  std::vector<std::pair<uint32_t, uint32_t>> keyed(points_.size());
  for (uint32_t i = 0; i < points_.size(); ++i) {
    const auto c = grid_.cell_of(points_[i]);
    keyed[i] = {static_cast<uint32_t>((c[0] * dims_[1] + c[1]) * dims_[2] + c[2]), i};
  }
  std::sort(keyed.begin(), keyed.end());
  start_.assign(static_cast<size_t>(cells) + 1, 0);
  packed_.resize(points_.size());
  for (size_t k = 0; k < keyed.size(); ++k) {
    ++start_[keyed[k].first + 1];
    packed_[k] = {gs.samples[keyed[k].second].p, gs.samples[keyed[k].second].n, keyed[k].second};
  }
  for (size_t c = 0; c + 1 < start_.size(); ++c) start_[c + 1] += start_[c];
}

template <class F>
void GatherKernel::for_near(const Vec3& y, int ring, F&& f) const {
  if (start_.empty()) {
    grid_.for_near(y, ring, [&](uint32_t g) { f(g, gs_.samples[g].p, gs_.samples[g].n); });
    return;
  }
  const auto c = grid_.cell_of(y);
  const int64_t z0 = std::max<int64_t>(0, c[2] - ring), z1 = std::min<int64_t>(dims_[2] - 1, c[2] + ring);
  if (z0 > z1) return;
  for (int64_t x = std::max<int64_t>(0, c[0] - ring); x <= std::min<int64_t>(dims_[0] - 1, c[0] + ring); ++x)
    for (int64_t yy = std::max<int64_t>(0, c[1] - ring); yy <= std::min<int64_t>(dims_[1] - 1, c[1] + ring); ++yy) {
      const int64_t column = (x * dims_[1] + yy) * dims_[2];
      for (uint32_t k = start_[column + z0], end = start_[column + z1 + 1]; k < end; ++k) f(packed_[k].g, packed_[k].p, packed_[k].n);
    }
}

KernelWeights GatherKernel::weights(const Vec3& y, const Vec3& n) const {
  KernelWeights kw;
  for (int ring = 1; ring <= 8; ring *= 2) {
    const float r2 = radius_ * radius_ * ring * ring;
    float total = 0;
    kw.count = 0;
    // Keep the kMax largest weights if more qualify (only in very dense corners).
    for_near(y, ring, [&](uint32_t g, const Vec3& sp, const Vec3& sn) {
      if (dot(sn, n) < kMinNormalDot) return;
      float d2 = length2(sp - y);
      if (d2 >= r2) return;
      float t = 1 - d2 / r2;
      float w = t * t;
      if (kw.count < KernelWeights::kMax) {
        kw.sample[kw.count] = g;
        kw.weight[kw.count++] = w;
      } else {
        int m = 0;
        for (int k = 1; k < kw.count; ++k)
          if (kw.weight[k] < kw.weight[m]) m = k;
        if (w <= kw.weight[m]) return;
        kw.sample[m] = g;
        kw.weight[m] = w;
      }
    });
    for (int k = 0; k < kw.count; ++k) total += kw.weight[k];
    if (kw.count > 0 && total > 0) {
      for (int k = 0; k < kw.count; ++k) kw.weight[k] /= total;
      return kw;
    }
  }
  // Nothing compatible nearby: the nearest compatible sample anywhere (rare: slivers).
  float best = INFINITY;
  int32_t bi = -1;
  for (size_t g = 0; g < gs_.samples.size(); ++g) {
    if (dot(gs_.samples[g].n, n) < kMinNormalDot) continue;
    float d2 = length2(gs_.samples[g].p - y);
    if (d2 < best) best = d2, bi = static_cast<int32_t>(g);
  }
  kw.count = 0;
  if (bi >= 0) {
    kw.sample[0] = static_cast<uint32_t>(bi);
    kw.weight[0] = 1;
    kw.count = 1;
  }
  return kw;
}

}  // namespace relight
