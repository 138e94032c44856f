// The frame engine: the device choice, and frames equal to the relighter's own, to the bit, on
// both paths (the GPU tests skip where there is no Vulkan device).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "core/error.h"
#include "engine/engine_test_util.h"
#include "engine/frame_engine.h"

namespace relight {
namespace {

TEST(ChooseDevice, NamesTheOptionAndTheFile) {
  try {
    choose_device("tpu", 1, "shot.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--device"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'tpu'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(choose_device("cpu", 1, "shot.json"));
  EXPECT_FALSE(choose_device("cpu", 100000, "shot.json"));
  const uint32_t over = gpu::GpuRelighter::kMaxLights + 1;
  EXPECT_FALSE(choose_device("auto", over, "shot.json"));  // (with a note)
  try {
    choose_device("gpu", over, "shot.json");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shot.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--device cpu"), std::string::npos) << e.what();
  }
  std::string why;
  EXPECT_EQ(choose_device("auto", 1, "shot.json"), gpu::Context::available(&why));
}

TEST(FrameEngine, CpuFramesAreTheCpuRelightersOwn) {
  test::CornellBox box(20, 16, 300, 16);
  EngineOptions eo;
  eo.rate = ShadingRate::Pixel;
  FrameEngine engine(box.scene, box.t, false, eo);
  EXPECT_FALSE(engine.on_gpu());
  EXPECT_EQ(engine.context(), nullptr);
  EXPECT_EQ(engine.gpu_relighter(), nullptr);
  EXPECT_EQ(engine.where(), "cpu");
  CpuRelighter cpu(box.rt, box.t);
  EXPECT_EQ(engine.view_points(), cpu.view_points(ShadingRate::Pixel));

  FrameSettings s;
  s.relight.exposure = 1.5f;
  s.relight.shading_rate = ShadingRate::Sample;  // (the engine's rate wins)
  RelightOptions ro = s.relight;
  ro.shading_rate = ShadingRate::Pixel;
  std::string stats;
  FrameTimings timings;
  EXPECT_EQ(engine.render(box.scene.lights, s, &stats, &timings).data, cpu.render(box.scene.lights, ro).data);
  EXPECT_NE(stats.find("direct at view samples"), std::string::npos) << stats;
  EXPECT_GT(timings.cpu.shadow_rays, 0u);

  // No shadows: every light's shadows off.
  s.shadows = false;
  std::vector<Light> unshadowed = box.scene.lights;
  for (Light& l : unshadowed) l.shadows = false;
  EXPECT_EQ(engine.render(box.scene.lights, s).data, cpu.render(unshadowed, ro).data);

  // More frames, a light moving: from the third on, each is written into a frame the engine gave
  // back (its buffers alternate); every one is the relighter's own to the bit, AOVs included.
  s.shadows = true;
  std::vector<Light> lights = box.scene.lights;
  for (int f = 0; f < 5; ++f) {
    lights[0].position = lights[0].position + Vec3(0.02f, 0, 0.01f);
    EXPECT_EQ(engine.render(lights, s).data, cpu.render(lights, ro).data) << "frame " << f;
  }
}

TEST(FrameEngine, GpuFramesAreTheGpuRelightersOwnOnASharedContext) {
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  test::CornellBox box(20, 16, 300, 16);
  EngineOptions eo;
  eo.technique = gpu::ShadowTechnique::Rays;
  FrameEngine engine(box.scene, box.t, true, eo, ctx.get());
  EXPECT_TRUE(engine.on_gpu());
  EXPECT_EQ(engine.context(), ctx.get());
  ASSERT_NE(engine.gpu_relighter(), nullptr);
  EXPECT_EQ(engine.where(), "gpu: " + ctx->name());

  gpu::GpuFrameOptions go;
  go.technique = gpu::ShadowTechnique::Rays;
  std::vector<Light> lights = box.scene.lights;
  std::string stats;
  EXPECT_EQ(engine.render(lights, {}, &stats).data, gpu::GpuRelighter(*ctx, box.scene, box.t).render(lights, go).data);
  EXPECT_NE(stats.find("upload once"), std::string::npos) << stats;
  EXPECT_EQ(engine.gpu_relighter()->lights_recomputed(), 2u);
  // A moved light: re-shadowed alone, and the frame (its static AOVs kept from the first) equals
  // a fresh relighter's whole frame.
  lights[1].position.x += 0.05f;
  FrameTimings timings;
  const Image& moved = engine.render(lights, {}, nullptr, &timings);
  EXPECT_EQ(engine.gpu_relighter()->lights_recomputed(), 1u);
  EXPECT_FALSE(timings.gpu.empty());
  EXPECT_EQ(moved.data, gpu::GpuRelighter(*ctx, box.scene, box.t).render(lights, go).data);
  // An exposure edit: only the composite.
  FrameSettings brighter;
  brighter.relight.exposure = 1;
  stats.clear();
  engine.render(lights, brighter, &stats);
  EXPECT_TRUE(engine.gpu_relighter()->composited_only());
  EXPECT_NE(stats.find("only the composite ran"), std::string::npos) << stats;
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

// Frames left on the device (the window displays them there): the host frame read back later is
// the frame render() makes, to the bit, the first one with its static AOVs too; the CPU path
// renders on the host either way.
TEST(FrameEngine, FramesLeftOnTheDeviceReadBackAsRenderMakesThem) {
  auto ctx = test::validated_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  test::CornellBox box(20, 16, 300, 16);
  EngineOptions eo;
  eo.technique = gpu::ShadowTechnique::Rays;
  FrameEngine on_device(box.scene, box.t, true, eo, ctx.get()), on_host(box.scene, box.t, true, eo, ctx.get());
  std::vector<Light> lights = box.scene.lights;
  for (int f = 0; f < 3; ++f) {
    on_device.render_on_device(lights, {});
    const gpu::Buffer& composite = on_device.gpu_relighter()->composite();
    EXPECT_GE(composite.size(), on_device.gpu_relighter()->pixels() * 32);
    const Image& host = on_host.render(lights, {});
    EXPECT_EQ(on_device.host_frame().data, host.data) << "frame " << f;
    EXPECT_EQ(on_device.host_frame().channels, host.channels);
    lights[1].position.x += 0.05f;
  }
  FrameEngine cpu(box.scene, box.t, false, eo);
  cpu.render_on_device(lights, {});
  EXPECT_EQ(cpu.host_frame().data, FrameEngine(box.scene, box.t, false, eo).render(lights, {}).data);
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(FrameEngine, GpuFramesOnItsOwnContext) {
  std::string why;
  if (!gpu::Context::available(&why)) GTEST_SKIP() << "no Vulkan device";
  test::CornellBox box(20, 16, 300, 16);
  FrameEngine engine(box.scene, box.t, true, {});
  ASSERT_NE(engine.context(), nullptr);
  const Image& img = engine.render(box.scene.lights, {});
  EXPECT_EQ(img.width, 20);
  EXPECT_EQ(img.height, 16);
  for (float v : img.data) ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace relight
