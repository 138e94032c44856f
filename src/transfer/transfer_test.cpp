#include <gtest/gtest.h>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <algorithm>

#include "core/error.h"
#include "core/metrics.h"
#include "core/rng.h"
#include "reference/pathtracer.h"
#include "transfer/half.h"
#include "transfer/haar.h"
#include "transfer/kernel.h"
#include "transfer/precompute.h"
#include "transfer/relight_cpu.h"
#include "test_util.h"

namespace relight {
namespace {

Scene cornell(int w, int h) { return load_scene(test::source_dir() + "/scenes/cornell_box.json", {w, h, 0}); }

// A transfer as small as the file-format tests need (200 gather samples, a few paths each).
Transfer tiny_transfer(const Scene& s) {
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 200;
  ps.paths = 8;
  ps.gather_paths = 4;
  return precompute(rt, ps, 0, UINT32_MAX, false);
}

std::string file_bytes(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

GatherSamples some_gather(int n) {
  static Scene s = cornell(8, 8);
  static RayTracer rt(s);
  GatherOptions o;
  o.count = n;
  return make_gather_samples(rt, o);
}

TEST(Haar, RoundTripParsevalAndDotProducts) {
  GatherSamples gs = some_gather(1000);  // not a power of two: unbalanced
  HaarBasis W(gs.nodes);
  ASSERT_EQ(W.size(), 1000u);
  Rng rng(1, 2);
  std::vector<float> a(1000), b(1000), wa(1000), wb(1000), back(1000), scratch;
  for (int i = 0; i < 1000; ++i) a[i] = rng.uniform() * 2 - 1, b[i] = rng.uniform();
  W.forward(a.data(), wa.data(), scratch);
  W.forward(b.data(), wb.data(), scratch);
  W.inverse(wa.data(), back.data(), scratch);
  double na = 0, nwa = 0, dab = 0, dwab = 0;
  for (int i = 0; i < 1000; ++i) {
    EXPECT_NEAR(back[i], a[i], 1e-5);
    na += a[i] * a[i], nwa += wa[i] * wa[i];
    dab += a[i] * b[i], dwab += wa[i] * wb[i];
  }
  EXPECT_NEAR(nwa / na, 1.0, 1e-5);  // Parseval
  EXPECT_NEAR(dwab / dab, 1.0, 1e-5);
  // A constant has only the scaling coefficient: sqrt(N) * c.
  std::vector<float> ones(1000, 1.0f), w1(1000);
  W.forward(ones.data(), w1.data(), scratch);
  EXPECT_NEAR(w1[0], std::sqrt(1000.0), 1e-3);
  for (int i = 1; i < 1000; ++i) EXPECT_NEAR(w1[i], 0.0f, 1e-5);
  EXPECT_EQ(W.support(0), 1000u);
}

TEST(Half, RoundTripAndRounding) {
  for (float v : {0.0f, 1.0f, -2.5f, 65504.0f, 6.1035156e-05f, 5.9604645e-08f, 0.1f, 1234.5f})
    EXPECT_NEAR(half_to_float(float_to_half(v)), v, std::fabs(v) * 1e-3 + 1e-10) << v;
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_TRUE(std::isinf(half_to_float(float_to_half(1e6f))));
  Rng rng(3, 4);
  for (int i = 0; i < 10000; ++i) {
    float v = (rng.uniform() - 0.5f) * 100;
    EXPECT_NEAR(half_to_float(float_to_half(v)), v, std::fabs(v) * 4.9e-4 + 1e-7);
  }
}

TEST(Half, BranchFreeDecodeIsTheReferenceOnEveryValue) {
  auto all_values = [](const char* how) {
    for (uint32_t h = 0; h < 65536; ++h) {
      const float a = half_to_float(static_cast<uint16_t>(h)), b = half_to_float_scaled(static_cast<uint16_t>(h));
      uint32_t ba, bb;
      std::memcpy(&ba, &a, 4), std::memcpy(&bb, &b, 4);
      ASSERT_EQ(ba, bb) << "half bits " << h << how;
    }
  };
  all_values("");
#if defined(__x86_64__) || defined(__i386__)
  // Also where subnormals are flushed (DAZ and FTZ, as Embree leaves the TBB workers it ran on).
  const unsigned csr = _mm_getcsr();
  _mm_setcsr(csr | 0x8040u);
  all_values(" (DAZ, FTZ)");
  _mm_setcsr(csr);
#endif
}

TEST(Kernel, IsAPartitionOfUnityOnEverySurface) {
  Scene s = cornell(8, 8);
  RayTracer rt(s);
  GatherOptions o;
  o.count = 2000;
  GatherSamples gs = make_gather_samples(rt, o);
  GatherKernel k(gs, 2 * gs.spacing);
  Rng rng(5, 6);
  for (int i = 0; i < 2000; ++i) {
    size_t t = std::min(s.triangles.size() - 1, static_cast<size_t>(rng.uniform() * s.triangles.size()));
    float a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Triangle& tri = s.triangles[t];
    Vec3 p = s.positions[tri.v[0]] * (1 - a - b) + s.positions[tri.v[1]] * a + s.positions[tri.v[2]] * b;
    KernelWeights kw = k.weights(p, s.face_normal(t));
    ASSERT_GT(kw.count, 0);
    float sum = 0;
    for (int j = 0; j < kw.count; ++j) {
      EXPECT_GE(kw.weight[j], 0.0f);
      EXPECT_GT(dot(gs.samples[kw.sample[j]].n, s.face_normal(t)), 0.0f);
      sum += kw.weight[j];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5);
  }
}

// The kernel's neighbour search (a dense array of cells where the samples' bounds are compact,
// the hash grid where they are not: two small quads 100 km apart) finds what a brute-force
// search finds: every compatible sample within the radius, weighted (1 - d^2/R^2)^2 and
// normalised, for points on the surfaces, near them, and outside every cell (the widening rings).
TEST(Kernel, NeighboursAreTheBruteForceOnesWithEitherCellIndex) {
  test::TempDir dir;
  Scene far = load_scene(dir.write("far.json", R"({ "camera": { "position": [0, 0, 3], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 4, "height": 4 },
    "geometry": [ { "shape": "quad", "corners": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]] },
                  { "shape": "quad", "corners": [[99999, -1, 0], [100001, -1, 0], [100001, 1, 0], [99999, 1, 0]] } ] })"));
  for (Scene* s : {new Scene(cornell(8, 8)), new Scene(far)}) {
    std::unique_ptr<Scene> owned(s);
    RayTracer rt(*s);
    GatherOptions o;
    o.count = 2000;
    GatherSamples gs = make_gather_samples(rt, o);
    const float R = 2 * gs.spacing;
    GatherKernel k(gs, R);
    EXPECT_EQ(k.dense_cells(), s->positions.size() != far.positions.size()) << "the Cornell box's cells are dense, the far quads' hashed";
    Rng rng(7, 8);
    int checked = 0;
    for (int i = 0; i < 3000; ++i) {
      size_t t = std::min(s->triangles.size() - 1, static_cast<size_t>(rng.uniform() * s->triangles.size()));
      float a = rng.uniform(), b = rng.uniform();
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const Triangle& tri = s->triangles[t];
      const Vec3 n = s->face_normal(t);
      Vec3 p = s->positions[tri.v[0]] * (1 - a - b) + s->positions[tri.v[1]] * a + s->positions[tri.v[2]] * b;
      if (i % 3 == 1) p += n * (R * 0.5f * rng.uniform());  // near the surface
      if (i % 3 == 2) p += n * (R * 3.0f);                    // beyond the first ring
      const KernelWeights kw = k.weights(p, n);
      ASSERT_GT(kw.count, 0);
      float sum = 0;
      for (int j = 0; j < kw.count; ++j) sum += kw.weight[j];
      EXPECT_NEAR(sum, 1.0f, 1e-5);
      // Brute force within R (the first ring's answer, where it has one and no more than kMax).
      std::vector<std::pair<uint32_t, float>> want;
      float total = 0;
      for (uint32_t g = 0; g < gs.samples.size(); ++g) {
        const float d2 = length2(gs.samples[g].p - p);
        if (dot(gs.samples[g].n, n) < 0.25f || d2 >= R * R) continue;
        const float w = (1 - d2 / (R * R)) * (1 - d2 / (R * R));
        want.emplace_back(g, w), total += w;
      }
      if (want.empty() || want.size() > size_t(KernelWeights::kMax)) continue;
      ASSERT_EQ(kw.count, static_cast<int>(want.size())) << "point " << i;
      for (const auto& [g, w] : want) {
        const uint32_t* at = std::find(kw.sample, kw.sample + kw.count, g);
        ASSERT_NE(at, kw.sample + kw.count) << "point " << i << ": sample " << g << " missed";
        EXPECT_NEAR(kw.weight[at - kw.sample], w / total, 1e-5f);
      }
      ++checked;
    }
    EXPECT_GT(checked, 1000);
  }
}

// A closed room (inward cube) of one diffuse albedo.
std::string closed_cube(float albedo, const std::string& light) {
  std::string a = std::to_string(albedo);
  return R"({ "camera": { "position": [0.1, 0.2, 0.3], "target": [0, 0, -1], "fov": 80 },
    "film": { "width": 12, "height": 10 },
    "materials": { "m": { "baseColor": [)" + a + "," + a + "," + a + R"(], "specular": 0, "roughness": 1 } },
    "geometry": [ { "shape": "mesh", "material": "m",
      "positions": [[-1,-1,-1],[1,-1,-1],[1,1,-1],[-1,1,-1],[-1,-1,1],[1,-1,1],[1,1,1],[-1,1,1]],
      "indices": [0,1,2, 0,2,3, 5,4,7, 5,7,6, 4,0,3, 4,3,7, 1,5,6, 1,6,2, 4,5,1, 4,1,0, 3,2,6, 3,6,7] } ],
    "lights": [ )" + light + " ] }";
}

