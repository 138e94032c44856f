// The GPU transfer stage against the CPU reference path, under the validation layer: any
// validation message fails the test.
#include <gtest/gtest.h>

#include <cstring>
#include <functional>

#include "core/metrics.h"
#include "core/rng.h"

#include "gpu/bvh.h"
#include "gpu/display_gpu.h"
#include "gpu/relighter_gpu.h"
#include "gpu/shadow_maps.h"
#include "gpu/transfer_gpu.h"
#include "gpu/vulkan.h"
#include "transfer/precompute.h"
#include "transfer/relight_cpu.h"
#include "test_util.h"

namespace relight {
namespace {

std::unique_ptr<gpu::Context> make_context(gpu::Loads loads = gpu::Loads::Auto) {
  std::string why;
  if (!gpu::Context::available(&why)) return nullptr;
  gpu::ContextOptions o;
  o.validation = true;
  o.loads = loads;
  return std::make_unique<gpu::Context>(o);
}

// The shadow BVH's stackless order (bvh.h), walked on the host as direct.comp walks it: every
// node once when every box is hit, every triangle in exactly one leaf, a subtree's boxes inside
// its root's, and any-hit answers equal to testing every triangle.
bool ray_hits(const gpu::BvhTriangle& t, Vec3 org, Vec3 dir, float tmax) {
  const Vec3 v0(t.v0[0], t.v0[1], t.v0[2]), e1(t.e1[0], t.e1[1], t.e1[2]), e2(t.e2[0], t.e2[1], t.e2[2]);
  const Vec3 pv = cross(dir, e2);
  const float det = dot(e1, pv);
  if (det == 0) return false;
  const float inv = 1 / det;
  const Vec3 tv = org - v0;
  const float u = dot(tv, pv) * inv;
  if (u < 0 || u > 1) return false;
  const Vec3 qv = cross(tv, e1);
  const float v = dot(dir, qv) * inv;
  if (v < 0 || u + v > 1) return false;
  const float th = dot(e2, qv) * inv;
  return th > 0 && th < tmax;
}
bool box_hit(const gpu::BvhNode& n, Vec3 org, Vec3 dir, float tmax) {
  float a = 0, b = tmax;
  for (int k = 0; k < 3; ++k) {
    const float inv = 1 / dir[k], t0 = (n.lo[k] - org[k]) * inv, t1 = (n.hi[k] - org[k]) * inv;
    a = std::max(a, std::min(t0, t1)), b = std::min(b, std::max(t0, t1));
  }
  return a <= b;
}
TEST(ShadowBvh, WalksWithoutAStackInDepthFirstOrder) {
  Rng rng(7, 3);
  std::vector<Vec3> pos;
  std::vector<uint32_t> idx;
  for (uint32_t t = 0; t < 2000; ++t) {
    const Vec3 c(rng.uniform() * 10, rng.uniform() * 10, rng.uniform() * 10);
    for (int k = 0; k < 3; ++k) {
      pos.push_back(c + Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * 0.6f);
      idx.push_back(static_cast<uint32_t>(pos.size() - 1));
    }
  }
  const gpu::Bvh bvh = gpu::build_bvh(pos, idx);
  const uint32_t n = static_cast<uint32_t>(bvh.nodes.size());
  ASSERT_GT(n, 100u);
  std::vector<int> tri_seen(bvh.triangles.size(), 0);
  for (uint32_t id = 0; id < n; ++id) {
    const gpu::BvhNode& node = bvh.nodes[id];
    if (node.count > 0) {
      for (uint32_t i = node.index; i < node.index + node.count; ++i) tri_seen.at(i)++;
      continue;
    }
    ASSERT_GT(node.index, id + 2) << "an internal node's subtree holds both its children";
    ASSERT_LE(node.index, n);
    for (uint32_t d = id + 1; d < node.index; ++d)
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(node.lo[k], bvh.nodes[d].lo[k]);
        EXPECT_GE(node.hi[k], bvh.nodes[d].hi[k]);
      }
  }
  for (int c : tri_seen) ASSERT_EQ(c, 1);
  int hits = 0;
  for (int r = 0; r < 500; ++r) {
    const Vec3 org(rng.uniform() * 12 - 1, rng.uniform() * 12 - 1, rng.uniform() * 12 - 1);
    const Vec3 to(rng.uniform() * 12 - 1, rng.uniform() * 12 - 1, rng.uniform() * 12 - 1);
    const float tmax = length(to - org);
    const Vec3 dir = (to - org) / tmax;
    bool walked = false;
    for (uint32_t id = 0; id < n && !walked;) {
      const gpu::BvhNode& node = bvh.nodes[id];
      const bool hit = box_hit(node, org, dir, tmax);
      if (node.count == 0) {
        id = hit ? id + 1 : node.index;
        continue;
      }
      id += 1;
      for (uint32_t i = node.index; hit && i < node.index + node.count; ++i) walked = walked || ray_hits(bvh.triangles[i], org, dir, tmax);
    }
    bool brute = false;
    for (const gpu::BvhTriangle& t : bvh.triangles) brute = brute || ray_hits(t, org, dir, tmax);
    EXPECT_EQ(walked, brute) << "ray " << r;
    hits += brute;
  }
  EXPECT_GT(hits, 50);
  EXPECT_LT(hits, 450);
}

TEST(Vulkan, DeviceSelectionExplainsEveryDevice) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  int chosen = 0;
  for (const auto& d : ctx->devices()) {
    EXPECT_FALSE(d.reason.empty()) << d.name;
    chosen += d.chosen;
  }
  EXPECT_EQ(chosen, 1);
  EXPECT_FALSE(ctx->name().empty());
}

// The bench's two bandwidth probes (buffer copy; stream.comp through both load paths) give a
// rate, with no validation message.
TEST(Vulkan, BandwidthProbesMeasureARate) {
  for (gpu::Loads loads : {gpu::Loads::Storage, gpu::Loads::Texels}) {
    auto ctx = make_context(loads);
    if (!ctx) GTEST_SKIP() << "no Vulkan device";
    EXPECT_GT(gpu::measure_copy_bandwidth(*ctx, size_t(8) << 20, 2), 0.0);
    EXPECT_GT(gpu::measure_shader_read_bandwidth(*ctx, size_t(8) << 20, 2), 0.0);
    for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
  }
}

// Synchronization validation is on in tests: two writes to one buffer with no barrier between
// them are reported; declared as passes, Commands::pass() puts the barrier in.
TEST(Vulkan, PassesGetTheBarriersTheyNeed) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  gpu::Buffer b(*ctx, 4096, false);
  {
    gpu::Commands cmd(*ctx, 0);
    VkCommandBuffer cb = cmd.begin();
    vkCmdFillBuffer(cb, b.handle(), 0, VK_WHOLE_SIZE, 1);
    vkCmdFillBuffer(cb, b.handle(), 0, VK_WHOLE_SIZE, 2);
    cmd.submit_and_wait();
  }
  bool hazard = false;
  for (const auto& m : ctx->validation_messages()) hazard |= m.find("WRITE_AFTER_WRITE") != std::string::npos;
  EXPECT_TRUE(hazard) << "synchronization validation did not report a missing barrier";
  const size_t before = ctx->validation_messages().size();
  {
    gpu::Commands cmd(*ctx, 0);
    VkCommandBuffer cb = cmd.begin();
    cmd.pass({}, {&b});
    vkCmdFillBuffer(cb, b.handle(), 0, VK_WHOLE_SIZE, 1);
    cmd.pass({}, {&b});
    vkCmdFillBuffer(cb, b.handle(), 0, VK_WHOLE_SIZE, 2);
    cmd.submit_and_wait();
  }
  EXPECT_EQ(ctx->validation_messages().size(), before);
  for (size_t i = before; i < ctx->validation_messages().size(); ++i) ADD_FAILURE() << ctx->validation_messages()[i];
  uint32_t v = 0;
  b.download(&v, 4);
  EXPECT_EQ(v, 2u);
}

TEST(Vulkan, ErrorsNameTheCall) {
  try {
    RELIGHT_VK(VK_ERROR_DEVICE_LOST);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("VK_ERROR_DEVICE_LOST"), std::string::npos) << e.what();
  }
}

