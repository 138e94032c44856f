// Quality levels (engine/levels.h): the coarse-grid indirect level on both devices against full
// quality, its parsing, and the GPU path's warmed shader variants (a drag's frames compile none).
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <memory>
#include <string>

#include "core/error.h"
#include "core/metrics.h"
#include "engine/engine_test_util.h"
#include "engine/levels.h"
#include "transfer/probes.h"

namespace relight {
namespace {

// Each spec is refused with an error naming the option (--level) and `key`.
void expect_refused(std::initializer_list<const char*> specs, const std::string& key) {
  for (const char* bad : specs) {
    try {
      parse_quality_level(bad, "--level");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--level"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(QualityLevel, ParsesTheGridKey) {
  const QualityLevel l = parse_quality_level("f=64,m=32,rate=pixel,grid=2", "--level");
  EXPECT_EQ(l.grid, 2);
  EXPECT_EQ(l.name(), "K=64/32, pixel rate, 2x2 indirect");
  EXPECT_EQ(parse_quality_level("grid=3", "--level").name(), "3x3 indirect");
  EXPECT_EQ(parse_quality_level("full", "--level").grid, 1);
  expect_refused({"grid=0", "grid=9", "grid=2,grid=2", "grid=x"}, "grid");
}

// The coarse-grid level relights close to full quality (the indirect smooth, edges kept), and
// the GPU path's frame at that level is the CPU path's.
TEST(LeveledEngine, CoarseGridIndirectIsCloseToFullQualityOnBothDevices) {
  // (At 64x48 a cell is 1/32 of the frame's width: the interpolation's error is larger than at
  // the session's sizes, 0.2 % in beauty at 640x480, bench --interactive.)
  test::CornellBox box(64, 48, 400, 512);
  EngineOptions eo;
  eo.rate = ShadingRate::Pixel;  // (so both devices shade the same points)
  QualityLevel coarse;
  coarse.grid = 2;
  EXPECT_TRUE(level_cuts(box.t, coarse, eo, &box.scene.lights));
  LeveledEngine cpu(box.scene, box.t, false, eo, nullptr, {coarse});
  ASSERT_EQ(cpu.levels(), 2u);
  EXPECT_EQ(cpu.level(1).name(), "2x2 indirect");
  const std::vector<std::string> beauty = {"R", "G", "B"}, indirect = {"indirect.R", "indirect.G", "indirect.B"},
                                 direct = {"direct.R", "direct.G", "direct.B"};
  const Image full = cpu.render(0, box.scene.lights, {});
  const Image cut = cpu.render(1, box.scene.lights, {});
  const ImageMetrics ind = compare_images(cut, full, indirect), all = compare_images(cut, full, beauty);
  EXPECT_EQ(compare_images(cut, full, direct).rel_rmse, 0);  // direct light is untouched
  EXPECT_GT(ind.rel_rmse, 0);                                  // (it is a different frame)
  EXPECT_LT(ind.rel_rmse, 0.15) << "indirect";  // (measured 0.104)
  EXPECT_NEAR(ind.mean_ratio, 1.0, 0.02);
  EXPECT_LT(all.rel_rmse, 0.05) << "beauty";  // (measured 0.036)

  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  eo.technique = gpu::ShadowTechnique::Rays;
  LeveledEngine gpu(box.scene, box.t, true, eo, ctx.get(), {coarse});
  const Image g = gpu.render(1, box.scene.lights, {});
  const ImageMetrics gi = compare_images(g, cut, indirect);
  EXPECT_LT(gi.rel_rmse, 2e-3) << "GPU coarse-grid indirect against the CPU path's";
  EXPECT_NEAR(gi.mean_ratio, 1.0, 1e-3);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A level that cuts F's rows relights with the truncation probes (transfer/probes.h) on both
// devices, the GPU's frame the CPU's, and nearer the full frame's mean than the cut alone.
TEST(LeveledEngine, CutLevelsDivideOutTheirBiasOnBothDevices) {
  test::CornellBox box(48, 40, 400, 512);
  Transfer all = box.t;  // (the box keeps 64 coefficients, its probe pixels' rows more)
  cut_with_probes(all, 64);  // (as load_checked_transfer does: level 0 corrected by the probes too)
  ASSERT_TRUE(all.f_probes);
  EngineOptions eo;
  eo.rate = ShadingRate::Pixel;
  eo.technique = gpu::ShadowTechnique::Rays;
  QualityLevel cut;
  cut.coeffs = 16;  // (measured: mean ratio 1.0038 with the probes, 0.9714 with the fold alone)
  LeveledEngine cpu(box.scene, all, false, eo, nullptr, {cut});
  const std::vector<std::string> ind = {"indirect.R", "indirect.G", "indirect.B"};
  const Image full = cpu.render(0, box.scene.lights, {});
  const Image c = cpu.render(1, box.scene.lights, {});
  Transfer plain = all;  // (the cut without probes: the fold alone)
  plain.F = all.F.truncated(cut.coeffs, all.prior_mean);
  plain.f_probes = nullptr;
  const ImageMetrics probed = compare_images(c, full, ind);
  const ImageMetrics fold = compare_images(FrameEngine(box.scene, plain, false, eo).render(box.scene.lights, {}), full, ind);
  EXPECT_LT(std::fabs(probed.mean_ratio - 1), std::fabs(fold.mean_ratio - 1));
  EXPECT_NEAR(probed.mean_ratio, 1.0, 0.01);
  EXPECT_LT(probed.rel_rmse, fold.rel_rmse);
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  LeveledEngine gpu(box.scene, all, true, eo, ctx.get(), {cut});
  const ImageMetrics gc = compare_images(gpu.render(1, box.scene.lights, {}), c, ind);
  EXPECT_LT(gc.rel_rmse, 1e-3) << "GPU (probes) against the CPU path";
  EXPECT_NEAR(gc.mean_ratio, 1.0, 1e-4);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A rect light for the Cornell box: a 0.2 x 0.2 panel under the ceiling, facing down.
Light test_rect_light() {
  Light l;
  l.name = "panel";
  l.type = Light::Type::Rect;
  l.position = Vec3(0.278f, 0.5f, 0.28f);
  l.direction = Vec3(0, -1, 0);
  l.rect_u = Vec3(0.2f, 0, 0), l.rect_v = Vec3(0, 0, 0.2f);
  l.intensity = 4;
  return l;
}

TEST(QualityLevel, ParsesTheRectKey) {
  const QualityLevel l = parse_quality_level("f=64,rate=pixel,rect=4", "--drag");
  EXPECT_EQ(l.rect_samples, 4);
  EXPECT_EQ(l.name(), "K=64/all, pixel rate, 4 rect samples");
  EXPECT_EQ(parse_quality_level("rect=1", "--level").name(), "1 rect samples");
  expect_refused({"rect=0", "rect=5", "rect=8192", "rect=4,rect=4", "rect=x"}, "rect");
}

// A level with fewer rect samples shades the rect lights as a full-quality frame asked for that
// many would, to the bit, and never more than the frame asks for; the other lights and the
// transfer are untouched. It cuts only where the scene has a rect light. The GPU path's level
// frame is the CPU path's.
TEST(LeveledEngine, RectSamplesLevelShadesRectLightsWithFewerSamples) {
  test::CornellBox box(40, 32, 300, 256);
  EngineOptions eo;
  eo.technique = gpu::ShadowTechnique::Rays;
  QualityLevel few;
  few.rect_samples = 4;
  EXPECT_FALSE(level_cuts(box.t, few, eo, &box.scene.lights)) << "no rect light: nothing to cut";
  EXPECT_TRUE(level_cuts(box.t, few, eo, nullptr)) << "lights not known: the cap counts";
  box.scene.lights.push_back(test_rect_light());
  EXPECT_TRUE(level_cuts(box.t, few, eo, &box.scene.lights));
  QualityLevel as_many;
  as_many.rect_samples = 16;  // (the default)
  EXPECT_FALSE(level_cuts(box.t, as_many, eo, &box.scene.lights));
  EXPECT_FALSE(level_cuts(box.t, as_many, eo, nullptr));
  const std::vector<Light>& lights = box.scene.lights;
  LeveledEngine cpu(box.scene, box.t, false, eo, nullptr, {few});
  ASSERT_EQ(cpu.levels(), 2u);
  FrameEngine full(box.scene, box.t, false, eo);
  const std::vector<std::string> all = {"R", "G", "B", "direct.R", "direct.G", "direct.B", "indirect.R", "indirect.G", "indirect.B"};
  FrameSettings four, one;
  four.relight.rect_samples = 4;
  one.relight.rect_samples = 1;
  const Image level = cpu.render(1, lights, {});
  EXPECT_EQ(compare_images(level, full.render(lights, four), all).max_abs, 0.0f) << "the level = 4 samples asked for";
  EXPECT_EQ(compare_images(cpu.render(1, lights, one), full.render(lights, one), all).max_abs, 0.0f)
      << "a frame that asks for fewer gets fewer";
  const ImageMetrics d = compare_images(level, cpu.render(0, lights, {}), {"direct.R", "direct.G", "direct.B"});
  EXPECT_GT(d.rel_rmse, 0) << "level 0 keeps 16 samples";
  EXPECT_NEAR(d.mean_ratio, 1.0, 0.02);
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  LeveledEngine gpu(box.scene, box.t, true, eo, ctx.get(), {few});
  const Image glevel = gpu.render(1, lights, {});
  const ImageMetrics g = compare_images(glevel, level, {"R", "G", "B"});
  EXPECT_LT(g.rel_rmse, 1e-3) << "GPU level against the CPU path's";
  // (and it is the capped frame: the GPU's level 0 is much further from it than the CPU's level)
  const ImageMetrics g0 = compare_images(glevel, gpu.render(0, lights, {}), {"direct.R", "direct.G", "direct.B"});
  EXPECT_GT(g0.rel_rmse, 10 * g.rel_rmse) << "the GPU level's rect light is not at 4 samples";
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// A progressive refine (rect_pass_samples 4 of the default 16): the rect light's strata come in
// over 4 frames of the same rig, each shading that light alone; the last frame is the one
// shaded at once to rounding, and the first is not. Moving another light keeps the rect light's
// passes (and holds the next for a frame); moving the rect light starts them over; a frame
// without the refine is the at-once frame to the bit. Two rect lights refine one after the
// other. Both paths; the GPU's refined frame is the CPU's.
TEST(FrameEngine, ProgressiveRefineAccumulatesRectSamplesIntoTheFullFrame) {
  test::CornellBox box(40, 32, 300, 256);
  box.scene.lights.push_back(test_rect_light());
  EngineOptions eo;
  eo.technique = gpu::ShadowTechnique::Rays;
  const std::vector<std::string> all = {"R", "G", "B", "direct.R", "direct.G", "direct.B", "indirect.R", "indirect.G", "indirect.B"},
                                 direct = {"direct.R", "direct.G", "direct.B"};
  FrameSettings at_once, progressive;
  progressive.relight.rect_pass_samples = 4;
  auto shaded = [](const FrameEngine& e, const FrameTimings& t) {
    return e.on_gpu() ? size_t(e.gpu_relighter()->lights_recomputed()) : t.cpu.lights_shaded;
  };
  auto check = [&](bool use_gpu, gpu::Context* ctx) {
    SCOPED_TRACE(use_gpu ? "GPU path" : "CPU path");
    std::vector<Light> lights = box.scene.lights;
    FrameEngine once(box.scene, box.t, use_gpu, eo, ctx), engine(box.scene, box.t, use_gpu, eo, ctx);
    const Image full = once.render(lights, at_once);
    EXPECT_FALSE(once.refining());
    Image first, last;
    int frames = 0;
    FrameTimings t;
    while (frames < 10) {
      last = engine.render(lights, progressive, nullptr, &t);
      if (frames == 0) first = last;
      if (frames > 0) {
        EXPECT_EQ(shaded(engine, t), 1u) << "a refine frame shades the rect light alone";
      }
      ++frames;
      if (!engine.refining()) break;
    }
    EXPECT_EQ(frames, 4) << "16 strata, 4 a frame";
    const double refined = compare_images(last, full, all).rel_rmse, one = compare_images(first, full, direct).rel_rmse;
    EXPECT_LT(refined, 1e-5) << "the refined frame against the frame shaded at once";
    EXPECT_GT(one, 1e-3) << "the first pass has 4 samples of 16";
    engine.render(lights, progressive, nullptr, &t);
    EXPECT_FALSE(engine.refining());
    EXPECT_EQ(shaded(engine, t), 0u) << "nothing left to refine";
    // Another light moves: the rect light keeps its passes.
    lights[0].position.x += 0.03f;
    engine.render(lights, progressive, nullptr, &t);
    EXPECT_FALSE(engine.refining());
    EXPECT_EQ(shaded(engine, t), 1u);
    EXPECT_LT(compare_images(engine.render(lights, progressive), once.render(lights, at_once), all).rel_rmse, 1e-5);
    // The rect light moves: its passes start over; another light moving on the way does not
    // restart them, it holds them a frame (a refine's pass comes in frames where nothing changed).
    lights.back().position.x += 0.02f;
    frames = 0;
    while (frames < 10) {
      if (frames == 1) lights[0].position.x -= 0.03f;
      engine.render(lights, progressive, nullptr, &t);
      if (frames == 1) {
        EXPECT_EQ(shaded(engine, t), 1u) << "the moved light alone";
      }
      ++frames;
      if (!engine.refining()) break;
    }
    EXPECT_EQ(frames, 5);
    EXPECT_LT(compare_images(engine.render(lights, progressive), once.render(lights, at_once), all).rel_rmse, 1e-5);
    EXPECT_EQ(compare_images(engine.render(lights, at_once), once.render(lights, at_once), all).max_abs, 0.0f)
        << "without the refine: the frame shaded at once, to the bit";
    EXPECT_FALSE(engine.refining());
    // Two rect lights changed: both shade their first pass in one frame, then one light's pass
    // a frame (3 + 3).
    Light second = test_rect_light();
    second.position.x -= 0.1f;
    lights.push_back(second);
    lights[lights.size() - 2].position.z += 0.02f;
    frames = 0;
    while (frames < 20) {
      last = engine.render(lights, progressive);
      ++frames;
      if (!engine.refining()) break;
    }
    EXPECT_EQ(frames, 7);
    EXPECT_LT(compare_images(last, once.render(lights, at_once), all).rel_rmse, 1e-5);
    return last;
  };
  const Image cpu = check(false, nullptr);
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  const Image gpu = check(true, ctx.get());
  EXPECT_LT(compare_images(gpu, cpu, {"R", "G", "B"}).rel_rmse, 1e-3) << "GPU refined frame against the CPU's";
  // A lone rect light: its later passes are fused without the total, a variant warm() compiles
  // too, so refining compiles nothing.
  FrameEngine lone(box.scene, box.t, true, eo, ctx.get());
  const std::vector<Light> only = {test_rect_light()};
  for (int i = 0; i < 100 && lone.warm(only, progressive, 1) > 0; ++i) {
  }
  EXPECT_EQ(lone.warm(only, progressive, 0), 0u);
  const size_t warmed = lone.gpu_relighter()->direct_variants();
  for (int i = 0; i < 10; ++i) {
    lone.render(only, progressive);
    if (!lone.refining()) break;
  }
  EXPECT_FALSE(lone.refining());
  EXPECT_EQ(lone.gpu_relighter()->direct_variants(), warmed) << "a refine pass compiled a variant";
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// After warm(), moving one light (any of them), or a level's first frame, compiles no variant.
TEST(FrameEngine, WarmedVariantsLeaveNothingToCompileWhenALightMoves) {
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  test::CornellBox box(24, 16, 400, 512);
  for (const ShadingRate rate : {ShadingRate::Sample, ShadingRate::Pixel}) {
    SCOPED_TRACE(rate == ShadingRate::Sample ? "sample rate" : "pixel rate");
    EngineOptions eo;
    eo.rate = rate;
    eo.technique = gpu::ShadowTechnique::Maps;
    FrameEngine engine(box.scene, box.t, true, eo, ctx.get());
    std::vector<Light> lights = box.scene.lights;
    ASSERT_GE(lights.size(), 2u);
    EXPECT_GT(engine.warm(lights, {}, 0), 0u);  // nothing compiled yet
    for (size_t budget = 1; engine.warm(lights, {}, 0) > 0; ++budget) {
      const size_t before = engine.warm(lights, {}, 0);
      EXPECT_EQ(engine.warm(lights, {}, 1), before - 1);  // one a call
      ASSERT_LT(budget, 100u);
    }
    const size_t warmed = engine.gpu_relighter()->direct_variants();
    engine.render(lights, {});  // every light changed: warmed too
    EXPECT_EQ(engine.gpu_relighter()->direct_variants(), warmed);
    for (size_t k = 0; k < lights.size(); ++k) {
      lights[k].position.x += 0.03f;
      engine.render(lights, {});
      EXPECT_EQ(engine.gpu_relighter()->lights_recomputed(), 1u);
      EXPECT_EQ(engine.gpu_relighter()->direct_variants(), warmed) << "moving light " << k << " compiled a variant";
    }
  }
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

}  // namespace
}  // namespace relight