TEST(Transfer, FAppliedToOneIsOneInAClosedScene) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", closed_cube(0.5f, R"({ "type": "point", "position": [0, 0, 0], "intensity": 1 })")));
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 600;
  ps.paths = 64;
  ps.gather_paths = 16;
  ps.coeffs = 0;
  ps.coeffs_m = 0;
  ps.view_spp = 2;
  Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  ASSERT_EQ(t.view.background_count(), 0u);
  CpuRelighter relight(rt, t);
  std::vector<float> rows = relight.apply_f_rows(std::vector<Vec3>(t.gather.samples.size(), Vec3(1)));
  ASSERT_EQ(rows.size(), 12u * 10u);  // one diffuse row per pixel
  for (size_t r = 0; r < rows.size(); ++r) {
    EXPECT_EQ(t.F.info[r].channels, 1u);
    EXPECT_NEAR(rows[r], 1.0f, 2e-3f) << "row " << r;  // binary16 coefficients: ~1e-3
  }
}

// A furnace: a closed sphere of radius 2 of `material` (scene JSON), a point light of intensity 3
// and the camera (90°, side x side pixels) at its centre.
Scene furnace_sphere(test::TempDir& dir, const std::string& material, int side, int segments) {
  return load_scene(dir.write("s.json", R"({ "camera": { "position": [0, 0, 0], "direction": [0, 0, -1], "fov": 90 },
    "film": { "width": )" + std::to_string(side) + R"(, "height": )" + std::to_string(side) + R"( },
    "materials": { "m": )" + material + R"( },
    "geometry": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 2, "segments": )" + std::to_string(segments) +
                                               R"(, "inward": true, "material": "m" } ],
    "lights": [ { "type": "point", "position": [0, 0, 0], "intensity": 3 } ] })"));
}

