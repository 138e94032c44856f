// CPCA compression of the environment transfer (issue 27, item 4): with every vector kept it is
// exact; the per-frame radiance from clusters equals the radiance of the decompressed transfer;
// the error falls as vectors and clusters are added; all-zero rows and slices; and, on env_test's
// open scene under a sky gradient with a sun, size, error and frame time against the
// uncompressed transfer and against plain SH truncation at the same size.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/image.h"
#include "env/cpca.h"
#include "env/env_lighting.h"
#include "scene/raytracer.h"
#include "sh/known_envs.h"
#include "env/env_test_scene.h"
#include "test_util.h"
#include "transfer/precompute.h"

namespace relight {
namespace {

constexpr int kW = 64, kH = 48, kOrder = 8;
constexpr size_t kPixels = size_t(kW) * kH;

// A sky gradient with a sun (a 6° disc): the sun puts energy in every band.
Image sky_and_sun() {
  Image sky = sh::sky_gradient_environment(256, 128, Vec3(0.15f, 0.12f, 0.1f), Vec3(0.4f, 0.6f, 1.0f));
  const Image sun = sh::disc_environment(256, 128, Eigen::Vector3d(0.5, 0.7, 0.4).normalized(), 0.1,
                                         Vec3(60, 55, 45));
  for (size_t i = 0; i < sky.data.size(); ++i) sky.data[i] += sun.data[i];
  return sky;
}

// The scene's environment transfer (order kOrder, precompute seed `seed`) and the frame's lighting.
struct Case {
  EnvTransfer t;
  sh::CoeffsRgb l;
};
Case make_case(uint32_t seed) {
  test::TempDir dir;
  const Image map = sky_and_sun();
  write_exr(dir / "env.exr", map, "lin_rec709");
  const Scene scene = load_scene(test::open_env_scene(dir, "env.exr", 1.0f), {kW, kH, 0});
  const RayTracer rt(scene);
  PrecomputeSettings ps;
  ps.gather_count = 256, ps.paths = 16, ps.gather_paths = 8, ps.coeffs = 32, ps.view_spp = 4;
  ps.seed = seed;
  EnvSettings es;
  es.order = kOrder, es.paths = 256;
  Case out;
  out.t = precompute(rt, ps, 0, UINT32_MAX, false, nullptr, es).env;
  out.l = EnvLighting(map, kOrder).coefficients(env_look(*scene.environment));
  return out;
}
const Case& open_scene_case() {
  static const Case c = make_case(0);
  return c;
}

double rel_rmse(const std::vector<float>& a, const std::vector<float>& b) {
  double num = 0, den = 0;
  for (size_t i = 0; i < a.size(); ++i) num += double(a[i] - b[i]) * (a[i] - b[i]), den += double(b[i]) * b[i];
  return std::sqrt(num / den);
}

double transfer_rel_error(const EnvTransfer& a, const EnvTransfer& b) {
  return rel_rmse(a.coeffs, b.coeffs);
}

// The transfer with only its first k SH coefficients a channel kept (the rest zero), and that
// truncated transfer's size (k × 3 floats a pixel).
EnvTransfer truncated(const EnvTransfer& t, int k) {
  EnvTransfer out = t;
  const size_t stride = t.stride();
  for (size_t p = 0; p < t.rows(); ++p)
    std::fill(out.coeffs.begin() + long(p * stride + size_t(k) * 3), out.coeffs.begin() + long((p + 1) * stride), 0.0f);
  return out;
}
size_t truncated_bytes(const EnvTransfer& t, int k) { return t.rows() * size_t(k) * 3 * sizeof(float); }

// The fastest of `reps` runs of f, in milliseconds.
template <class F>
double best_ms(int reps, F&& f) {
  double best = 1e30;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// The film `times` over (its pixels repeated): frame times at a larger film without a larger
// precompute.
EnvTransfer tiled(const EnvTransfer& t, size_t times) {
  EnvTransfer out = t;
  out.pixel_begin = 0, out.pixel_end = uint32_t(t.rows() * times);
  out.coeffs.clear();
  for (size_t i = 0; i < times; ++i) out.coeffs.insert(out.coeffs.end(), t.coeffs.begin(), t.coeffs.end());
  return out;
}
CpcaTransfer tiled(const CpcaTransfer& c, size_t times) {
  CpcaTransfer out = c;
  out.pixel_begin = 0, out.pixel_end = uint32_t(c.rows() * times);
  out.cluster.clear(), out.weights.clear();
  for (size_t i = 0; i < times; ++i) {
    out.cluster.insert(out.cluster.end(), c.cluster.begin(), c.cluster.end());
    out.weights.insert(out.weights.end(), c.weights.begin(), c.weights.end());
  }
  return out;
}

CpcaOptions options(int clusters, int vectors, uint32_t seed = 0) {
  CpcaOptions o;
  o.clusters = clusters, o.vectors = vectors, o.seed = seed;
  return o;
}

TEST(Cpca, EveryVectorKeptIsExact) {
  const Case& c = open_scene_case();
  ASSERT_TRUE(c.t.present());
  const int dim = int(c.t.stride());
  for (int clusters : {1, 5}) {
    CpcaReport rep;
    const CpcaTransfer z = compress_cpca(c.t, options(clusters, dim), &rep);
    EXPECT_LT(transfer_rel_error(decompress(z), c.t), 1e-5) << clusters;
    EXPECT_LT(rep.error, 1e-10) << clusters;
    std::vector<float> a, b;
    cpca_radiance(z, kPixels, c.l, a);
    env_radiance(c.t, kPixels, c.l, b);
    EXPECT_LT(rel_rmse(a, b), 1e-5) << clusters;
  }
}

TEST(Cpca, RadianceFromClustersIsTheDecompressedTransfersRadiance) {
  const Case& c = open_scene_case();
  for (auto [clusters, vectors] : {std::pair{1, 0}, {16, 4}, {64, 8}}) {
    const CpcaTransfer z = compress_cpca(c.t, options(clusters, vectors));
    EXPECT_EQ(z.clusters(), size_t(clusters));
    std::vector<float> a, b;
    cpca_radiance(z, kPixels, c.l, a);
    env_radiance(decompress(z), kPixels, c.l, b);
    double rms = 0;
    for (float v : b) rms += double(v) * v;
    rms = std::sqrt(rms / double(b.size()));
    ASSERT_GT(rms, 0);
    for (size_t i = 0; i < a.size(); ++i)
      ASSERT_NEAR(a[i], b[i], 2e-5 * (std::abs(b[i]) + rms)) << i << " at " << clusters << "x" << vectors;
  }
}

TEST(Cpca, ErrorFallsAsVectorsAndClustersAreAdded) {
  const Case& c = open_scene_case();
  double last = 2;
  for (int vectors : {0, 1, 2, 4, 8, 16}) {
    CpcaReport rep;
    const CpcaTransfer z = compress_cpca(c.t, options(8, vectors), &rep);
    EXPECT_LT(rep.error, last) << vectors << " vectors";
    EXPECT_NEAR(rep.error, std::pow(transfer_rel_error(decompress(z), c.t), 2), 1e-6);
    for (size_t i = 1; i < rep.pass_error.size(); ++i)
      EXPECT_LE(rep.pass_error[i], rep.pass_error[i - 1] * (1 + 1e-9)) << "pass " << i << ", " << vectors << " vectors";
    last = rep.error;
  }
  last = 2;
  for (int clusters : {1, 4, 16, 64}) {
    CpcaReport rep;
    compress_cpca(c.t, options(clusters, 4), &rep);
    EXPECT_LT(rep.error, last) << clusters << " clusters";
    last = rep.error;
  }
}

TEST(Cpca, TheSameSeedGivesTheSameResult) {
  const Case& c = open_scene_case();
  const CpcaTransfer a = compress_cpca(c.t, options(16, 4, 7)), b = compress_cpca(c.t, options(16, 4, 7));
  EXPECT_EQ(a.cluster, b.cluster);
  EXPECT_EQ(a.weights, b.weights);
  EXPECT_EQ(a.basis, b.basis);
}

// A slice (pixels [500, 2500)) with some all-zero rows: those get no cluster and radiance 0,
// and pixels outside the slice stay 0.
TEST(Cpca, ZeroRowsAndSlices) {
  const Case& c = open_scene_case();
  EnvTransfer s;
  s.order = c.t.order, s.pixel_begin = 500, s.pixel_end = 2500;
  const size_t stride = s.stride();
  s.coeffs.assign(c.t.coeffs.begin() + long(500 * stride), c.t.coeffs.begin() + long(2500 * stride));
  for (size_t r = 0; r < s.rows(); r += 7) std::fill(s.coeffs.begin() + long(r * stride), s.coeffs.begin() + long((r + 1) * stride), 0.0f);
  const CpcaTransfer z = compress_cpca(s, options(16, 4));
  std::vector<float> a, b;
  cpca_radiance(z, kPixels, c.l, a);
  env_radiance(s, kPixels, c.l, b);
  for (size_t r = 0; r < s.rows(); ++r)
    if (r % 7 == 0) {
      EXPECT_EQ(z.cluster[r], kNoCluster);
      for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(a[(500 + r) * 3 + size_t(ch)], 0.0f);
    } else {
      EXPECT_LT(z.cluster[r], 16);
    }
  for (size_t p = 0; p < 500; ++p) EXPECT_EQ(a[p * 3], 0.0f);
  for (size_t p = 2500; p < kPixels; ++p) EXPECT_EQ(a[p * 3], 0.0f);
  EXPECT_LT(rel_rmse(a, b), 0.2);
  // All zero: nothing to cluster, all radiance 0.
  std::fill(s.coeffs.begin(), s.coeffs.end(), 0.0f);
  const CpcaTransfer none = compress_cpca(s, options(16, 4));
  EXPECT_EQ(none.clusters(), 0u);
  cpca_radiance(none, kPixels, c.l, a);
  EXPECT_EQ(*std::max_element(a.begin(), a.end()), 0.0f);
}

TEST(Cpca, OptionsOutOfRangeThrow) {
  const Case& c = open_scene_case();
  EXPECT_THROW(compress_cpca(c.t, options(0, 4)), Error);
  EXPECT_THROW(compress_cpca(c.t, options(70000, 4)), Error);
  EXPECT_THROW(compress_cpca(c.t, options(4, int(c.t.stride()) + 1)), Error);
  EXPECT_THROW(compress_cpca(EnvTransfer{}, options(4, 4)), Error);
  std::vector<float> rgb;
  EXPECT_THROW(cpca_radiance(compress_cpca(c.t, options(4, 4)), kPixels, c.l.topRows(4), rgb), Error);
}

// The sweep. Measured (64×48 film, order 8: 192 floats a pixel, uncompressed 2304 KB; 256 paths
// a pixel). relRMSE: the env radiance against the uncompressed transfer's; in brackets against
// an independent precompute (seed 1), which the uncompressed transfer itself misses by 0.0634
// (its noise alone: 0.0448) — so from about 64 × 8 on, what CPCA drops is mostly noise. Frame
// times at the film tiled 25 times (320×240), best of 50 frames on this machine's 2 shared,
// busy cores (±2×); env_radiance of the uncompressed transfer there: 2.4–2.9 ms. "trunc k": the
// first k SH coefficients a channel kept, at the CPCA's size or just under; "bands": whole bands
// only (order m, m² ≤ k).
//   clusters × N   KB      relRMSE (indep.)   ms     trunc k   KB     relRMSE   bands
//    1 ×  4         57.8   0.262 (0.265)     0.24    1         36.0   0.496     0.496 (m 1)
//    4 ×  4         69.0   0.218 (0.222)     0.39    1         36.0   0.496     0.496 (m 1)
//   16 ×  4        114.0   0.130 (0.137)     0.25    3        108.0   0.362     0.496 (m 1)
//    4 ×  8        129.0   0.117 (0.125)     0.53    3        108.0   0.362     0.496 (m 1)
//   16 ×  8        210.0   0.089 (0.096)     0.68    5        180.0   0.313     0.311 (m 2)
//   64 ×  8        534.0   0.048 (0.065)     0.77   14        504.0   0.412     0.497 (m 3)
//   16 × 16        402.0   0.048 (0.072)     1.17   11        396.0   0.483     0.497 (m 3)
//   64 × 16       1014.0   0.029 (0.064)     1.28   28       1008.0   0.150     0.145 (m 5)
// (Truncation is poor under a sun: the transfer's high bands carry most of the sun's light, and
// a band cut part-way can be worse than a shorter one.)
TEST(Cpca, SizeErrorAndFrameTimeAgainstUncompressedAndTruncation) {
  const Case& c = open_scene_case();
  constexpr size_t kTimes = 25;  // 320×240
  std::vector<float> full, rgb;
  env_radiance(c.t, kPixels, c.l, full);
  const EnvTransfer big = tiled(c.t, kTimes);
  // The uncompressed transfer's own Monte Carlo noise: two precomputes' difference / √2.
  std::vector<float> other;
  env_radiance(make_case(1).t, kPixels, c.l, other);
  std::printf("[measurement] noise of the uncompressed transfer's radiance (relRMSE): %.4f; against the other: %.4f\n",
              rel_rmse(other, full) / std::sqrt(2.0), rel_rmse(full, other));
  const double full_ms = best_ms(50, [&] { env_radiance(big, big.rows(), c.l, rgb); });
  std::printf("[measurement] uncompressed: %.1f KB, env_radiance at 320x240 %.3f ms\n", double(c.t.bytes()) / 1024, full_ms);
  std::printf("[measurement] clusters x vectors  KB  relRMSE (vs other)  cpca_ms(320x240)  | trunc k  KB  relRMSE  whole bands\n");
  double cpca_at_budget = 0, trunc_at_budget = 0;
  for (auto [clusters, vectors] : {std::pair{1, 4}, {4, 4}, {16, 4}, {4, 8}, {16, 8}, {64, 8}, {16, 16}, {64, 16}}) {
    const CpcaTransfer z = compress_cpca(c.t, options(clusters, vectors));
    cpca_radiance(z, kPixels, c.l, rgb);
    const double err = rel_rmse(rgb, full), err_other = rel_rmse(rgb, other);
    const CpcaTransfer zbig = tiled(z, kTimes);
    const double ms = best_ms(50, [&] { cpca_radiance(zbig, zbig.rows(), c.l, rgb); });
    const int k = std::min(kOrder * kOrder, int(z.bytes() / (c.t.rows() * 3 * sizeof(float))));
    std::vector<float> tr;
    env_radiance(truncated(c.t, k), kPixels, c.l, tr);
    const double terr_k = rel_rmse(tr, full);
    // Also whole bands only (order m, m² ≤ k): often better than a band cut part-way.
    const int m = int(std::sqrt(double(k)) + 1e-9);
    env_radiance(truncated(c.t, m * m), kPixels, c.l, tr);
    const double terr = std::min(rel_rmse(tr, full), terr_k);
    std::printf("[measurement] %3d x %2d  %7.1f  %.4f (%.4f)  %.3f  | %2d  %7.1f  %.4f  order %d: %.4f\n", clusters, vectors,
                double(z.bytes()) / 1024, err, err_other, ms, k, double(truncated_bytes(c.t, k)) / 1024, terr_k, m, rel_rmse(tr, full));
    if (clusters == 16 && vectors == 8) cpca_at_budget = err, trunc_at_budget = terr;
  }
  // At 16 clusters × 8 vectors CPCA is far more accurate than either truncation at the same size.
  EXPECT_LT(cpca_at_budget, 0.5 * trunc_at_budget);
}

}  // namespace
}  // namespace relight
