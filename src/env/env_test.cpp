// Environment PRT for the fixed view (issue 27): the precomputed per-pixel SH transfer against
// the path tracer under band-limited environments (where SH is exact, so what is left is the
// precompute's noise), rotation in SH space against a re-projected rotated map, map swaps
// (linearity), the transfer file's environment section (round trip, slices), on an open scene
// of a Lambertian floor, a glTF-default dielectric, a rough metal and a glossy sphere.
#include <gtest/gtest.h>

#include <cmath>

#include "core/image.h"
#include "engine/frame_engine.h"
#include "gpu/vulkan.h"
#include "env/cpca.h"
#include "env/env_lighting.h"
#include "reference/pathtracer.h"
#include "scene/raytracer.h"
#include "sh/known_envs.h"
#include "env/env_test_scene.h"
#include "test_util.h"
#include "transfer/precompute.h"

namespace relight {
namespace {

constexpr int kW = 40, kH = 30;

struct EnvCase {
  Scene scene;
  std::unique_ptr<RayTracer> rt;
  Transfer t;
};

EnvCase make_case(const test::TempDir& dir, const Image& map, int order, int paths, const std::string& rotation = "0") {
  write_exr(dir / "env.exr", map, "lin_rec709");
  EnvCase c;
  c.scene = load_scene(test::open_env_scene(dir, "env.exr", 1.5f, rotation), {kW, kH, 0});
  c.rt = std::make_unique<RayTracer>(c.scene);
  PrecomputeSettings ps;
  ps.gather_count = 256, ps.paths = 16, ps.gather_paths = 8, ps.coeffs = 32, ps.view_spp = 4;
  EnvSettings es;
  es.order = order, es.paths = paths;
  c.t = precompute(*c.rt, ps, 0, UINT32_MAX, false, nullptr, es);
  return c;
}

// relRMSE of the three channels at `c0` of a against those at `c1` of b, on 2x2 blocks (the
// reference's noise is per pixel).
double block_rel_rmse(const Image& a, int ca, const Image& b, int cb) {
  double num = 0, den = 0;
  for (int y = 0; y + 1 < a.height; y += 2)
    for (int x = 0; x + 1 < a.width; x += 2)
      for (int k = 0; k < 3; ++k) {
        double va = 0, vb = 0;
        for (int j = 0; j < 4; ++j) va += a.at(x + j % 2, y + j / 2, ca + k), vb += b.at(x + j % 2, y + j / 2, cb + k);
        num += (va - vb) * (va - vb), den += vb * vb;
      }
  return std::sqrt(num / den);
}
double mean_ratio(const Image& a, int ca, const Image& b, int cb) {
  double sa = 0, sb = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int k = 0; k < 3; ++k) sa += a.at(x, y, ca + k), sb += b.at(x, y, cb + k);
  return sa / sb;
}

// A sky linear in y (bands 0 and 1: exact in SH of order 2 and up): the relit frame's
// environment is the path tracer's, up to the two estimators' noise.
// (Tilted about X by the scene's general rotation form: the two renderers must agree on it.)
class EnvPrtSky : public ::testing::TestWithParam<const char*> {};
TEST_P(EnvPrtSky, ASkyGradientRelitIsThePathTracedSky) {
  test::TempDir dir;
  const Image sky = sh::sky_gradient_environment(64, 32, Vec3(0.15f, 0.12f, 0.1f), Vec3(0.4f, 0.6f, 1.0f));
  EnvCase c = make_case(dir, sky, 3, 512, GetParam());
  ASSERT_TRUE(c.t.env.present());
  EXPECT_EQ(c.t.env.rows(), size_t(kW) * kH);
  FrameEngine engine(c.scene, c.t, false, {});
  ASSERT_TRUE(engine.has_environment());
  const Image& frame = engine.render({}, {});
  const int env = frame.channel("env.R");
  ASSERT_GE(env, 0);
  ReferenceOptions ro;
  ro.spp = 512;
  ro.progress = false;
  const Image ref = PathTracer(*c.rt, ro).render();
  const double rel = block_rel_rmse(frame, frame.channel("R"), ref, ref.channel("R"));
  const double ratio = mean_ratio(frame, frame.channel("R"), ref, ref.channel("R"));
  // Measured: 2x2-block relRMSE 0.0138 (tilted: 0.0119), mean ratio 1.0001 (1.0011), 512 paths a
  // pixel each side; with the rotation transposed the tilted case is 0.62 off.
  EXPECT_LT(rel, 0.03);
  EXPECT_NEAR(ratio, 1.0, 0.01);
  // With no local lights, beauty is the environment alone.
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) ASSERT_FLOAT_EQ(frame.at(x, y, 0), frame.at(x, y, env)) << x << "," << y;
}
INSTANTIATE_TEST_SUITE_P(Rotations, EnvPrtSky, ::testing::Values("0", R"({"axis": [1, 0, 0.3], "angle": 50})"));