// The furnaces' precompute: enough gather samples and bounces for 1 %, every coefficient kept.
PrecomputeSettings furnace_settings() {
  PrecomputeSettings ps;
  ps.gather_count = 2048;
  ps.paths = 128;
  ps.gather_paths = 256;
  ps.bounces = 32;
  ps.coeffs = 0;
  ps.coeffs_m = 0;
  return ps;
}

TEST(Transfer, ClosedSphereFurnaceRelitFromItsTransferFile) {
  // rho^2 E / (pi (1 - rho)) everywhere, from a saved and reloaded transfer with K = all.
  test::TempDir dir;
  const float R = 2, I = 3, rho = 0.5f;
  Scene s = furnace_sphere(dir, R"({ "baseColor": [0.5, 0.5, 0.5], "specular": 0, "roughness": 1 })", 8, 128);
  RayTracer rt(s);
  const PrecomputeSettings ps = furnace_settings();
  save_transfer(dir / "f.xfer", precompute(rt, ps, 0, UINT32_MAX, false));
  Transfer t = load_transfer(dir / "f.xfer");
  check_transfer_for(t, s, "f.xfer");
  CpuRelighter relight(rt, t);
  Image img = relight.render(s.lights);
  const double E = I / (R * R), expected = rho * rho * E / (kPi * (1 - rho));
  double sum = 0;
  for (int i = 0; i < 64; ++i) {
    double v = img.data[i * img.nc() + 7];  // indirect.R
    EXPECT_NEAR(v / expected, 1.0, 0.03) << "pixel " << i;
    sum += v;
  }
  EXPECT_NEAR(sum / 64 / expected, 1.0, 0.01);
  // Direct: rho E / pi.
  EXPECT_NEAR(img.data[4] / (rho * E / kPi), 1.0, 0.005);
}