// `f_tiles`: let the texel path run F in pixel tiles (rows_tiles.comp); `scene`: its glossy
// materials give RGB rows (RGB tiles), the Cornell box's mostly scalar ones; `edit` changes the
// transfer before both paths use it; `kinds` (optional) gets the F tiles' kinds (scalar, RGB).
void compare_stage(bool multibounce, int coeffs, gpu::Loads loads = gpu::Loads::Auto, bool f_tiles = true,
                   const std::string& scene = "cornell_box.json", int width = 24, int height = 20,
                   const std::function<void(Transfer&)>& edit = {},
                   std::pair<uint32_t, uint32_t>* kinds = nullptr, gpu::FValues values = gpu::FValues::Half) {
  auto ctx = make_context(loads);
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  Scene s = load_scene(test::source_dir() + "/scenes/" + scene, {width, height, 0});
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 700;  // not a power of two
  ps.paths = 32;
  ps.gather_paths = 16;
  ps.coeffs = coeffs;
  ps.coeffs_m = coeffs;
  Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  if (edit) edit(t);
  CpuRelighter cpu(rt, t);
  uint64_t rays = 0;
  std::vector<Vec3> D = cpu.gather_direct(s.lights, {}, rays);
  std::vector<Vec3> want = cpu.indirect(multibounce ? cpu.multibounce(D) : D);
  gpu::GpuTransfer g(*ctx, t, f_tiles, values);
  if (values == gpu::FValues::Snorm8) {
    ASSERT_TRUE(g.f_tiles());
    EXPECT_EQ(g.f_values(), gpu::FValues::Snorm8);
    EXPECT_LT(g.f_stream_bytes(), gpu::GpuTransfer(*ctx, t, f_tiles).f_stream_bytes());
  }
  if (loads != gpu::Loads::Auto) {
    EXPECT_EQ(g.texel_loads(), loads == gpu::Loads::Texels);
  }
  if (!edit) {  // (an edited transfer may not fit tiles, nor have both kinds)
    EXPECT_EQ(g.f_tiles(), g.texel_loads() && f_tiles);
    const auto [scalar, rgb] = g.f_tile_kinds();
    if (g.f_tiles()) {
      EXPECT_GT(scene == "cornell_box.json" ? scalar : rgb, 0u);
    }
  }
  std::vector<std::pair<std::string, double>> timings;
  std::vector<Vec3> got = g.indirect(D, multibounce, &timings);
  ASSERT_EQ(got.size(), want.size());
  double num = 0, den = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    Vec3 w = vmax(want[i], Vec3(0));
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(got[i][c]));
      num += (got[i][c] - w[c]) * (got[i][c] - w[c]);
      den += w[c] * w[c];
    }
  }
  if (values == gpu::FValues::Snorm8) {
    // 8 bits a value, the row's largest at 127: a quantization error, bounded (measured here 0.53 %
    // on the Cornell box, 1.03 % on the glossy spheres; 1.2 % on the Cornell box at 640x480,
    // K = 128), and not zero.
    EXPECT_LT(std::sqrt(num / den), 0.03) << "GPU (snorm8 tiles) vs CPU relRMSE of the indirect";
    EXPECT_GT(std::sqrt(num / den), 1e-5);
  } else {
    EXPECT_LT(std::sqrt(num / den), 1e-5) << "GPU vs CPU relRMSE of the indirect";
  }
  EXPECT_FALSE(timings.empty());
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
  if (kinds) *kinds = g.f_tile_kinds();
}

TEST(GpuTransfer, MatchesCpuWithMultibounce) { compare_stage(true, 64); }
TEST(GpuTransfer, MatchesCpuSingleBounceAllCoefficients) { compare_stage(false, 0); }
// Both ways of reading the rows (storage buffers: GPUs; texel buffers: CPU devices), whatever
// the device here prefers.
TEST(GpuTransfer, MatchesCpuThroughStorageBuffers) { compare_stage(true, 64, gpu::Loads::Storage); }
TEST(GpuTransfer, MatchesCpuThroughTexelBuffers) { compare_stage(true, 64, gpu::Loads::Texels); }
// The texel path's F multiply in pixel tiles (scalar tiles on the Cornell box, RGB tiles on the
// glossy scene's RGB rows) and row by row.
TEST(GpuTransfer, MatchesCpuThroughTexelBuffersRowByRow) { compare_stage(true, 64, gpu::Loads::Texels, false); }
TEST(GpuTransfer, MatchesCpuThroughTexelBuffersInRgbTiles) {
  compare_stage(true, 64, gpu::Loads::Texels, true, "glossy_spheres.json");
}
// The tiles' values as snorm8 (bench --f-values), scalar and RGB tiles.
TEST(GpuTransfer, Snorm8TilesStayWithinTheirQuantizationError) {
  compare_stage(true, 64, gpu::Loads::Texels, true, "cornell_box.json", 24, 20, {}, nullptr, gpu::FValues::Snorm8);
  compare_stage(true, 64, gpu::Loads::Texels, true, "glossy_spheres.json", 24, 20, {}, nullptr, gpu::FValues::Snorm8);
}
// Tiles cut by the image's right and bottom edges (neither side a multiple of the tile's).
TEST(GpuTransfer, MatchesCpuInTilesCutByTheImageEdges) {
  const auto [tw, th] = gpu::GpuTransfer::f_tile_size();
  ASSERT_GT(th, 1) << "a tile one pixel high cannot be cut by the bottom edge";
  compare_stage(true, 64, gpu::Loads::Texels, true, "cornell_box.json", 8 * tw + 1, 5 * th - 1);
  compare_stage(true, 64, gpu::Loads::Texels, true, "glossy_spheres.json", 7 * tw + 1, 4 * th + 1);
}
// Rows the precompute does not make but a transfer may hold: pixels with up to three rows (so
// a block's pixels have more rows than a tile has slots and it is split), scalar and RGB rows
// mixed in one pixel, and rows that use an index twice (each use its own entry).
TEST(GpuTransfer, MatchesCpuWithManyRowsAPixelAndRepeatedIndices) {
  size_t extra = 0, repeated = 0;
  std::pair<uint32_t, uint32_t> kinds;
  compare_stage(true, 64, gpu::Loads::Texels, true, "cornell_box.json", 24, 20, [&](Transfer& t) {
    RowSet F;
    for (size_t r = 0; r < t.F.rows(); ++r) {
      RowInfo ri = t.F.info[r];
      std::vector<uint32_t> w(t.F.words.begin() + t.F.wbegin[r], t.F.words.begin() + t.F.wbegin[r + 1]);
      const bool last = r + 1 == t.F.rows() || t.F.info[r + 1].target != ri.target;
      if (r % 3 == 0 && ri.channels == 1 && w.size() >= 2) {  // the first index again, another value
        w.push_back((w[0] & 0xffff0000u) | (w[1] & 0xffffu));
        ++repeated;
      }
      F.append(ri, w);
      if (!last) continue;
      // After a pixel's last row: one or two more, a scalar row and (every other pixel) an RGB
      // one, made from this row's indices with other values.
      for (int k = 0; k < 1 + int(ri.target % 2); ++k) {
        RowInfo x = ri;
        x.channels = k == 0 ? 1 : 3;
        x.multiplier = k == 0 ? Vec3(0.3f, 0.5f, 0.7f) : Vec3(0.25f);
        std::vector<uint32_t> xw;
        const uint64_t step = ri.channels == 1 ? 1 : 2;
        for (uint64_t i = t.F.wbegin[r]; i < t.F.wbegin[r + 1]; i += step) {
          const uint32_t index = t.F.words[i] & 0xffff0000u, v = t.F.words[i] & 0xffffu;
          xw.push_back(index | (v ^ 0x0400u));  // another exponent: half or double the value
          if (x.channels == 3) xw.push_back(v << 16 | (v ^ 0x0800u));
        }
        F.append(x, xw);
        ++extra;
      }
    }
    t.F = std::move(F);
  }, &kinds);
  const auto [scalar, rgb] = kinds;
  EXPECT_GT(extra, 0u);
  EXPECT_GT(repeated, 0u);
  // 12 x 5 blocks of 2 x 4, each of more than 8 rows: split.
  const auto [tw, th] = gpu::GpuTransfer::f_tile_size();
  EXPECT_GT(scalar + rgb, uint32_t(24 / tw * (20 / th)));
  EXPECT_GT(rgb, 0u);
}
// A pixel with more rows than a tile has slots: F stays rows (and still matches).
TEST(GpuTransfer, MatchesCpuWithMoreRowsAPixelThanATileHolds) {
  std::pair<uint32_t, uint32_t> kinds{1, 1};
  compare_stage(true, 64, gpu::Loads::Texels, true, "cornell_box.json", 24, 20, [&](Transfer& t) {
    RowSet F;
    bool done = false;
    for (size_t r = 0; r < t.F.rows(); ++r) {
      F.append(t.F, r);
      if (done || t.F.info[r].channels != 1) continue;
      for (int k = 0; k < 8; ++k) F.append(t.F, r);  // nine rows for this pixel
      done = true;
    }
    ASSERT_TRUE(done);
    t.F = std::move(F);
  }, &kinds);
  EXPECT_EQ(kinds, std::make_pair(0u, 0u));
}

// Full frames: GPU vs the CPU reference path on the same transfer file.
struct FrameCase {
  Scene scene;
  std::unique_ptr<RayTracer> rt;
  Transfer t;
};

FrameCase frame_case(const std::string& scene_file, int w, int h, float scale = 1) {
  FrameCase fc{test::scaled(load_scene(scene_file, {w, h, 0}), scale), nullptr, {}};
  fc.rt = std::make_unique<RayTracer>(fc.scene);
  PrecomputeSettings ps;
  ps.gather_count = 1000;
  ps.paths = 32;
  ps.gather_paths = 16;
  ps.coeffs = 64;
  fc.t = precompute(*fc.rt, ps, 0, UINT32_MAX, false);
  return fc;
}

double rel_rmse(const Image& a, const Image& b, int first_channel) {
  double num = 0, den = 0;
  for (size_t p = 0; p < static_cast<size_t>(a.width) * a.height; ++p)
    for (int c = first_channel; c < first_channel + 3; ++c) {
      double d = a.data[p * a.nc() + c] - b.data[p * b.nc() + c];
      num += d * d;
      den += double(b.data[p * b.nc() + c]) * b.data[p * b.nc() + c];
    }
  return std::sqrt(num / std::max(den, 1e-30));
}

// Fraction of pixels whose direct luminance differs by more than `tol` relatively, among those
// of either image brighter than 1/100 of b's mean: a near-black pixel (a shadowed floor's, or the
// dark side of a near-mirror whose 64 dense samples a map's bias lights one of differently from a
// ray: 0.0009 against 0.0010 on the glossy scene at 48x30) differs relatively by more than any
// tolerance while adding nothing to the frame (the frame's relRMSE is checked beside this).
double differing_pixels(const Image& a, const Image& b, double tol) {
  return luminance_over_fraction(a, b, {"direct.R", "direct.G", "direct.B"}, tol, 1e-2);
}