// Rotation in SH space equals projecting the rotated map; a swapped map needs no precompute and
// the environment part is linear in the map.
TEST(EnvPrt, RotationInShSpaceAndMapSwaps) {
  test::TempDir dir;
  const Eigen::Vector3d sun = Eigen::Vector3d(0.5, 0.6, 0.3).normalized();
  const Image disc = sh::disc_environment(128, 64, sun, 0.5, Vec3(4, 3.5, 3), Vec3(0.1f));
  EnvCase c = make_case(dir, disc, 4, 64);
  const size_t pixels = size_t(kW) * kH;
  const float r = 1.1f;
  EnvLighting base(disc, 4);
  EnvLook look;
  look.rotation = sh::environment_rotation(r);  // (the scene file's "rotation": r, about +Y)
  std::vector<float> rotated, reprojected;
  env_radiance(c.t.env, pixels, base.coefficients(look), rotated);
  // The map as the scene would hold it at rotation r (texel directions turned by r about +Y).
  const Eigen::Vector3d sun_r = sh::environment_rotation(r) * sun;
  const Image disc_r = sh::disc_environment(128, 64, sun_r, 0.5, Vec3(4, 3.5, 3), Vec3(0.1f));
  env_radiance(c.t.env, pixels, EnvLighting(disc_r, 4).coefficients({}), reprojected);
  double num = 0, den = 0;
  for (size_t i = 0; i < rotated.size(); ++i)
    num += double(rotated[i] - reprojected[i]) * (rotated[i] - reprojected[i]), den += double(reprojected[i]) * reprojected[i];
  // Measured: 2.6e-4 (the disc's edge texels project a little differently once turned).
  EXPECT_LT(std::sqrt(num / den), 1e-3) << "rotation in SH space against the re-projected map";
  EXPECT_GT(den, 0);
  // Linearity and swaps: env(a + b) = env(a) + env(b), through the engine's map swap.
  const Image sky = sh::sky_gradient_environment(128, 64, Vec3(0.2f), Vec3(0.5f, 0.7f, 1.0f));
  Image sum = sky;
  for (size_t i = 0; i < sum.data.size(); ++i) sum.data[i] += disc.data[i];
  FrameEngine engine(c.scene, c.t, false, {});
  FrameSettings fs;
  fs.env = EnvLook{};
  engine.set_environment_map(sky);
  const Image a = engine.render({}, fs);
  engine.set_environment_map(disc);
  const Image b = engine.render({}, fs);
  engine.set_environment_map(sum);
  const Image ab = engine.render({}, fs);
  const int e = a.channel("env.R");
  // (Where neither part is clamped: the disc's order-4 ringing goes below 0 at a few pixels,
  // RingingOfAHotTexelIsClampedAtZero.)
  size_t checked = 0;
  for (size_t p = 0; p < pixels; ++p)
    for (int k = 0; k < 3; ++k) {
      const size_t i = p * a.nc() + e + k;
      if (!(a.data[i] > 0 && b.data[i] > 0)) continue;
      ++checked;
      ASSERT_NEAR(ab.data[i], a.data[i] + b.data[i], 1e-4f * (1 + std::abs(ab.data[i])));
    }
  EXPECT_GT(checked, pixels * 3 * 9 / 10);
  // Tint, exposure and off.
  EnvLook tinted;
  tinted.tint = Vec3(1, 0.5f, 0.25f), tinted.exposure = 1;
  fs.env = tinted;
  const Image t2 = engine.render({}, fs);
  for (size_t p = 0; p < pixels; ++p) {
    EXPECT_NEAR(t2.data[p * a.nc() + e + 1], 2 * 0.5f * ab.data[p * a.nc() + e + 1], 1e-4f * (1 + ab.data[p * a.nc() + e + 1]));
  }
  EnvLook off;
  off.enabled = false;
  fs.env = off;
  const Image o = engine.render({}, fs);
  for (size_t p = 0; p < pixels; ++p) ASSERT_EQ(o.data[p * a.nc() + e], 0.0f);
}