// White furnaces of non-Lambertian materials: a closed sphere lit by a point light at its
// centre, seen from the centre, so every pixel sees the same radiance and the mean over the
// film is one number for relit and path traced. The gather samples' stand-ins take the BRDF's
// directional albedo E(mu) and spread their light as E(mu_o) (docs/DESIGN.md "Gather samples'
// reflectance"); where that is exact in energy and the light field inside the sphere is
// near-uniform in direction (the rough lobes here), the relit indirect is the path-traced one
// within 1 %. Measured (12x12, reference 1024 spp), relit / path-traced indirect per channel:
// dielectric 0.8/0.6/0.3 roughness 1: 1.0007, 1.0009, 1.0005; dielectric 0.5 roughness 0.5:
// 1.0018 (each channel); metal f0 0.9/0.7/0.5 roughness 1: 0.9982, 1.0052, 1.0100 (a metal's
// Schlick Fresnel varies the more with angle the lower its f0: the blue channel, f0 0.5, is at
// the edge; its bound is 1.5 %). With the former gather albedo (hemispherical-average Fresnel,
// no shadowing) the same furnaces gave 1.04 and 0.94 at 32x32. Glossier lobes are not separable
// and are left to the accuracy suite (bench/accuracy.sh), which states their error.
struct FurnaceCase {
  const char* name;
  const char* material;
  double tolerance;  // on relit / path-traced indirect, per channel
};
class MaterialFurnace : public testing::TestWithParam<FurnaceCase> {};

TEST_P(MaterialFurnace, RelitIndirectIsThePathTracedOne) {
  test::TempDir dir;
  Scene s = furnace_sphere(dir, GetParam().material, 12, 96);
  RayTracer rt(s);
  Transfer t = precompute(rt, furnace_settings(), 0, UINT32_MAX, false);
  Image relit = CpuRelighter(rt, t).render(s.lights);
  ReferenceOptions ro;
  ro.spp = 1024;
  ro.progress = false;
  Image ref = PathTracer(rt, ro).render();
  for (int c = 0; c < 3; ++c) {
    double a = 0, b = 0, da = 0, db = 0;
    for (int i = 0; i < 144; ++i) {
      a += relit.data[i * relit.nc() + 7 + c], b += ref.data[i * ref.nc() + 7 + c];  // indirect
      da += relit.data[i * relit.nc() + 4 + c], db += ref.data[i * ref.nc() + 4 + c];  // direct
    }
    ASSERT_GT(b, 0);
    std::printf("%s channel %d: relit / path-traced indirect %.4f, direct %.4f\n", GetParam().name, c, a / b, da / db);
    EXPECT_NEAR(a / b, 1.0, GetParam().tolerance) << GetParam().name << " indirect, channel " << c;
    EXPECT_NEAR(da / db, 1.0, 0.003) << GetParam().name << " direct, channel " << c;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Materials, MaterialFurnace,
    testing::Values(FurnaceCase{"dielectric_diffuse_layer", R"({ "baseColor": [0.8, 0.6, 0.3], "roughness": 1, "specular": 1 })", 0.01},
                    FurnaceCase{"dielectric_rough_half", R"({ "baseColor": [0.5, 0.5, 0.5], "roughness": 0.5, "specular": 1 })", 0.01},
                    FurnaceCase{"rough_metal", R"({ "baseColor": [0.9, 0.7, 0.5], "metallic": 1, "roughness": 1 })", 0.015}),
    [](const testing::TestParamInfo<FurnaceCase>& i) { return std::string(i.param.name); });

// Specular chains (gather/view_samples.h): a near-mirror metal floor (roughness 0.02) reflects
// a Lambertian wall where a narrow spot draws a sharp disc. Through the gather samples the
// floor shows that disc blurred by the kernel; through the chains, sharply, shaded every frame, so
// the reflection follows the spot when it moves (the same transfer, the light moved). Relit
// floor indirect against the path tracer (1024 spp; its noise there about 1 %), relRMSE, measured
// at 48x32: chains 0.069 and 0.069 (two spot positions), through the gather alone 0.235 and
// 0.254.
TEST(Transfer, SpecularChainsShowTheLitRoomSharplyInANearMirror) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("mirror.json", R"({ "camera": { "position": [0, 1, 2], "target": [0, 0.3, -1], "fov": 50 },
    "film": { "width": 48, "height": 32 },
    "materials": { "mirror": { "baseColor": [0.9, 0.9, 0.9], "metallic": 1, "roughness": 0.02 },
                   "wall": { "baseColor": [0.7, 0.6, 0.5], "roughness": 1, "specular": 0 } },
    "geometry": [ { "shape": "quad", "material": "mirror", "corners": [[-4, 0, -1], [-4, 0, 3], [4, 0, 3], [4, 0, -1]] },
                  { "shape": "quad", "material": "wall", "corners": [[-4, 0, -1], [4, 0, -1], [4, 4, -1], [-4, 4, -1]] } ],
    "lights": [ { "type": "spot", "position": [0.3, 1.2, 1.0], "target": [0.3, 0.6, -1], "coneAngle": 12,
                  "softness": 0.2, "intensity": 10 } ] })"));
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 2048;
  ps.paths = 512;
  ps.gather_paths = 64;
  const Transfer chained = precompute(rt, ps, 0, UINT32_MAX, false);
  ps.chain_roughness = 0;
  const Transfer gathered = precompute(rt, ps, 0, UINT32_MAX, false);
  ASSERT_GT(chained.view.chains(), 0u);
  ASSERT_EQ(gathered.view.chains(), 0u);
  // relRMSE of the indirect light over the floor's rows (below the wall's foot in the frame).
  auto floor_error = [](const Image& a, const Image& ref) {
    double num = 0, den = 0;
    for (int y = 19; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x)
        for (int c = 7; c < 10; ++c) {
          const double d = a.at(x, y, c) - ref.at(x, y, c);
          num += d * d, den += double(ref.at(x, y, c)) * ref.at(x, y, c);
        }
    return std::sqrt(num / den);
  };
  for (int move = 0; move < 2; ++move) {
    if (move) s.lights[0].position = Vec3(-0.6f, 1.2f, 1.0f), s.lights[0].direction = normalize(Vec3(0, -0.7f, -2));
    ReferenceOptions ro;
    ro.spp = 1024;
    ro.progress = false;
    const Image ref = PathTracer(rt, ro).render();
    const double e_chain = floor_error(CpuRelighter(rt, chained).render(s.lights), ref);
    const double e_gather = floor_error(CpuRelighter(rt, gathered).render(s.lights), ref);
    std::printf("spot %d: floor indirect relRMSE, chains %.4f, gather only %.4f\n", move, e_chain, e_gather);
    EXPECT_LT(e_chain, 0.10) << "spot " << move;
    EXPECT_GT(e_gather, 2 * e_chain) << "spot " << move;
  }
}