// `enable_all`: also switch on the scene's disabled lights (the glossy scene's sun: a
// directional light, so every light type is covered).
void compare_frames(const std::string& scene_file, int w, int h, gpu::ShadowTechnique technique,
                    bool enable_all = false, gpu::Loads loads = gpu::Loads::Auto,
                    const std::function<void(Scene&)>& edit = {}, ShadingRate rate = ShadingRate::Sample,
                    float scale = 1) {
  auto ctx = make_context(loads);
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  if (technique == gpu::ShadowTechnique::Maps && !ctx->raster()) GTEST_SKIP() << "no raster shadow maps: " << ctx->raster_note();
  FrameCase fc = frame_case(scene_file, w, h, scale);
  if (enable_all)
    for (Light& l : fc.scene.lights) l.enabled = true;
  if (edit) edit(fc.scene);
  CpuRelighter cpu(*fc.rt, fc.t);
  gpu::GpuRelighter gpu_relight(*ctx, fc.scene, fc.t, rate);
  EXPECT_EQ(gpu_relight.shading_rate(), rate);
  EXPECT_EQ(gpu_relight.view_points(), shading_points(fc.t.view, rate).size());
  RelightOptions ro;
  ro.shading_rate = rate;
  if (loads != gpu::Loads::Auto) {
    EXPECT_EQ(gpu_relight.texel_loads(), loads == gpu::Loads::Texels);
    EXPECT_EQ(gpu_relight.transfer().texel_loads(), loads == gpu::Loads::Texels);
  }
  gpu::GpuFrameOptions o;
  o.technique = technique;
  // Shadows off: the two paths compute the same sums.
  std::vector<Light> unshadowed = fc.scene.lights;
  for (Light& l : unshadowed) l.shadows = false;
  Image c0 = cpu.render(unshadowed, ro), g0 = gpu_relight.render(unshadowed, o);
  EXPECT_LT(rel_rmse(g0, c0, 0), 1e-3) << "beauty, shadows off";
  EXPECT_LT(rel_rmse(g0, c0, 7), 1e-3) << "indirect, shadows off";
  // Shadows on: the GPU's shadow maps or BVH shadow rays against Embree's rays.
  Image c1 = cpu.render(fc.scene.lights, ro), g1 = gpu_relight.render(fc.scene.lights, o);
  EXPECT_LE(differing_pixels(g1, c1, 0.05), 0.01) << "direct differs by > 5% on more than 1% of pixels";
  // The shadowed frame whole, not only its direct light: the gather samples' shadows feed the
  // indirect. Rays are the same rays as Embree's (measured <= 1e-5 beauty, 0 indirect on the
  // three scenes); maps differ at shadow edges within their bias (measured <= 0.0055 beauty,
  // <= 0.0039 indirect, either vector width).
  const bool maps = technique == gpu::ShadowTechnique::Maps;
  EXPECT_LT(rel_rmse(g1, c1, 0), maps ? 0.01 : 1e-4) << "beauty, shadows on";
  EXPECT_LT(rel_rmse(g1, c1, 7), maps ? 0.01 : 1e-4) << "indirect, shadows on";
  uint32_t enabled = 0;
  for (const Light& l : fc.scene.lights) enabled += l.enabled;
  if (enabled <= gpu::kLightCacheSlots) {
    // Cached lights are shaded by variants specialized to their type and shadows.
    EXPECT_GT(gpu_relight.direct_variants(), 0u);
  }
  if (technique == gpu::ShadowTechnique::Maps && enabled <= gpu::kLightCacheSlots) {
    uint32_t non_rect = 0;
    for (const Light& l : fc.scene.lights) non_rect += l.enabled && l.shadows && l.type != Light::Type::Rect;
    EXPECT_EQ(gpu_relight.lights_mapped(), non_rect) << "every point, spot and directional light through maps";
  } else {
    EXPECT_EQ(gpu_relight.lights_mapped(), 0u);
  }
  for (float v : g1.data) ASSERT_TRUE(std::isfinite(v));
  // AOVs are the same first-hit data.
  for (size_t p = 0; p < static_cast<size_t>(w) * h; ++p)
    for (int c : {3, 10, 11, 12, 13, 14, 15, 16})
      ASSERT_NEAR(g1.data[p * g1.nc() + c], c1.data[p * c1.nc() + c], 1e-6);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuRelighter, MatchesCpuOnTheCornellBox) {
  compare_frames(test::source_dir() + "/scenes/cornell_box.json", 40, 40, gpu::ShadowTechnique::Rays);
}

TEST(GpuRelighter, MatchesCpuOnTheGlossyScene) {
  compare_frames(test::source_dir() + "/scenes/glossy_spheres.json", 48, 30, gpu::ShadowTechnique::Rays);
}

TEST(GpuRelighter, MatchesCpuWithARectLightAndMovedLights) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays);
}

// Scenes far smaller and larger than a room (the moved-lights Cornell box, rect light included,
// at 5.6 nm and at 5600 km): rays and maps as at 1:1.
TEST(GpuRelighter, MatchesCpuAtAnySceneScale) {
  for (float k : {1e-8f, 1e7f})
    for (gpu::ShadowTechnique t : {gpu::ShadowTechnique::Rays, gpu::ShadowTechnique::Maps}) {
      SCOPED_TRACE("scale " + std::to_string(k));
      compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 24, 24, t, false, gpu::Loads::Auto, {},
                     ShadingRate::Sample, k);
    }
}

// The direct pass through storage buffers and through texel buffers (one of them is what
// the device here uses by default), every light type, rays and maps.
TEST(GpuRelighter, MatchesCpuThroughStorageBuffers) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Storage);
  compare_frames(test::source_dir() + "/scenes/glossy_spheres.json", 40, 24, gpu::ShadowTechnique::Maps, true,
                 gpu::Loads::Storage);
}

TEST(GpuRelighter, MatchesCpuThroughTexelBuffers) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Texels);
  compare_frames(test::source_dir() + "/scenes/glossy_spheres.json", 40, 24, gpu::ShadowTechnique::Maps, true,
                 gpu::Loads::Texels);
}

// Grows the scene's lights to `total`: moved, dimmer copies of its own lights (copy k casts
// shadows unless unshadowed(k)), then a sun, so every light type is present.
void add_light_copies(Scene& scene, size_t total, const std::function<bool(int)>& unshadowed) {
  const std::vector<Light> base = scene.lights;
  for (int k = 0; scene.lights.size() + 1 < total; ++k) {
    Light l = base[k % base.size()];
    l.position = l.position + Vec3(0.03f * (k % 3) - 0.03f, -0.02f * (k % 2), 0.02f * (k % 4));
    l.intensity *= 0.5f;
    l.shadows = !unshadowed(k);
    scene.lights.push_back(l);
  }
  Light sun;
  sun.type = Light::Type::Directional;
  sun.direction = normalize(Vec3(0.3f, -1, 0.4f));
  sun.intensity = 0.5f;
  scene.lights.push_back(sun);
}

// At the pixel shading rate (direct light once per pixel and surface) the two paths shade the
// same points with the same weights: rays and maps, every light type (the glossy scene's sun).
TEST(GpuRelighter, MatchesCpuAtThePixelShadingRate) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Auto, {}, ShadingRate::Pixel);
  compare_frames(test::source_dir() + "/scenes/glossy_spheres.json", 40, 24, gpu::ShadowTechnique::Maps, true,
                 gpu::Loads::Auto, {}, ShadingRate::Pixel);
  // The weight read through the other load path too, and by the general shader (more lights
  // than cache slots).
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Storage, {}, ShadingRate::Pixel);
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Auto, [](Scene& scene) { add_light_copies(scene, gpu::kLightCacheSlots + 2, [](int) { return false; }); },
                 ShadingRate::Pixel);
}

// More enabled lights than cache slots: every light every frame, through the general shader
// (light types and shadows read at run time), each light type once.
TEST(GpuRelighter, MatchesCpuWithMoreLightsThanCacheSlots) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Rays, false,
                 gpu::Loads::Auto, [](Scene& scene) {
                   add_light_copies(scene, gpu::kLightCacheSlots + 2, [](int k) { return k % 4 == 3; });
                   ASSERT_GT(scene.lights.size(), gpu::kLightCacheSlots);
                 });
}

// Exactly as many lights as cache slots, every light type, shadow maps (rays for the rect
// lights) and one light without shadows: all of them shaded by one fused pass, each light
// specialized in it (fused lights 0..7), against the CPU path.
TEST(GpuRelighter, MatchesCpuWithEveryCacheSlotInOneFusedPass) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Maps, false,
                 gpu::Loads::Auto, [](Scene& scene) {
                   add_light_copies(scene, gpu::kLightCacheSlots, [](int k) { return k == 2; });
                   ASSERT_EQ(scene.lights.size(), gpu::kLightCacheSlots);
                 });
}

// Raster shadow maps (cube maps for the point lights, a perspective map for the spots, an
// orthographic one for the sun) against Embree's shadow rays.
TEST(GpuRelighter, ShadowMapsMatchCpuOnTheCornellBox) {
  compare_frames(test::source_dir() + "/scenes/cornell_box.json", 48, 48, gpu::ShadowTechnique::Maps);
}

// A near-mirror floor (bench/scenes/mirror_floor.json): most of the floor's light is its specular
// chains' ends (shaded as view samples, added to the indirect by the composite), so the GPU's
// chains are held to the CPU's, with shadow rays and with maps.
TEST(GpuRelighter, SpecularChainsMatchCpu) {
  compare_frames(test::source_dir() + "/bench/scenes/mirror_floor.json", 48, 32, gpu::ShadowTechnique::Rays);
  compare_frames(test::source_dir() + "/bench/scenes/mirror_floor.json", 48, 32, gpu::ShadowTechnique::Maps);
}