// The irradiance preview (no transfer needed) of a Lambertian floor alone under a sky linear in y:
// the closed form albedo/π · E(+Y), E = π (top + bottom)/2 + (2π/3)(top − bottom)/2 (Ramamoorthi &
// Hanrahan's 9 terms are exact for it), and the PRT frame of the same (unshadowed) floor agrees.
TEST(EnvPrt, TheIrradiancePreviewOfAnOpenFloorIsTheClosedForm) {
  test::TempDir dir;
  const Vec3 bottom(0.1f, 0.1f, 0.1f), top(0.3f, 0.5f, 0.9f);
  write_exr(dir / "env.exr", sh::sky_gradient_environment(64, 32, bottom, top), "lin_rec709");
  const std::string file = test::open_env_scene(dir, "env.exr", 1.5f, "0", /*spheres=*/false);  // the floor alone
  Scene scene = load_scene(file, {kW, kH, 0});
  ASSERT_EQ(scene.triangles.size(), 2u);
  RayTracer rt(scene);
  PrecomputeSettings ps;
  ps.gather_count = 64, ps.paths = 8, ps.gather_paths = 4, ps.coeffs = 16, ps.view_spp = 4;
  EnvSettings es;
  es.order = 3, es.paths = 256;
  const Transfer t = precompute(rt, ps, 0, UINT32_MAX, false, nullptr, es);
  FrameEngine engine(scene, t, false, {});
  FrameSettings fs;
  fs.env_mode = EnvMode::Irradiance;
  const Image preview = engine.render({}, fs);
  fs.env_mode = EnvMode::Prt;
  const Image prt = engine.render({}, fs);
  const int e = preview.channel("env.R"), a = preview.channel("A");
  ASSERT_GE(e, 0);
  const float albedo[3] = {0.6f, 0.55f, 0.5f};
  double worst = 0, num = 0, den = 0;
  int floor_pixels = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (preview.at(x, y, a) < 1) continue;  // (pixels wholly on the floor)
      ++floor_pixels;
      for (int c = 0; c < 3; ++c) {
        const double E = kPi * (top[c] + bottom[c]) / 2 + (2 * kPi / 3) * (top[c] - bottom[c]) / 2;
        const double expect = 1.5 * albedo[c] / kPi * E;  // (the scene's intensity 1.5)
        worst = std::max(worst, std::abs(preview.at(x, y, e + c) - expect) / expect);
        num += std::pow(prt.at(x, y, e + c) - expect, 2), den += expect * expect;
      }
    }
  EXPECT_GT(floor_pixels, kW * kH / 4);
  // Measured: the preview 3.4e-3 at worst (the 64x32 map's texel-centre quadrature), PRT
  // relRMSE 0.0011 (its 256 paths a pixel).
  EXPECT_LT(worst, 5e-3) << "the preview against the closed form";
  EXPECT_LT(std::sqrt(num / den), 0.005) << "PRT against the closed form";
}

// The GPU path's environment (shaders/env_prt.comp) is the CPU path's, read back or left on the
// device for the window; beauty adds it alike.
TEST(EnvPrt, GpuFramesAreTheCpuFrames) {
  std::string why;
  if (!gpu::Context::available(&why)) GTEST_SKIP() << "no Vulkan device: " << why;
  test::TempDir dir;
  const Eigen::Vector3d sun = Eigen::Vector3d(-0.3, 0.8, 0.4).normalized();
  const Image disc = sh::disc_environment(64, 32, sun, 0.4, Vec3(3, 2.5, 2), Vec3(0.2f, 0.25f, 0.3f));
  EnvCase c = make_case(dir, disc, 4, 32, R"({"axis": [0, 1, 1], "angle": 30})");
  for (const gpu::Loads loads : {gpu::Loads::Storage, gpu::Loads::Texels}) {
  SCOPED_TRACE(loads == gpu::Loads::Storage ? "storage buffers" : "texel buffers");
  gpu::ContextOptions co;
  co.validation = true;
  co.loads = loads;
  gpu::Context ctx(co);
  FrameEngine g(c.scene, c.t, true, {}, &ctx), cpu(c.scene, c.t, false, {});
  ASSERT_TRUE(g.has_environment());
  FrameSettings fs;
  fs.relight.exposure = 0.5f;
  const Image a = g.render({}, fs), b = cpu.render({}, fs);
  ASSERT_EQ(a.channels, b.channels);
  const int e = a.channel("env.R");
  double worst = 0;
  for (size_t p = 0; p < size_t(kW) * kH; ++p)
    for (int k : {0, 1, 2, e, e + 1, e + 2}) {
      const double x = a.data[p * a.nc() + k], y = b.data[p * b.nc() + k];
      worst = std::max(worst, std::abs(x - y) / (1e-3 + std::abs(y)));
    }
  EXPECT_LT(worst, 1e-4) << "GPU against CPU (beauty and env), largest relative difference";
  // Left on the device: the same values in env_buffer().
  EnvLook turned;
  turned.rotation = sh::environment_rotation(0.7);
  fs.env = turned;
  g.render_on_device({}, fs);
  ASSERT_NE(g.env_buffer(), nullptr);
  cpu.render_on_device({}, fs);
  EXPECT_EQ(cpu.env_buffer(), nullptr);
  std::vector<float> on_device(size_t(kW) * kH * 4);
  g.env_buffer()->download(on_device.data(), on_device.size() * 4);
  const Image host = g.host_frame();
  for (size_t p = 0; p < size_t(kW) * kH; ++p)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(on_device[p * 4 + k], host.data[p * host.nc() + e + k]);
  for (const auto& m : ctx.validation_messages()) ADD_FAILURE() << "validation: " << m;
  }
}