// Truncation without bias: a row cut to its K most important coefficients loses what the
// dropped ones add, which for light (positive) is mostly positive, so the indirect light falls
// with K (0.939 of the uncompressed at K = 128 on the 640x480 Cornell box before). Folding their
// expected contribution under the lighting prior into the root coefficient keeps the mean.
TEST(Transfer, FoldingTheDroppedCoefficientsReducesTheTruncationBias) {
  Scene s = cornell(48, 48);
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 1024;
  ps.paths = 128;
  ps.gather_paths = 32;
  ps.coeffs = 0;  // all: prefixes of it are the truncations at any K
  ps.coeffs_m = 0;
  Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  ASSERT_EQ(t.prior_mean.size(), t.gather.samples.size());
  EXPECT_EQ(t.prior_mean[0], 1.0f);
  std::vector<double> ref;
  double err2 = 0;
  auto indirect_sum = [&](const Transfer& tr) {
    Image img = CpuRelighter(rt, tr).render(s.lights);
    double sum = 0, e2 = 0, r2 = 0;
    std::vector<double> v;
    for (int i = 0; i < 48 * 48; ++i)
      for (int c = 0; c < 3; ++c) v.push_back(img.data[i * img.nc() + 7 + c]), sum += v.back();
    if (ref.empty()) ref = v;
    for (size_t k = 0; k < v.size(); ++k) e2 += (v[k] - ref[k]) * (v[k] - ref[k]), r2 += ref[k] * ref[k];
    err2 = e2 / r2;
    return sum;
  };
  const double full = indirect_sum(t);
  for (size_t K : {16, 32, 64}) {
    Transfer cut = t, folded = t;
    cut.F = t.F.truncated(K), cut.M = t.M.truncated(K);
    folded.F = t.F.truncated(K, t.prior_mean), folded.M = t.M.truncated(K, t.prior_mean);
    const double plain = indirect_sum(cut) / full, e_plain = std::sqrt(err2);
    const double fold = indirect_sum(folded) / full, e_fold = std::sqrt(err2);
    std::printf("K = %zu: indirect mean over the uncompressed %.4f (relRMSE %.4f), folded %.4f (%.4f)\n", K, plain,
                e_plain, fold, e_fold);
    // Measured (48x48, 1024 gather samples): plain 0.900 / 0.905 / 0.929, folded 0.967 / 0.957 /
    // 0.965 at K = 16 / 32 / 64, relRMSE against the uncompressed 0.173 -> 0.153, 0.146 -> 0.120,
    // 0.105 -> 0.084: the fold takes away half the bias or more and lowers the error; it does not
    // reach issue 28's 1 % (docs/DESIGN.md "Truncation without bias" says why).
    EXPECT_LT(std::abs(fold - 1), 0.6 * std::abs(plain - 1)) << "K " << K;
    EXPECT_LT(e_fold, e_plain) << "K " << K;
  }
}