TEST(GpuRelighter, ShadowMapsMatchCpuOnTheGlossySceneWithItsSun) {
  compare_frames(test::source_dir() + "/scenes/glossy_spheres.json", 48, 30, gpu::ShadowTechnique::Maps, true);
}

TEST(GpuRelighter, ShadowMapsMatchCpuWithARectLightAndMovedLights) {
  compare_frames(test::source_dir() + "/bench/scenes/cornell_moved.json", 32, 32, gpu::ShadowTechnique::Maps);
}

// Auto on CPU devices weighs a light's maps against its rays: the cases the constants were
// measured on (lavapipe, bench/README.md) come out as measured.
TEST(GpuRelighter, AutoShadowsWeighMapsAgainstRaysOnCpuDevices) {
  // Cornell box (30 triangles), a point light's cube of 1024^2 faces.
  EXPECT_TRUE(gpu::maps_pay_off_on_cpu(6, 1024, 30, 640 * 480 * 4 + 8192)) << "640x480: maps (measured 1.5x faster)";
  EXPECT_FALSE(gpu::maps_pay_off_on_cpu(6, 1024, 30, 48 * 48 * 4 + 1000)) << "48x48: rays";
  // Glossy spheres (~100k triangles) at 160x100: rays (measured 0.68 s against 0.75 s a frame for the maps).
  EXPECT_FALSE(gpu::maps_pay_off_on_cpu(6, 1024, 100000, 160 * 100 * 4 + 1000));
  // A sun's single 4096^2 orthographic view over a small scene at 1080p: the map.
  EXPECT_TRUE(gpu::maps_pay_off_on_cpu(1, 4096, 30, 1920 * 1080 * 4));
}

TEST(GpuRelighter, ShadowTechniqueNames) {
  EXPECT_EQ(gpu::parse_shadow_technique("maps"), gpu::ShadowTechnique::Maps);
  EXPECT_EQ(gpu::parse_shadow_technique("rays"), gpu::ShadowTechnique::Rays);
  EXPECT_EQ(gpu::parse_shadow_technique("auto"), gpu::ShadowTechnique::Auto);
  EXPECT_THROW(gpu::parse_shadow_technique("raster"), Error);
}

TEST(GpuRelighter, NoShadowAcneAtGrazingAngles) {
  // A plane lit by a directional light 88 degrees from its normal: every visible point is lit,
  // so shadowed and unshadowed direct light must agree everywhere, on both paths.
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  test::TempDir dir;
  std::string f = dir.write("plane.json", R"({ "camera": { "position": [0, 2, 3], "target": [0, 0, 0], "fov": 50 },
    "film": { "width": 32, "height": 32 },
    "materials": { "m": { "baseColor": [0.7, 0.7, 0.7], "specular": 0, "roughness": 1 } },
    "geometry": [ { "shape": "mesh", "material": "m",
      "positions": [[-40, 0, -40], [40, 0, -40], [40, 0, 40], [-40, 0, 40], [0.3, 0, 0.2], [0.1, 0, 0.7], [-0.6, 0, 0.1]],
      "indices": [0, 4, 1, 1, 4, 2, 2, 4, 5, 2, 5, 3, 3, 5, 6, 3, 6, 0, 0, 6, 4, 4, 6, 5] } ],
    "lights": [ { "type": "directional", "direction": [0.99939, -0.0348995, 0], "intensity": 30 },
                { "type": "spot", "position": [-3, 0.05, 0], "target": [0, 0, 0], "coneAngle": 60, "intensity": 5 } ] })");
  FrameCase fc = frame_case(f, 32, 32);
  CpuRelighter cpu(*fc.rt, fc.t);
  gpu::GpuRelighter gpu_relight(*ctx, fc.scene, fc.t);
  std::vector<Light> unshadowed = fc.scene.lights;
  for (Light& l : unshadowed) l.shadows = false;
  for (auto technique : {gpu::ShadowTechnique::Rays, gpu::ShadowTechnique::Maps}) {
    if (technique == gpu::ShadowTechnique::Maps && !ctx->raster()) continue;
    gpu::GpuFrameOptions o;
    o.technique = technique;
    Image gs = gpu_relight.render(fc.scene.lights, o), gu = gpu_relight.render(unshadowed, o);
    EXPECT_EQ(differing_pixels(gs, gu, 1e-4), 0.0)
        << "GPU shadow acne (" << (technique == gpu::ShadowTechnique::Maps ? "maps" : "rays") << ")";
  }
  if (ctx->raster()) {
    // The coarsest maps, whose texels span the pixels' samples: looked up once per surface, at
    // the centroid, with that texel size's offset.
    gpu::GpuFrameOptions o;
    o.technique = gpu::ShadowTechnique::Maps;
    o.map_size = kMinShadowMapSize;
    Image gs = gpu_relight.render(fc.scene.lights, o);
    EXPECT_GT(gpu_relight.lookup_surfaces(), 0u);
    EXPECT_EQ(differing_pixels(gs, gpu_relight.render(unshadowed, o), 1e-4), 0.0) << "GPU shadow acne (surfaces)";
  }
  Image cs = cpu.render(fc.scene.lights), cu = cpu.render(unshadowed);
  EXPECT_EQ(differing_pixels(cs, cu, 1e-4), 0.0) << "CPU shadow acne";
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// The Cornell box at w x h with its transfer, and a GPU relighter over it under a validation-
// layer context (ctx and g null where there is no Vulkan device: the caller skips): the set-up
// of the tests that edit lights frame by frame. fresh(): the same frame from a new relighter.
struct CornellRelighter {
  CornellRelighter(int w, int h)
      : ctx(make_context()), fc(frame_case(test::source_dir() + "/scenes/cornell_box.json", w, h)), lights(fc.scene.lights) {
    if (ctx) g = std::make_unique<gpu::GpuRelighter>(*ctx, fc.scene, fc.t);
  }
  Image fresh(const std::vector<Light>& l, const gpu::GpuFrameOptions& o = {}) const {
    return gpu::GpuRelighter(*ctx, fc.scene, fc.t).render(l, o);
  }
  std::unique_ptr<gpu::Context> ctx;
  FrameCase fc;  // (its ray tracer refers to its scene: built in place, never moved)
  std::unique_ptr<gpu::GpuRelighter> g;
  std::vector<Light> lights;  // the scene's, to edit
};

void expect_reshadowing_only_moved_lights(gpu::ShadowTechnique technique) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (technique == gpu::ShadowTechnique::Maps && !ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  const uint32_t per_light = technique == gpu::ShadowTechnique::Maps ? 1 : 0;  // maps re-rendered per moved light
  gpu::GpuFrameOptions o;
  o.technique = technique;
  Image a = g->render(lights, o);
  EXPECT_EQ(g->lights_recomputed(), 2u);
  EXPECT_EQ(g->lights_mapped(), 2 * per_light);
  Image b = g->render(lights, o);
  EXPECT_EQ(g->lights_recomputed(), 0u);
  EXPECT_EQ(g->lights_mapped(), 0u);
  EXPECT_EQ(a.data, b.data);
  lights[1].position.x += 0.05f;  // move one light
  Image c = g->render(lights, o);
  EXPECT_EQ(g->lights_recomputed(), 1u);
  EXPECT_EQ(g->lights_mapped(), per_light);
  // The cached result equals a from-scratch frame.
  EXPECT_EQ(box.fresh(lights, o).data, c.data);
  gpu::GpuFrameOptions no_shadows = o;
  no_shadows.shadows = false;
  g->render(lights, no_shadows);
  EXPECT_EQ(g->lights_recomputed(), 2u);  // a frame setting changed: everything
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuRelighter, UnchangedLightsAreNotReshadowed) { expect_reshadowing_only_moved_lights(gpu::ShadowTechnique::Rays); }

// A frame that changes every light, each of them also changed in the frame before, writes only
// their total (DIRECT_SPEC_UNCACHED): a light of them that then stays is shaded again, and every
// frame equals a from-scratch one to the bit.
void expect_moving_lights_uncached(gpu::ShadowTechnique technique) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (technique == gpu::ShadowTechnique::Maps && !ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  gpu::GpuFrameOptions o;
  o.technique = technique;
  auto frame = [&](uint32_t recomputed, const char* what) {
    const Image img = g->render(lights, o);
    EXPECT_EQ(g->lights_recomputed(), recomputed) << what;
    EXPECT_EQ(box.fresh(lights, o).data, img.data) << what;
  };
  frame(2, "first frame");
  frame(0, "the same lights: only the composite");
  // Both move after a still frame: cached as usual.
  lights[0].position.x += 0.02f, lights[1].position.x -= 0.02f;
  frame(2, "both moved after a still frame");
  lights[1].position.z += 0.02f;
  frame(1, "light 1 moved: light 0 from its cache");
  // Both move in two frames running: the second leaves them out of the cache.
  lights[0].position.x += 0.02f, lights[1].position.x -= 0.02f;
  frame(2, "both moved");
  lights[0].position.y -= 0.02f, lights[1].position.y -= 0.02f;
  frame(2, "both moved again");
  lights[1].intensity *= 2;  // nothing moves
  frame(2, "light 1's intensity: neither light was cached, both shaded again");
  lights[1].position.z -= 0.02f;
  frame(1, "light 1 moved: light 0 cached by the frame before");
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuRelighter, LightsMovingEveryFrameAreNotCached) { expect_moving_lights_uncached(gpu::ShadowTechnique::Rays); }
TEST(GpuRelighter, LightsMovingEveryFrameAreNotCachedWithShadowMaps) {
  expect_moving_lights_uncached(gpu::ShadowTechnique::Maps);
}