// A truncated SH rings negative beside a small bright source (here one texel of 1e6 on a dim
// map): the frame's environment radiance is clamped at 0 (light is never negative), on the CPU
// path, through CPCA, and on the GPU, and is the unclamped sum wherever that is positive.
TEST(EnvPrt, RingingOfAHotTexelIsClampedAtZero) {
  test::TempDir dir;
  Image map(64, 32, {"R", "G", "B"});
  for (float& v : map.data) v = 0.01f;
  for (int c = 0; c < 3; ++c) map.at(40, 9, c) = 1e6f;
  EnvCase c = make_case(dir, map, 4, 16);
  const size_t pixels = size_t(kW) * kH;
  const sh::CoeffsRgb l = EnvLighting(map, 4).coefficients({});
  std::vector<float> out;
  env_radiance(c.t.env, pixels, l, out);
  // The unclamped sums, in env_radiance's order.
  const size_t stride = c.t.env.stride();
  size_t negative = 0;
  for (size_t p = c.t.env.pixel_begin; p < c.t.env.pixel_end; ++p) {
    const float* row = &c.t.env.coeffs[(p - c.t.env.pixel_begin) * stride];
    float acc[3] = {0, 0, 0};
    for (size_t k = 0; k < stride; k += 3)
      for (int ch = 0; ch < 3; ++ch) acc[ch] += row[k + ch] * static_cast<float>(l(int(k / 3), ch));
    for (int ch = 0; ch < 3; ++ch) {
      negative += acc[ch] < 0;
      ASSERT_EQ(out[p * 3 + ch], std::max(0.0f, acc[ch])) << "pixel " << p << " channel " << ch;
    }
  }
  EXPECT_GT(negative, 0u) << "the case must ring negative somewhere, or it tests nothing";
  // Through CPCA (its own sum) and the engine, on the CPU and, where there is one, the GPU.
  CpcaOptions co;
  co.clusters = 4, co.vectors = 4;
  std::vector<float> compressed;
  cpca_radiance(compress_cpca(c.t.env, co), pixels, l, compressed);
  for (float v : compressed) ASSERT_GE(v, 0.0f);
  std::string why;
  std::unique_ptr<gpu::Context> ctx;  // (before the engines: they go first)
  std::vector<std::unique_ptr<FrameEngine>> engines;
  engines.push_back(std::make_unique<FrameEngine>(c.scene, c.t, false, EngineOptions{}));
  if (gpu::Context::available(&why)) {
    ctx = std::make_unique<gpu::Context>();
    engines.push_back(std::make_unique<FrameEngine>(c.scene, c.t, true, EngineOptions{}, ctx.get()));
  }
  for (auto& engine : engines) {
    const Image f = engine->render({}, FrameSettings{});
    const int e = f.channel("env.R");
    for (size_t p = 0; p < pixels; ++p)
      for (int k : {0, 1, 2, e, e + 1, e + 2}) ASSERT_GE(f.data[p * f.nc() + k], 0.0f) << engine->where();
  }
}