TEST(Transfer, SlicesMergeBitIdentically) {
  test::TempDir dir;
  Scene s = cornell(10, 8);
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 300;
  ps.paths = 16;
  ps.gather_paths = 8;
  ps.coeffs = 32;
  ps.coeffs_m = 32;
  Transfer full = precompute(rt, ps, 0, UINT32_MAX, false);
  save_transfer(dir / "full.xfer", full);
  const uint32_t n = full.total_rows, a = n / 3, b = n / 3 + 50;  // b crosses from F into M
  ASSERT_GT(b, full.F.rows());
  save_transfer(dir / "p2.xfer", precompute(rt, ps, a, b, false));
  save_transfer(dir / "p1.xfer", precompute(rt, ps, 0, a, false));
  save_transfer(dir / "p3.xfer", precompute(rt, ps, b, n, false));
  std::vector<std::string> names = {"p2.xfer", "p1.xfer", "p3.xfer"};
  std::vector<Transfer> parts;
  for (const auto& nm : names) parts.push_back(load_transfer(dir / nm));
  EXPECT_FALSE(parts[0].complete());
  EXPECT_THROW(check_transfer_for(parts[0], s, "p2.xfer"), Error);
  save_transfer(dir / "merged.xfer", merge_transfers(parts, names));
  const std::string ba = file_bytes(dir / "full.xfer"), bb = file_bytes(dir / "merged.xfer");
  EXPECT_EQ(ba.size(), bb.size());
  EXPECT_TRUE(ba == bb) << "merged file differs from the one-shot precompute";
  // A missing slice is reported.
  std::vector<Transfer> gap = {load_transfer(dir / "p1.xfer"), load_transfer(dir / "p3.xfer")};
  EXPECT_THROW(merge_transfers(gap, {"p1.xfer", "p3.xfer"}), Error);
}

TEST(Transfer, TruncatingRowsEqualsPrecomputingFewerCoefficients) {
  Scene s = cornell(8, 8);
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 256;
  ps.paths = 16;
  ps.gather_paths = 8;
  ps.coeffs = 64;
  ps.coeffs_m = 64;
  for (int fold : {0, 1}) {
    ps.fold = fold;
    ps.coeffs = 64;
    Transfer big = precompute(rt, ps, 0, UINT32_MAX, false);
    ps.coeffs = 16;
    Transfer small = precompute(rt, ps, 0, UINT32_MAX, false);
    // (Both keep their probe pixels' rows long, transfer/probes.h: cut those to 16 too.)
    RowSet cut = big.F.truncated(16, big.prior_mean);
    small.F = small.F.truncated(16, small.prior_mean);
    ASSERT_EQ(cut.wbegin, small.F.wbegin) << "fold " << fold;
    if (!fold) {  // without a fold, a prefix is the shorter precompute to the bit
      EXPECT_EQ(cut.words, small.F.words);
      continue;
    }
    // With it, the same coefficients; the root's differs by the half-float rounding of the
    // values folded (the prefix folds stored halves, the precompute the exact values).
    for (size_t r = 0; r < cut.rows(); ++r) {
      const uint64_t step = cut.info[r].channels == 1 ? 1 : 2;
      for (uint64_t w = cut.wbegin[r]; w < cut.wbegin[r + 1]; w += step) {
        ASSERT_EQ(row_index(cut.words[w]), row_index(small.F.words[w])) << "row " << r;
        const float a = row_scalar(cut.words[w]), b = row_scalar(small.F.words[w]);
        EXPECT_NEAR(a, b, 2e-3f * std::max(std::abs(b), 1e-3f)) << "row " << r << " coefficient " << row_index(cut.words[w]);
      }
    }
  }
}