// share_surface_lookups: a light's maps are looked up once per surface where at least half of
// the multi-point surfaces it reaches lie within 4 texels of their centroid, the texel size as
// map_visibility computes it (cube faces: 2 x depth / size; an orthographic view: 2 x
// half-size / size).
TEST(ShadowMaps, SurfacesShareLookupsWhereTheMapsTexelsSpanThem) {
  using gpu::SurfaceSpread;
  gpu::SceneBounds b{Vec3(-10), Vec3(10), Vec3(-10), Vec3(10)};
  gpu::GpuLight point;
  std::memset(&point, 0, sizeof point);
  point.type = LIGHT_POINT;
  const gpu::ShadowPlan cube = gpu::plan_shadow_views(point, b, 1024, 4096);
  ASSERT_EQ(cube.faces, 6u);
  const float texel = 2.0f / 1024;  // at depth 1
  auto at = [](Vec3 p, Vec3 ng, float r) { return SurfaceSpread{p, ng, r}; };
  const Vec3 px(1, 0, 0), facing(-1, 0, 0);
  EXPECT_TRUE(gpu::share_surface_lookups(cube, point, {at(px, facing, 3 * texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(cube, point, {at(px, facing, 5 * texel)}));
  // Twice as far, texels twice as large; along another axis (its major one sets the depth).
  EXPECT_TRUE(gpu::share_surface_lookups(cube, point, {at(Vec3(0.5f, -2, 0.3f), Vec3(0, 1, 0), 7 * texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(cube, point, {at(Vec3(0.5f, -2, 0.3f), Vec3(0, 1, 0), 9 * texel)}));
  // Half of them within: shared; fewer: not.
  EXPECT_TRUE(gpu::share_surface_lookups(cube, point, {at(px, facing, texel), at(px, facing, 10 * texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(
      cube, point, {at(px, facing, texel), at(px, facing, 10 * texel), at(px, facing, 10 * texel)}));
  // Only the surfaces that sharing changes and the light reaches count: one point (radius 0),
  // facing away; none left: not shared.
  EXPECT_FALSE(gpu::share_surface_lookups(cube, point, {at(px, facing, 0)}));
  EXPECT_FALSE(gpu::share_surface_lookups(cube, point, {at(px, Vec3(1, 0, 0), texel)}));
  EXPECT_TRUE(gpu::share_surface_lookups(cube, point, {at(px, Vec3(1, 0, 0), 10 * texel), at(px, facing, texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(cube, point, {}));
  // A narrow spot: one perspective view; outside its cone a surface does not count.
  gpu::GpuLight spot = point;
  spot.type = LIGHT_SPOT;
  spot.direction[0] = 1;
  spot.cos_outer = std::cos(0.3f), spot.cos_inner = std::cos(0.2f);
  const gpu::ShadowPlan persp = gpu::plan_shadow_views(spot, b, 1024, 4096);
  ASSERT_EQ(persp.faces, 1u);
  ASSERT_EQ(persp.views[0].half_size, 0.0f);
  EXPECT_TRUE(gpu::share_surface_lookups(persp, spot, {at(px, facing, 0.5f * texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(persp, spot, {at(Vec3(-1, 0, 0), Vec3(1, 0, 0), 0.5f * texel)}));
  // A sun: one orthographic view, texels the same everywhere.
  gpu::GpuLight sun = point;
  sun.type = LIGHT_DIRECTIONAL;
  sun.direction[0] = 0, sun.direction[1] = -1;
  const gpu::ShadowPlan ortho = gpu::plan_shadow_views(sun, b, 1024, 4096);
  ASSERT_GT(ortho.views[0].half_size, 0.0f);
  const float sun_texel = 2 * ortho.views[0].half_size / static_cast<float>(ortho.size);
  EXPECT_TRUE(gpu::share_surface_lookups(ortho, sun, {at(Vec3(3, 0, 1), Vec3(0, 1, 0), 3.9f * sun_texel)}));
  EXPECT_FALSE(gpu::share_surface_lookups(ortho, sun, {at(Vec3(3, 0, 1), Vec3(0, 1, 0), 4.1f * sun_texel)}));
}

// A triangle with every shaded point on one side of its plane can shadow none of them from a
// light on that side: occluder_sides says which side (a room's floor and ceiling), and 0 where
// points lie on both sides, on the plane only, or the triangle is degenerate.
// Random geometry for the shadow-map culling tests (rng's draws in a fixed order, so each test
// sees the same cases from run to run). A triangle: a centre in [-2, 2]^3, corners within
// `extent` of it on every axis.
struct RandomTriangle {
  Vec3 centre, a, b, c;
};
RandomTriangle random_triangle(Rng& rng, float extent) {
  auto u = [&] { return rng.uniform() * 2 - 1; };
  const Vec3 centre(u() * 2, u() * 2, u() * 2);
  const Vec3 a = centre + Vec3(u(), u(), u()) * extent, b = centre + Vec3(u(), u(), u()) * extent,
             c = centre + Vec3(u(), u(), u()) * extent;
  return {centre, a, b, c};
}
// A uniformly distributed point of the triangle.
Vec3 random_point(Rng& rng, const RandomTriangle& t) {
  float x = rng.uniform(), y = rng.uniform();
  if (x + y > 1) x = 1 - x, y = 1 - y;
  return t.a + (t.b - t.a) * x + (t.c - t.a) * y;
}
// A single view at an eye in [-1, 1]^3, looking anywhere: orthographic (half_size in [0.2, 1.2])
// or perspective, its right and up (as stored: scaled by 1 / tan of the half field) those of a
// 90-degree cube face where `cube_face`, of a random field otherwise. Near and far planes 0.
struct RandomView {
  gpu::ShadowView v;
  Vec3 eye, fwd, right, up;  // right, up: as stored
};
RandomView random_view(Rng& rng, bool ortho, bool cube_face) {
  auto u = [&] { return rng.uniform() * 2 - 1; };
  RandomView r;
  std::memset(&r.v, 0, sizeof r.v);
  r.fwd = normalize(Vec3(u(), u(), u()) + Vec3(0, 0, 1e-3f));
  const Vec3 helper = std::fabs(r.fwd.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  const Vec3 right = normalize(cross(helper, r.fwd)), up = cross(r.fwd, right);
  const float scale = ortho || cube_face ? 1.0f : 1.0f / (0.2f + rng.uniform());  // 1 / tan(half field)
  r.eye = Vec3(u(), u(), u());
  r.right = right * scale, r.up = up * scale;
  auto put = [](float* dst, Vec3 x) { dst[0] = x.x, dst[1] = x.y, dst[2] = x.z; };
  put(r.v.eye, r.eye), put(r.v.forward, r.fwd), put(r.v.right, r.right), put(r.v.up, r.up);
  r.v.half_size = ortho ? 0.2f + rng.uniform() : 0.0f;
  return r;
}

// A cube map's faces a triangle may cover: every face whose frustum holds a point of the
// triangle is among them (so leaving the triangle out of the others' draws changes no depth),
// and a small triangle is drawn into little more than one face.
TEST(ShadowMaps, CubeFacesHoldEveryFaceATriangleReaches) {
  Rng rng(11, 5);
  auto u = [&] { return rng.uniform() * 2 - 1; };
  double faces_small = 0;
  int small = 0;
  for (int t = 0; t < 3000; ++t) {
    const Vec3 eye(u(), u(), u());
    const float size = t % 3 == 0 ? 4.0f : t % 3 == 1 ? 0.5f : 0.02f;  // spanning faces .. tiny
    const RandomTriangle tri = random_triangle(rng, size);
    const uint32_t mask = gpu::cube_faces(eye, tri.a, tri.b, tri.c);
    for (int s = 0; s < 400; ++s) {
      const Vec3 p = random_point(rng, tri) - eye;
      for (int axis = 0; axis < 3; ++axis)
        for (int f = 0; f < 2; ++f) {
          const float m = (f == 0 ? 1.0f : -1.0f) * p[axis];
          const bool reaches = m > 0 && m >= std::fabs(p[(axis + 1) % 3]) && m >= std::fabs(p[(axis + 2) % 3]);
          ASSERT_TRUE(!reaches || (mask >> (2 * axis + f) & 1u)) << "triangle " << t << " reaches face " << 2 * axis + f;
        }
    }
    if (size < 0.1f) faces_small += __builtin_popcount(mask), ++small;
  }
  EXPECT_LT(faces_small / small, 1.3);
}

// The same for a single view, perspective and orthographic: a triangle with a point in the view
// is kept, and some that have none are left out.
TEST(ShadowMaps, SingleViewsKeepEveryTriangleThatReachesThem) {
  Rng rng(13, 2);
  int culled = 0;
  for (int t = 0; t < 3000; ++t) {
    const bool ortho = t % 2 == 1;
    const RandomView rv = random_view(rng, ortho, false);
    const gpu::ShadowView& v = rv.v;
    const float size = t % 3 == 0 ? 4.0f : t % 3 == 1 ? 0.5f : 0.02f;
    const RandomTriangle tri = random_triangle(rng, size);
    const bool kept = gpu::view_may_cover(v, tri.a, tri.b, tri.c);
    culled += !kept;
    for (int s = 0; s < 400 && !kept; ++s) {
      const Vec3 q = random_point(rng, tri) - rv.eye;
      const float qx = dot(q, rv.right), qy = dot(q, rv.up), qz = dot(q, rv.fwd);
      const float w = ortho ? v.half_size : qz;
      ASSERT_FALSE(std::fabs(qx) <= w && std::fabs(qy) <= w && (ortho || qz >= 0)) << "triangle " << t;
    }
  }
  EXPECT_GT(culled, 300);
}

// triangle_texels bounds the texels a triangle's rasterization may write: every point of the
// triangle inside the view (in front of its near plane) falls in a texel of the rectangle, a
// triangle wholly outside the view or behind its eye gets none, and a small one a small one.
TEST(ShadowMaps, TriangleTexelsHoldEveryTexelATriangleCovers) {
  Rng rng(17, 3);
  const uint32_t size = 64;
  int empty = 0, whole = 0, small = 0;
  for (int t = 0; t < 3000; ++t) {
    const bool ortho = t % 3 == 2;
    RandomView rv = random_view(rng, ortho, t % 3 == 0);
    gpu::ShadowView& v = rv.v;
    const Vec3 &eye = rv.eye, &fwd = rv.fwd;
    v.near_plane = 1e-3f;
    v.far_plane = 10;
    const float extent = t % 4 == 0 ? 4.0f : t % 4 == 1 ? 0.5f : 0.02f;  // spanning the eye .. tiny
    const RandomTriangle tri = random_triangle(rng, extent);
    const gpu::TexelRect r = gpu::triangle_texels(v, size, tri.a, tri.b, tri.c);
    empty += r.empty();
    whole += r.x0 == 0 && r.y0 == 0 && r.x1 == int(size) - 1 && r.y1 == int(size) - 1;
    int lo[2] = {int(size), int(size)}, hi[2] = {-1, -1};
    for (int s = 0; s < 2000; ++s) {
      const Vec3 q = random_point(rng, tri) - eye;
      const float qx = dot(q, rv.right), qy = dot(q, rv.up), qz = dot(q, fwd);
      const float w = ortho ? v.half_size : qz;
      if (!(std::fabs(qx) < w && std::fabs(qy) < w && (ortho || qz >= v.near_plane))) continue;
      const int tx = std::min(int((qx / w * 0.5f + 0.5f) * size), int(size) - 1);
      const int ty = std::min(int((qy / w * 0.5f + 0.5f) * size), int(size) - 1);
      ASSERT_TRUE(tx >= r.x0 && tx <= r.x1 && ty >= r.y0 && ty <= r.y1)
          << "triangle " << t << ": texel " << tx << ", " << ty << " outside " << r.x0 << ".." << r.x1 << " x " << r.y0
          << ".." << r.y1;
      lo[0] = std::min(lo[0], tx), lo[1] = std::min(lo[1], ty), hi[0] = std::max(hi[0], tx), hi[1] = std::max(hi[1], ty);
    }
    // A tiny triangle in front of the eye: its covered texels and at most two more a side.
    if (extent < 0.1f && hi[0] >= 0 && (ortho || dot(tri.centre - eye, fwd) > 0.1f)) {
      ++small;
      EXPECT_LE(r.x1 - r.x0, hi[0] - lo[0] + 4) << "triangle " << t;
      EXPECT_LE(r.y1 - r.y0, hi[1] - lo[1] + 4) << "triangle " << t;
    }
  }
  EXPECT_GT(empty, 300);  // outside the view or behind the eye
  EXPECT_GT(small, 100);
  EXPECT_LT(whole, 500);
  // Behind a perspective eye entirely: nothing.
  gpu::ShadowView v;
  std::memset(&v, 0, sizeof v);
  v.forward[2] = 1, v.right[0] = 1, v.up[1] = 1, v.near_plane = 1e-3f, v.far_plane = 10;
  EXPECT_TRUE(gpu::triangle_texels(v, size, Vec3(0, 0, -1), Vec3(1, 0, -1), Vec3(0, 1, -2)).empty());
  // Straddling the eye's plane: only its part in front counts (here the right half of the view).
  const gpu::TexelRect half = gpu::triangle_texels(v, size, Vec3(0.01f, -5, 1), Vec3(0.01f, 5, 1), Vec3(1, 0, -1));
  EXPECT_GE(half.x0, int(size) / 2 - 2);
  EXPECT_EQ(half.x1, int(size) - 1);
}

TEST(ShadowMaps, OccluderSidesFindTrianglesThatShadowNoShadedPoint) {
  const std::vector<Vec3> positions = {
      {0, 0, 0}, {0, 0, 1}, {1, 0, 0},        // floor, normal +y (points above it)
      {0, 2, 0}, {1, 2, 0}, {0, 2, 1},        // ceiling, normal -y (points below it)
      {0, 0.5f, 0}, {1, 0.5f, 0}, {0, 0.5f, 1},  // a shelf halfway up: points on both sides
      {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};       // degenerate
  const std::vector<uint32_t> indices = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  std::vector<Vec3> shaded;
  for (int i = 0; i < 1000; ++i) shaded.push_back({0.001f * i, 2.0f * (i % 7) / 6, 0.3f});  // floor to ceiling
  const float tol = 1e-5f;
  EXPECT_EQ(gpu::occluder_sides(positions, indices, shaded, tol), (std::vector<int8_t>{1, 1, 0, 0}));
  // A point below the floor (beyond the tolerance) makes the floor a possible occluder.
  shaded.push_back({0.5f, -0.01f, 0.5f});
  EXPECT_EQ(gpu::occluder_sides(positions, indices, shaded, tol)[0], 0);
  // Only points on the floor's plane: 0 (nothing to gain, nothing assumed).
  EXPECT_EQ(gpu::occluder_sides(positions, indices, {{0.2f, 0, 0.2f}, {0.7f, 0, 0.1f}}, tol)[0], 0);
}

// In the Cornell box the walls, floor and ceiling have every shaded point on the lights' side:
// they are not drawn into the maps (the blocks are), and the shadows still hold the 1% / 5%
// criterion against the rays.
TEST(GpuRelighter, ShadowMapsLeaveOutTrianglesThatShadowNoShadedPoint) {
  CornellRelighter box(32, 32);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  const Image maps = g->render(lights, o);
  ASSERT_EQ(g->lights_mapped(), 2u);
  EXPECT_GT(g->shadow_triangles(), 0u);
  EXPECT_LE(g->shadow_triangles() + 2 * 8, 2 * fc.scene.triangles.size()) << "four walls a light at least";
  CpuRelighter cpu(*fc.rt, fc.t);
  EXPECT_LE(differing_pixels(maps, cpu.render(lights, {}), 0.05), 0.01);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// The issue-24 pattern at frame rate: relighters made and dropped between the frames of
// another on one device (each drop destroys its pipelines and shadow-map views) while the
// survivor keeps rendering its maps. lavapipe 22.3 frees destroyed pipelines on its queue
// thread after the fence signals, with the gallium context the caller's next vkCreate* uses:
// relight keeps them until the device goes (Context::destroy_pipeline), and every frame equals
// a from-scratch one. (Run at both vector widths by ctest.)
TEST(GpuRelighter, RelightersComeAndGoBetweenFrames) {
  CornellRelighter box(24, 24);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  const size_t retired = ctx->retired_pipelines();
  std::vector<Light> moved = lights;
  g->render(moved, o);
  for (int frame = 0; frame < 4; ++frame) {
    moved[0].position = moved[0].position + Vec3(0.02f, -0.01f, 0.015f);
    const Image fresh = box.fresh(moved, o);  // made, rendered and destroyed
    const Image img = g->render(moved, o);
    ASSERT_EQ(g->lights_mapped(), 1u) << "frame " << frame << ": only the moved light re-shadowed";
    ASSERT_EQ(img.data, fresh.data) << "frame " << frame;
  }
  if (ctx->cpu_device())
    EXPECT_GT(ctx->retired_pipelines(), retired) << "lavapipe: dropped pipelines kept until the device goes";
  else
    EXPECT_EQ(ctx->retired_pipelines(), 0u) << "a GPU destroys its pipelines at once";
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A light behind the Cornell box's back wall: the points are all on the wall's other side, so
// the wall is drawn into its maps, and it keeps the light out of the box, as the rays say.
TEST(GpuRelighter, AWallBetweenTheLightAndThePointsIsDrawn) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  Light l = lights[0];
  l.position = Vec3(0.278f, 0.27f, 0.65f);  // the back wall is at z = 0.559
  l.intensity = 1;
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  const Image maps = g->render({l}, o);
  ASSERT_EQ(g->lights_mapped(), 1u);
  CpuRelighter cpu(*fc.rt, fc.t);
  const Image rays = cpu.render({l}, {});
  double lit = 0;
  for (size_t p = 0; p < static_cast<size_t>(maps.width) * maps.height; ++p) lit += maps.data[p * maps.nc() + 4];
  EXPECT_EQ(lit, 0.0) << "light leaks through the back wall";
  EXPECT_LE(differing_pixels(maps, rays, 0.05), 0.01);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A moved light's maps are cleared only over the texels its triangles may write and those
// its last rendering drew, the rest kept: every frame of a point light jumping around the box
// equals a from-scratch one (nothing its earlier positions drew is left), and its shadows hold
// the 1% / 5% criterion against the rays.
TEST(GpuRelighter, ShadowMapsClearWhatEarlierFramesDrew) {
  CornellRelighter box(32, 32);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  Light l = lights[0];
  l.type = Light::Type::Point;
  l.intensity = 0.3f;
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  CpuRelighter cpu(*fc.rt, fc.t);
  double least = 1;
  // (The last, a small move: what it clears is little more than what it draws.)
  for (const Vec3& p : {Vec3(0.1f, 0.5f, 0.1f), Vec3(0.45f, 0.3f, 0.45f), Vec3(0.45f, 0.15f, 0.1f),
                        Vec3(0.278f, 0.54f, 0.28f), Vec3(0.281f, 0.54f, 0.28f)}) {
    l.position = p;
    const Image img = g->render({l}, o);
    ASSERT_EQ(g->lights_mapped(), 1u);
    least = std::min(least, g->shadow_texels_rendered());
    EXPECT_EQ(box.fresh({l}, o).data, img.data) << "light at " << p.x << ", " << p.y << ", " << p.z;
    EXPECT_LE(differing_pixels(img, cpu.render({l}, {}), 0.05), 0.01) << "light at " << p.x << ", " << p.y << ", " << p.z;
  }
  EXPECT_LT(least, 0.5) << "the maps were rendered whole";
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuRelighter, UnchangedLightsAreNotReshadowedWithShadowMaps) {
  expect_reshadowing_only_moved_lights(gpu::ShadowTechnique::Maps);
}

// The shadow-map size is a frame setting: a new size re-renders the maps of every mapped light,
// its frames equal a fresh relighter's at that size, and a size outside the range is an error.
TEST(GpuRelighter, TheShadowMapSizeIsAFrameSetting) {
  CornellRelighter box(48, 48);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  CpuRelighter cpu(*fc.rt, fc.t);
  const Image rays = cpu.render(fc.scene.lights, {});
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  EXPECT_EQ(o.map_size, kDefaultShadowMapSize);
  const Image big = g->render(fc.scene.lights, o);
  EXPECT_EQ(g->lights_mapped(), 2u);
  o.map_size = 512;
  const Image small = g->render(fc.scene.lights, o);
  EXPECT_FALSE(g->composited_only());
  EXPECT_EQ(g->lights_recomputed(), 2u);
  EXPECT_EQ(g->lights_mapped(), 2u);
  EXPECT_NE(small.data, big.data) << "the maps' resolution shows at shadow edges";
  EXPECT_LE(differing_pixels(small, rays, 0.05), 0.01) << "512^2 faces on the Cornell box";
  EXPECT_EQ(box.fresh(fc.scene.lights, o).data, small.data);
  g->render(fc.scene.lights, o);
  EXPECT_TRUE(g->composited_only());
  // 64^2 faces put more shadow edges off the rays'.
  o.map_size = kMinShadowMapSize;
  const Image coarse = g->render(fc.scene.lights, o);
  EXPECT_EQ(g->lights_mapped(), 2u);
  EXPECT_GT(differing_pixels(coarse, rays, 0.05), differing_pixels(small, rays, 0.05));
  o.map_size = kMinShadowMapSize - 1;
  EXPECT_THROW(g->render(fc.scene.lights, o), Error);
  o.map_size = kMaxShadowMapSize + 1;
  EXPECT_THROW(g->render(fc.scene.lights, o), Error);
  // A rejected frame changed nothing: the same frame again is the composite alone.
  o.map_size = kMinShadowMapSize;
  EXPECT_EQ(g->render(fc.scene.lights, o).data, coarse.data);
  EXPECT_TRUE(g->composited_only());
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// Shadow maps at the sample rate: a light whose map texels are coarse against a pixel's
// sub-samples on one triangle has its maps looked up once per such surface
// (share_surface_lookups); one whose texels are finer, at every sub-sample. Both hold the 1% / 5%
// criterion against the rays.
TEST(GpuRelighter, SurfacesShareMapLookupsWhereTexelsSpanThem) {
  CornellRelighter box(320, 240);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  if (!ctx->raster()) GTEST_SKIP() << "no raster shadow maps";
  const ShadingPoints sp = shading_points(fc.t.view, ShadingRate::Sample);
  ASSERT_LT(sp.surfaces(), sp.size());
  CpuRelighter cpu(*fc.rt, fc.t);
  const Image rays = cpu.render(lights, {});
  gpu::GpuFrameOptions o;
  o.technique = gpu::ShadowTechnique::Maps;
  const Image fine = g->render(lights, o);  // 1024^2 faces: texels far finer than these pixels
  EXPECT_EQ(g->lookup_surfaces(), 0u);
  o.map_size = 512;
  const Image shared = g->render(lights, o);
  EXPECT_EQ(g->lights_mapped(), 2u);
  EXPECT_EQ(g->lookup_surfaces(), sp.surfaces());
  EXPECT_LE(differing_pixels(shared, rays, 0.05), 0.01);
  EXPECT_EQ(box.fresh(lights, o).data, shared.data);
  {
    // The other way of reading the arrays (storage buffers or texel buffers): the same frame.
    const gpu::Loads other = ctx->texel_loads() ? gpu::Loads::Storage : gpu::Loads::Texels;
    auto ctx2 = make_context(other);
    gpu::GpuRelighter g2(*ctx2, fc.scene, fc.t);
    const Image shared2 = g2.render(lights, o);
    EXPECT_NE(g2.texel_loads(), g->texel_loads());
    EXPECT_EQ(g2.lookup_surfaces(), sp.surfaces());
    EXPECT_LT(rel_rmse(shared2, shared, 0), 1e-6) << "beauty, storage against texel buffers";
    for (const auto& m : ctx2->validation_messages()) ADD_FAILURE() << "validation: " << m;
  }
  o.surface_lookups = false;  // the same maps, looked up at every sub-sample
  const Image each = g->render(lights, o);
  EXPECT_EQ(g->lights_recomputed(), 2u) << "a frame setting: the cached lights are re-shaded";
  EXPECT_EQ(g->lookup_surfaces(), 0u);
  EXPECT_LE(differing_pixels(each, rays, 0.05), 0.01);
  EXPECT_NE(each.data, shared.data) << "shadow edges inside pixels";
  const double apart = rel_rmse(shared, each, 4);
  EXPECT_GT(apart, 0.0);
  EXPECT_LT(apart, 0.05) << "direct light, shared against per-sample lookups";
  std::printf("direct: per-sample vs rays %.4f (%.2f%% of pixels > 5%%), shared vs rays %.4f (%.2f%%), apart %.4f\n",
              rel_rmse(each, rays, 4), 100 * differing_pixels(each, rays, 0.05), rel_rmse(shared, rays, 4),
              100 * differing_pixels(shared, rays, 0.05), apart);
  // More than four fused lights (the second vec4 of a surface's visibility): seven, a sun among
  // them, every shadowed one through maps. (At 512^2, seven lights' shadow edges put this
  // frame at the criterion's edge either way: the shared lookups are held to the per-sample
  // ones instead.)
  {
    Scene more = fc.scene;
    add_light_copies(more, 7, [](int) { return false; });
    const Image seven_rays = cpu.render(more.lights, {});
    o.surface_lookups = true;
    const Image seven = g->render(more.lights, o);
    EXPECT_EQ(g->lights_mapped(), 7u);
    EXPECT_EQ(g->lookup_surfaces(), sp.surfaces());
    o.surface_lookups = false;
    const Image seven_each = g->render(more.lights, o);
    EXPECT_LT(rel_rmse(seven, seven_each, 4), 0.05) << "seven lights, shared against per-sample lookups";
    EXPECT_LE(differing_pixels(seven, seven_rays, 0.05), differing_pixels(seven_each, seven_rays, 0.05) + 0.005);
  }
  // Unshadowed lights are the same either way (their points are shaded as before).
  o.surface_lookups = true;
  o.shadows = false;
  const Image flat_shared = g->render(lights, o);
  o.surface_lookups = false;
  EXPECT_EQ(g->render(lights, o).data, flat_shared.data);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A frame whose lights all changed sums them in its fused direct pass; one where some were
// cached sums them in the sum pass, from the cache. Both add the lights in one order, each term
// as written: the frames are the same to the bit whichever lights were cached (four lights,
// where the order of the additions shows).
TEST(GpuRelighter, TheSumOfLightsDoesNotDependOnWhichWereCached) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  for (float dx : {-0.12f, 0.1f}) {
    Light l = lights[0];
    l.position.x += dx;
    l.intensity *= 0.7f - dx;
    lights.push_back(l);
  }
  auto summed_in_sum_pass = [](const std::vector<std::pair<std::string, double>>& timings) {
    return std::any_of(timings.begin(), timings.end(), [](const auto& t) { return t.first == "sum of lights"; });
  };
  std::vector<std::pair<std::string, double>> timings;
  const Image all = g->render(lights, {}, &timings);
  EXPECT_EQ(g->lights_recomputed(), 4u);
  EXPECT_FALSE(summed_in_sum_pass(timings)) << "every light changed: the fused pass sums them";
  for (size_t moved : {2u, 1u}) {
    lights[moved].position.z -= 0.03f;
    const Image some = g->render(lights, {}, &timings);
    EXPECT_EQ(g->lights_recomputed(), 1u);
    EXPECT_TRUE(summed_in_sum_pass(timings)) << "three lights cached";
    EXPECT_EQ(box.fresh(lights).data, some.data) << "light " << moved << " moved";
  }
  // An exposure edit after such a frame (the composite alone) equals a fresh frame at it.
  gpu::GpuFrameOptions brighter;
  brighter.exposure = 1.5f;
  const Image exposed = g->render(lights, brighter);
  EXPECT_TRUE(g->composited_only());
  EXPECT_EQ(box.fresh(lights, brighter).data, exposed.data);
  EXPECT_NE(all.data, g->render(lights, {}).data);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

void expect_near_images(const Image& a, const Image& b) {
  ASSERT_EQ(a.data.size(), b.data.size());
  for (size_t i = 0; i < a.data.size(); ++i) ASSERT_NEAR(a.data[i], b.data[i], 1e-6f + 1e-5f * std::fabs(b.data[i])) << i;
}

// Intensity, exposure and colour scale a light's cached unit-radiance contribution; toggling a
// light off and on again reuses its slot; both equal from-scratch frames.
TEST(GpuRelighter, IntensityAndToggleEditsCostNoShadowing) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  g->render(lights, {});
  EXPECT_EQ(g->lights_recomputed(), 2u);
  lights[0].intensity *= 0.3f;
  lights[1].exposure = 1.5f;
  lights[1].color = Vec3(0.2f, 0.9f, 0.4f);
  Image a = g->render(lights, {});
  EXPECT_EQ(g->lights_recomputed(), 0u);
  expect_near_images(a, box.fresh(lights));
  lights[0].enabled = false;
  g->render(lights, {});
  EXPECT_EQ(g->lights_recomputed(), 0u);  // light 1 keeps its slot
  lights[0].enabled = true;
  Image b = g->render(lights, {});
  EXPECT_EQ(g->lights_recomputed(), 0u);  // light 0's slot survived the frame it was off
  EXPECT_EQ(a.data, b.data);
  lights[0].intensity = 0;  // zero radiance: skipped like a disabled light
  Image z = g->render(lights, {});
  lights[0].enabled = false;
  expect_near_images(z, box.fresh(lights, {}));
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A frame with the last frame's lights and settings runs only the composite: an exposure edit
// scales every light channel exactly, and any other change (a light, a setting) recomputes.
TEST(GpuRelighter, AnExposureEditRunsOnlyTheComposite) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  gpu::GpuFrameOptions o;
  Image a = g->render(lights, o);
  EXPECT_FALSE(g->composited_only());
  o.exposure = 1;
  std::vector<std::pair<std::string, double>> timings;
  Image b = g->render(lights, o, &timings);
  EXPECT_TRUE(g->composited_only());
  EXPECT_EQ(g->lights_recomputed(), 0u);
  for (const auto& [stage, ms] : timings) EXPECT_TRUE(stage == "start" || stage == "composite") << stage;
  for (size_t p = 0; p < static_cast<size_t>(a.width) * a.height; ++p)
    for (int c : {0, 1, 2, 4, 5, 6, 7, 8, 9})
      ASSERT_EQ(b.data[p * b.nc() + c], 2 * a.data[p * a.nc() + c]) << "pixel " << p << " channel " << c;
  // The same frame again: composite only, the same image.
  EXPECT_EQ(g->render(lights, o).data, b.data);
  EXPECT_TRUE(g->composited_only());
  // Anything else recomputes: an intensity, a setting.
  lights[0].intensity *= 0.5f;
  Image c = g->render(lights, o);
  EXPECT_FALSE(g->composited_only());
  expect_near_images(c, box.fresh(lights, o));
  o.multibounce = false;
  Image d = g->render(lights, o);
  EXPECT_FALSE(g->composited_only());
  expect_near_images(d, box.fresh(lights, o));
  o.shadows = false;
  g->render(lights, o);
  EXPECT_FALSE(g->composited_only());
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// render_into reuses a frame's storage and rewrites every channel, the static AOVs included.
TEST(GpuRelighter, RenderIntoReusesAFrameAndRewritesEveryChannel) {
  CornellRelighter box(20, 20);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  Image frame = g->render(lights, {});
  std::fill(frame.data.begin(), frame.data.end(), -1.0f);
  const float* storage = frame.data.data();
  lights[0].intensity *= 0.5f;
  const Image expected = box.fresh(lights, {});
  g->render_into(frame, lights, {});
  EXPECT_EQ(frame.data.data(), storage) << "storage reused";
  EXPECT_EQ(frame.channels, render_channels());
  expect_near_images(frame, expected);
  Image empty;
  g->render_into(empty, lights, {});
  EXPECT_EQ(empty.data, frame.data);
  // static_aovs false: beauty, direct and indirect are written, the rest is left as it was; a
  // frame of another shape is filled whole anyway.
  const std::vector<std::string> dynamic = {"R", "G", "B", "direct.R", "direct.G", "direct.B",
                                            "indirect.R", "indirect.G", "indirect.B"};
  std::fill(frame.data.begin(), frame.data.end(), -1.0f);
  lights[0].intensity *= 0.5f;
  const Image expected2 = box.fresh(lights, {});
  g->render_into(frame, lights, {}, nullptr, /*static_aovs=*/false);
  const size_t pixels = static_cast<size_t>(frame.width) * frame.height;
  for (int c = 0; c < frame.nc(); ++c) {
    const bool written = std::find(dynamic.begin(), dynamic.end(), frame.channels[c]) != dynamic.end();
    size_t kept = 0;
    for (size_t p = 0; p < pixels; ++p) kept += frame.data[p * frame.nc() + c] == -1.0f;
    if (written)
      EXPECT_EQ(kept, 0u) << frame.channels[c] << " not written";
    else
      EXPECT_EQ(kept, pixels) << frame.channels[c] << " written";
  }
  Image fresh = expected2;
  for (int c = 0; c < frame.nc(); ++c)
    if (std::find(dynamic.begin(), dynamic.end(), frame.channels[c]) == dynamic.end())
      for (size_t p = 0; p < pixels; ++p) fresh.data[p * frame.nc() + c] = -1.0f;
  expect_near_images(frame, fresh);
  Image other;
  g->render_into(other, lights, {}, nullptr, /*static_aovs=*/false);
  expect_near_images(other, expected2);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

void check_display(const DisplayOptions& o) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  Display d(o);
  gpu::GpuDisplay g(*ctx, d);
  std::vector<float> cpu;
  Rng rng(9, 9);
  for (int i = 0; i < 3000; ++i) cpu.push_back(i < 30 ? i * 0.1f - 0.5f : std::exp2(rng.uniform() * 16 - 10));
  std::vector<float> gpu_rgb = cpu;
  d.apply(cpu);
  g.apply(gpu_rgb);
  double worst = 0;
  for (size_t i = 0; i < cpu.size(); ++i) worst = std::max(worst, double(std::fabs(cpu[i] - gpu_rgb[i])));
  EXPECT_LE(worst, 1e-3) << d.description();
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuDisplay, BuiltinConfigMatchesOcioCpu) {
  unsetenv("OCIO");
  check_display({});
}

TEST(GpuDisplay, StudioAcesViewMatchesOcioCpu) {
  const std::string studio = test::source_dir() + "/tests/data/ocio/studio.ocio";
  ASSERT_TRUE(std::filesystem::exists(studio)) << studio;
  DisplayOptions o;
  o.config = studio;
  o.display = "sRGB - Display";
  o.view = "ACES 1.0 - SDR Video";
  check_display(o);
}

// A shot's PNG previews go through one GpuDisplay, one image a frame: 40 images of changing
// sizes (more than a pipeline's pool of descriptor sets) each match OCIO on the CPU.
TEST(GpuDisplay, ManyImagesOfChangingSizes) {
  unsetenv("OCIO");
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  Display d(DisplayOptions{});
  gpu::GpuDisplay g(*ctx, d);
  Rng rng(4, 4);
  for (int frame = 0; frame < 40; ++frame) {
    const size_t pixels = 64 + 97 * static_cast<size_t>((frame * 7) % 13);  // grows and shrinks
    std::vector<float> cpu(3 * pixels);
    for (float& v : cpu) v = std::exp2(rng.uniform() * 12 - 8);
    std::vector<float> gpu_rgb = cpu;
    d.apply(cpu);
    ASSERT_NO_THROW(g.apply(gpu_rgb)) << "frame " << frame;
    double worst = 0;
    for (size_t i = 0; i < cpu.size(); ++i) worst = std::max(worst, double(std::fabs(cpu[i] - gpu_rgb[i])));
    ASSERT_LE(worst, 1e-3) << "frame " << frame;
  }
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// The pool's limit is relight's own, so a leak of sets fails on lavapipe (which does not
// enforce it) as it would on a driver that does; rebinding allocates nothing.
TEST(ComputePipeline, DescriptorSetsPastThePoolAreRefused) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  const std::vector<uint32_t> spv = gpu::compile_compute_glsl(
      "#version 450\nlayout(local_size_x = 1) in;\nlayout(std430, binding = 0) buffer B { float v[]; };\n"
      "void main() { v[0] = 1.0; }\n",
      "one store");
  gpu::ComputePipeline pipe(*ctx, spv.data(), spv.size(), 1, 0, "one store");
  gpu::Buffer a(*ctx, 16, true), b(*ctx, 16, true);
  VkDescriptorSet first = pipe.bind({&a});
  for (uint32_t i = 1; i < gpu::ComputePipeline::kMaxSets; ++i) pipe.bind({&a});
  for (int i = 0; i < 100; ++i) pipe.rebind(first, {i % 2 ? &a : &b});
  EXPECT_EQ(pipe.sets_allocated(), gpu::ComputePipeline::kMaxSets);
  try {
    pipe.bind({&a});
    ADD_FAILURE() << "a set past the pool was allocated";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("descriptor sets"), std::string::npos) << e.what();
  }
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuRelighter, DisabledAndZeroLightsGiveBlackFrames) {
  CornellRelighter box(16, 16);
  if (!box.ctx) GTEST_SKIP() << "no Vulkan device";
  auto& [ctx, fc, g, lights] = box;
  std::vector<Light> off = fc.scene.lights;
  for (Light& l : off) l.enabled = false;
  Image img = g->render(off, {});
  for (size_t p = 0; p < 16 * 16; ++p) {
    for (int c = 0; c < 10; ++c) {
      if (c == 3) continue;
      ASSERT_EQ(img.data[p * img.nc() + c], 0.0f);
    }
  }
}

}  // namespace
}  // namespace relight