// The environment section survives the file, and slices (their rows over F, M and the
// environment's pixels) merge to the whole precompute to the bit.
TEST(EnvPrt, TheTransferFileCarriesItAndSlicesMerge) {
  test::TempDir dir;
  const Image sky = sh::sky_gradient_environment(32, 16, Vec3(0.2f), Vec3(0.6f));
  EnvCase c = make_case(dir, sky, 2, 16);
  save_transfer(dir / "t.xfer", c.t);
  const Transfer back = load_transfer(dir / "t.xfer");
  EXPECT_EQ(back.env.order, 2);
  EXPECT_EQ(back.env.coeffs, c.t.env.coeffs);
  EXPECT_NE(describe_transfer(back).find("SH order 2"), std::string::npos) << describe_transfer(back);
  PrecomputeSettings ps = c.t.settings;
  EnvSettings es;
  es.order = 2, es.paths = 16;
  const uint32_t total = c.t.total_rows, cut = total - 500;  // the second slice: M's end and 500 pixels
  std::vector<Transfer> parts;
  parts.push_back(precompute(*c.rt, ps, 0, cut, false, nullptr, es));
  parts.push_back(precompute(*c.rt, ps, cut, total, false, nullptr, es));
  EXPECT_EQ(parts[1].env.pixel_begin, uint32_t(kW * kH - 500));
  const Transfer merged = merge_transfers(std::move(parts), {"a.xfer", "b.xfer"});
  EXPECT_EQ(merged.env.coeffs, c.t.env.coeffs);
  EXPECT_EQ(merged.env.pixel_end, uint32_t(kW * kH));
}

// A CPCA-compressed environment part (precompute --env-cpca) survives the file, and frames from
// it (CPU: from the clusters; GPU: decompressed at set-up) are the decompressed transfer's.
TEST(EnvPrt, ACpcaCompressedTransferRelightsAsItsDecompression) {
  test::TempDir dir;
  const Eigen::Vector3d sun = Eigen::Vector3d(0.4, 0.7, 0.2).normalized();
  EnvCase c = make_case(dir, sh::disc_environment(64, 32, sun, 0.3, Vec3(5), Vec3(0.2f)), 3, 32);
  CpcaOptions o;
  o.clusters = 8, o.vectors = 4;
  Transfer z = c.t;
  z.env_cpca = compress_cpca(z.env, o);
  z.env.coeffs.clear();
  save_transfer(dir / "z.xfer", z);
  const Transfer back = load_transfer(dir / "z.xfer");
  ASSERT_TRUE(back.env_cpca.present());
  EXPECT_TRUE(back.env.coeffs.empty());
  EXPECT_EQ(back.env_cpca.weights, z.env_cpca.weights);
  EXPECT_NE(describe_transfer(back).find("8 clusters x 4 vectors"), std::string::npos) << describe_transfer(back);
  Transfer plain = c.t;
  plain.env = decompress(back.env_cpca);
  const Image a = FrameEngine(c.scene, back, false, {}).render({}, {});
  const Image b = FrameEngine(c.scene, plain, false, {}).render({}, {});
  const int e = a.channel("env.R");
  ASSERT_GE(e, 0);
  for (size_t p = 0; p < size_t(kW) * kH; ++p)
    for (int k = 0; k < 3; ++k)
      ASSERT_NEAR(a.data[p * a.nc() + e + k], b.data[p * b.nc() + e + k], 1e-4f * (1 + std::abs(b.data[p * b.nc() + e + k])));
  // Not the uncompressed transfer's exactly (4 vectors of 27 dimensions), but near it.
  double num = 0, den = 0;
  const Image full = FrameEngine(c.scene, c.t, false, {}).render({}, {});
  for (size_t p = 0; p < size_t(kW) * kH; ++p)
    for (int k = 0; k < 3; ++k) {
      const double d = a.data[p * a.nc() + e + k] - full.data[p * full.nc() + e + k];
      num += d * d, den += double(full.data[p * full.nc() + e + k]) * full.data[p * full.nc() + e + k];
    }
  EXPECT_GT(num, 0);
  EXPECT_LT(std::sqrt(num / den), 0.2);
  std::string why;
  if (gpu::Context::available(&why)) {
    gpu::Context ctx;
    const Image g = FrameEngine(c.scene, back, true, {}, &ctx).render({}, {});
    for (size_t p = 0; p < size_t(kW) * kH; ++p)
      ASSERT_NEAR(g.data[p * g.nc() + e], b.data[p * b.nc() + e], 1e-4f * (1 + std::abs(b.data[p * b.nc() + e])));
  }
}

}  // namespace
}  // namespace relight