void expect_load_error(const std::filesystem::path& f, const std::string& fragment) {
  try {
    load_transfer(f);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(TransferFile, RejectsCorruptionTruncationFutureVersionsAndOtherScenes) {
  test::TempDir dir;
  Scene s = cornell(6, 6);
  auto f = dir / "t.xfer";
  save_transfer(f, tiny_transfer(s));
  size_t size = std::filesystem::file_size(f);
  const std::string bytes = file_bytes(f);
  auto write = [&](const std::string& b) { std::ofstream(f, std::ios::binary) << b; };
  std::string c = bytes;
  c[size / 2] ^= 0x5a;
  write(c);
  expect_load_error(f, "checksum");
  write(bytes.substr(0, size - 100));
  expect_load_error(f, "truncated");
  write(bytes.substr(0, 10));
  expect_load_error(f, "");
  c = bytes;
  c[8] = 99;  // format version
  write(c);
  expect_load_error(f, "version 99");
  c = bytes;
  c[0] = 'X';
  write(c);
  expect_load_error(f, "not a relight transfer");
  write(bytes);
  Transfer ok = load_transfer(f);
  check_transfer_for(ok, s, "t.xfer");
  // Another film size, and another material: not this transfer's scene.
  Scene other = cornell(6, 7);
  EXPECT_THROW(check_transfer_for(ok, other, "t.xfer"), Error);
  Scene recoloured = cornell(6, 6);
  recoloured.materials[0].base_color.x *= 0.5f;
  EXPECT_THROW(check_transfer_for(ok, recoloured, "t.xfer"), Error);
  // Nor is an environment: adding or turning one keeps the transfer valid.
  Scene lit_by_sky = cornell(6, 6);
  lit_by_sky.environment = Environment{};
  lit_by_sky.environment->image = Image(2, 1, {"R", "G", "B"});
  lit_by_sky.environment->rotation = 1;
  EXPECT_NO_THROW(check_transfer_for(ok, lit_by_sky, "t.xfer"));
  // Lights are not part of the hash: moving them keeps the transfer valid.
  Scene relit = cornell(6, 6);
  relit.lights[0].position.x += 0.1f;
  EXPECT_NO_THROW(check_transfer_for(ok, relit, "t.xfer"));
}

// What a render takes its film size from when none is given: the view section's first words,
// found through the section headers alone; a file that is not a transfer fails as in load_transfer.
TEST(TransferFile, FilmSizeFromItsHeadersAlone) {
  test::TempDir dir;
  auto f = dir / "t.xfer";
  save_transfer(f, tiny_transfer(cornell(6, 4)));
  EXPECT_EQ(transfer_film_size(f), std::make_pair(6, 4));
  const std::string bytes = file_bytes(f);
  auto expect_error = [&](const std::string& b, const std::string& fragment) {
    std::ofstream(f, std::ios::binary | std::ios::trunc) << b;
    try {
      transfer_film_size(f);
      ADD_FAILURE() << "expected an error for " << fragment;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("t.xfer"), std::string::npos) << e.what();
    }
  };
  std::string c = bytes;
  c[0] = 'X';
  expect_error(c, "not a relight transfer");
  c = bytes;
  c[8] = 99;
  expect_error(c, "version 99");
  expect_error(bytes.substr(0, 10), "not a relight transfer");
  expect_error(bytes.substr(0, 30), "truncated");  // inside the first section's header
  expect_error(bytes.substr(0, 60), "truncated");  // the header section cut short
  // A film width no scene can have (a flipped bit): the file is named, not the scene's film.
  uint64_t head_size;
  std::memcpy(&head_size, bytes.data() + 16 + 8, 8);
  c = bytes;
  const int32_t wide = 1 << 20;
  std::memcpy(c.data() + 16 + 24 + head_size + 24, &wide, 4);
  expect_error(c, "film size 1048576x4 is impossible");
  std::filesystem::remove(f);
  EXPECT_THROW(transfer_film_size(f), Error);
}

TEST(CpuRelight, FiniteForExtremeAndDegenerateLights) {
  Scene s = cornell(16, 16);
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 500;
  ps.paths = 16;
  ps.gather_paths = 8;
  ps.coeffs = 16;  // heavy truncation: negative lobes are likely
  Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  CpuRelighter relight(rt, t);
  std::vector<Light> lights = s.lights;
  lights[0].intensity = 1e9f;  // extreme
  Light touching = s.lights[0];
  touching.position = Vec3(0.278f, 0.0f, 0.28f);  // on the floor
  lights.push_back(touching);
  Light zero = s.lights[1];
  zero.intensity = 0;
  lights.push_back(zero);
  RelightStats st;
  Image img = relight.render(lights, {}, &st);
  for (float v : img.data) ASSERT_TRUE(std::isfinite(v));
  for (int i = 0; i < 16 * 16; ++i) EXPECT_GE(img.data[i * img.nc() + 7], 0.0f);  // clamped
}

// Direct light does not depend on the scene's scale: the Cornell box (0.56 m) at 56 nm and at
// 5600 km gives the same direct light (no absolute distance threshold in the light samples).
TEST(CpuRelight, DirectLightIsTheSameAtAnySceneScale) {
  auto direct = [](float k) {
    Scene s = test::scaled(cornell(16, 16), k);
    RayTracer rt(s);
    PrecomputeSettings ps;
    ps.gather_count = 64;
    ps.paths = 2;
    ps.gather_paths = 2;
    Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
    return CpuRelighter(rt, t).render(s.lights, {});
  };
  const Image one = direct(1);
  for (float k : {1e-7f, 1e7f}) {
    const Image other = direct(k);
    const double rel = compare_images(other, one, {"direct.R", "direct.G", "direct.B"}).rel_rmse;
    EXPECT_LT(rel, 1e-4) << "scale " << k;
  }
}

// The CPU path's light cache: each frame is the uncached frame to the bit, and only the lights
// that changed are shaded again (on the glossy spheres: rect, spot and point lights, chains).
TEST(CpuLightCache, FramesAreTheUncachedOnesToTheBitAndShadeOnlyWhatChanged) {
  Scene s = load_scene(test::source_dir() + "/scenes/glossy_spheres.json", {24, 16, 0});
  RayTracer rt(s);
  const Transfer t = tiny_transfer(s);
  ASSERT_TRUE(t.view.chains()) << "the scene must have specular chains for this test";
  const CpuRelighter relight(rt, t);
  CpuLightCache cache;
  std::vector<Light> lights = s.lights;
  lights.back().enabled = true;  // (the sun, off in the scene)
  ASSERT_EQ(lights.size(), 4u);
  RelightOptions o;
  // One frame through the cache: the uncached frame's bits; `shaded` lights shaded, the other
  // lit ones from the cache.
  auto frame = [&](size_t shaded, const char* what) {
    RelightStats cached_st, plain_st;
    const Image with = relight.render(lights, o, &cached_st, &cache);
    const Image without = relight.render(lights, o, &plain_st);
    EXPECT_EQ(with.data, without.data) << what;
    EXPECT_EQ(cached_st.lights_shaded, shaded) << what;
    EXPECT_EQ(cached_st.lights_shaded + cached_st.lights_cached, plain_st.lights_shaded) << what;
    EXPECT_EQ(plain_st.lights_cached, 0u) << what;
    if (shaded < plain_st.lights_shaded) {
      EXPECT_LT(cached_st.shadow_rays, plain_st.shadow_rays) << what;
    }
    // Given back, as the frame engine does: the next frame is written into its buffer. Its
    // light-dependent channels spoiled first (all but A, the coverage), so that one the next
    // frame failed to write would show.
    Image back = with;
    const size_t nc = back.channels.size();
    for (size_t i = 0; i < back.data.size(); ++i)
      if (i % nc < kLitChannels && i % nc != 3) back.data[i] = std::nanf("");
    cache.recycle(std::move(back));
    return with;
  };
  const Image first = frame(4, "the first frame");
  frame(0, "the same lights again");
  lights[1].position = lights[1].position + Vec3(0.1f, 0, 0);
  frame(1, "one light moved");
  lights[0].intensity *= 2;
  frame(1, "one light brighter (its radiance is part of its key)");
  lights[2].enabled = false;
  frame(0, "one light disabled");
  lights[2].enabled = true;
  frame(0, "the light enabled again: its slot was kept");
  lights[3].shadows = false;
  frame(1, "one light's shadows off");
  lights[3].shadows = true;
  frame(1, "and on again");
  o.rect_samples = 4;
  frame(4, "other rect samples: every slot forgotten");
  o.shading_rate = ShadingRate::Pixel;
  frame(4, "another shading rate: every slot forgotten");
  frame(0, "the same again at that rate");
  // More lights than slots: those after the slots are shaded every frame.
  for (int i = 0; i < 6; ++i) {
    Light extra = s.lights[2];
    extra.position = extra.position + Vec3(0.05f * i, 0, 0);
    lights.push_back(extra);
  }
  ASSERT_GT(lights.size(), CpuLightCache::kSlots);
  frame(6, "six more lights: four new in slots, two after the slots");
  frame(lights.size() - CpuLightCache::kSlots, "again: only those after the slots");
  // Another relighter over the same transfer: the cache is forgotten, not read.
  const CpuRelighter other(rt, t);
  RelightStats st;
  // (A frame of the first relighter given back, its AOVs spoiled: the other one does not take it.)
  Image spoiled = relight.render(lights, o, nullptr, &cache);
  for (size_t i = kLitChannels; i < spoiled.data.size(); i += spoiled.channels.size()) spoiled.data[i] = -1;
  cache.recycle(std::move(spoiled));
  EXPECT_EQ(other.render(lights, o, &st, &cache).data, other.render(lights, o).data);
  EXPECT_EQ(st.lights_shaded, lights.size());
  EXPECT_FALSE(first.data.empty());
}

}  // namespace
}  // namespace relight
