#include "transfer/kernel.h"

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

GatherKernel::GatherKernel(const GatherSamples& gs, float radius)
    : gs_(gs), points_(positions(gs)), grid_(points_, lower_corner(points_), radius), radius_(radius) {}

KernelWeights GatherKernel::weights(const Vec3& y, const Vec3& n) const {
  KernelWeights kw;
  for (int ring = 1; ring <= 8; ring *= 2) {
    const float r2 = radius_ * radius_ * ring * ring;
    float total = 0;
    kw.count = 0;
    // Keep the kMax largest weights if more qualify (only in very dense corners).
    grid_.for_near(y, ring, [&](uint32_t g) {
      const GatherSample& s = gs_.samples[g];
      if (dot(s.n, n) < kMinNormalDot) return;
      float d2 = length2(s.p - y);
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
