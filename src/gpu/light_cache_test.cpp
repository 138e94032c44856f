// The GPU relighter's light cache and change detection (gpu/light_cache.h), without a device:
// what each frame of an edited light rig shades again, which slot holds each light, and when a
// frame needs only the composite.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "gpu/light_cache.h"

namespace relight::gpu {
namespace {

std::vector<Light> rig(int count) {
  std::vector<Light> lights(count);
  for (int i = 0; i < count; ++i) {
    lights[i].name = "l" + std::to_string(i);
    lights[i].position = Vec3(0.1f * i, 1, 0);
    lights[i].type = i % 2 ? Light::Type::Spot : Light::Type::Point;
  }
  return lights;
}

// The settings a frame of the relighter's defaults gives (GpuFrameOptions{}: 16 rect samples,
// shadows through rays, 1024^2 maps, surface lookups).
constexpr SlotSettings kSettings{4, SHADOW_RAYS, 1024, true};
constexpr FrameKey kKey{4, 1, 0, 1, 1024, 1};

// One frame as GpuRelighter::render_into drives the cache: nothing planned when only the
// composite runs.
struct Frame {
  LightCache::Start start;
  LightCache::Plan plan;
};
Frame frame(LightCache& cache, const std::vector<Light>& lights, const FrameKey& key = kKey,
            const SlotSettings& settings = kSettings) {
  const std::vector<GpuLight> gl = upload_lights(lights);
  Frame f;
  f.start = cache.begin_frame(gl, key);
  if (!f.start.unchanged && !gl.empty() && gl.size() <= kCacheSlots) f.plan = cache.assign(gl, settings);
  cache.end_frame();
  return f;
}

// The slots holding the lights of `lights` with these indices.
std::vector<uint32_t> slots_of(const Frame& f, const std::vector<Light>& lights, std::vector<uint32_t> indices) {
  const std::vector<GpuLight> gl = upload_lights(lights);
  std::vector<uint32_t> s;
  for (uint32_t i : indices)
    for (size_t k = 0; k < gl.size(); ++k)
      if (gl[k].index == i) s.push_back(f.plan.slot_of[k]);
  return s;
}

std::vector<uint32_t> sorted(std::vector<uint32_t> v) {
  std::sort(v.begin(), v.end());
  return v;
}

TEST(LightCache, UploadsLitLightsWithTheirPlaceInTheList) {
  std::vector<Light> lights = rig(4);
  lights[1].enabled = false;
  lights[2].intensity = 0;
  const std::vector<GpuLight> gl = upload_lights(lights);
  ASSERT_EQ(gl.size(), 2u);
  EXPECT_EQ(gl[0].index, 0u);
  EXPECT_EQ(gl[1].index, 3u);
  EXPECT_EQ(gl[1].type, LIGHT_SPOT);
  EXPECT_FALSE(lit_light(lights[1]));
  EXPECT_FALSE(lit_light(lights[2]));
  EXPECT_TRUE(lit_light(lights[3]));
}

TEST(LightCache, TheSameLightsTwiceRecomputeNothing) {
  LightCache cache;
  const std::vector<Light> lights = rig(3);
  Frame a = frame(cache, lights);
  EXPECT_FALSE(a.start.unchanged);
  EXPECT_EQ(a.plan.recompute.size(), 3u);
  EXPECT_TRUE(a.plan.total);
  // The same frame again: only the composite.
  Frame b = frame(cache, lights);
  EXPECT_TRUE(b.start.unchanged);
  EXPECT_TRUE(cache.composited_only());
  // And where a pass is planned anyway (a frame setting that does not shape the lights' terms,
  // such as multibounce), every light is still in its slot: nothing is shaded again.
  FrameKey single = kKey;
  single.multibounce = 0;
  Frame c = frame(cache, lights, single);
  EXPECT_FALSE(c.start.unchanged);
  EXPECT_TRUE(c.plan.recompute.empty());
  EXPECT_FALSE(c.plan.total);
  EXPECT_EQ(c.plan.slot_of, a.plan.slot_of);
}

TEST(LightCache, OneMovedLightIsTheOnlyOneRecomputed) {
  LightCache cache;
  std::vector<Light> lights = rig(3);
  Frame a = frame(cache, lights);
  lights[1].position.x += 0.05f;
  Frame b = frame(cache, lights);
  EXPECT_FALSE(b.start.unchanged);
  EXPECT_EQ(b.plan.recompute, slots_of(a, lights, {1}));
  EXPECT_FALSE(b.plan.total);
  EXPECT_EQ(b.plan.slot_of, a.plan.slot_of);
  // Its new place is cached: the same lights again recompute nothing.
  EXPECT_TRUE(frame(cache, lights).start.unchanged);
}

TEST(LightCache, RadianceAndExposureEdits) {
  LightCache cache;
  std::vector<Light> lights = rig(2);
  frame(cache, lights);
  // The frame's exposure (GpuFrameOptions::exposure) is no part of the key or of the lights: the
  // composite alone applies it.
  EXPECT_TRUE(frame(cache, lights).start.unchanged);
  // A light's intensity, colour or exposure scales its cached term: the sum of lights runs again,
  // no light is shaded again.
  lights[0].intensity *= 2;
  lights[1].exposure += 1;
  Frame b = frame(cache, lights);
  EXPECT_FALSE(b.start.unchanged);
  EXPECT_TRUE(b.plan.recompute.empty());
  // A light's shape (a spot's cone) is shaded again.
  lights[1].cone_angle *= 0.5f;
  Frame c = frame(cache, lights);
  EXPECT_EQ(c.plan.recompute.size(), 1u);
}

TEST(LightCache, FrameSettingsThatShapeTheTermsRecomputeEveryLight) {
  LightCache cache;
  const std::vector<Light> lights = rig(3);
  frame(cache, lights);
  SlotSettings no_shadows = kSettings;
  no_shadows.shadows = SHADOW_NONE;
  FrameKey key = kKey;
  key.shadows = 0;
  EXPECT_EQ(frame(cache, lights, key, no_shadows).plan.recompute.size(), 3u);
  SlotSettings rect = no_shadows;
  rect.rect_side = 5;
  key.rect_side = 5;
  EXPECT_EQ(frame(cache, lights, key, rect).plan.recompute.size(), 3u);
  SlotSettings lookups = rect;
  lookups.surface_lookups = false;
  key.surface_lookups = 0;
  EXPECT_EQ(frame(cache, lights, key, lookups).plan.recompute.size(), 3u);
  SlotSettings maps = lookups;
  maps.map_size = 512;
  key.map_size = 512;
  EXPECT_EQ(frame(cache, lights, key, maps).plan.recompute.size(), 3u);
  EXPECT_TRUE(frame(cache, lights, key, maps).start.unchanged);
}

// A progressive refine (SlotSettings::rect_step 2: 4 passes): a changed rect light shades pass
// 0 in the frame it changed; the same frame again (not "unchanged": the relighter shades the
// next pass) shades passes 1-3, one light a frame and only where no light changed (`blend`),
// never with the fused total, and the light stays cached. Delta lights ignore the step; a step
// change shades the rect lights again from pass 0.
TEST(LightCache, ProgressiveRefinePlansOneRectLightsPassAFrame) {
  LightCache cache;
  std::vector<Light> lights = rig(3);
  for (int i : {0, 2}) {
    lights[i].type = Light::Type::Rect;
    lights[i].rect_u = Vec3(0.2f, 0, 0), lights[i].rect_v = Vec3(0, 0, 0.2f);
  }
  SlotSettings refine = kSettings;
  refine.rect_step = 2;
  FrameKey key = kKey;
  key.rect_step = 2;
  // (as GpuRelighter: begin_frame calls the same lights again "unchanged", but while the last
  // frame left passes the relighter plans the next instead of compositing only)
  auto pass_frame = [&](const std::vector<Light>& l) {
    const std::vector<GpuLight> gl = upload_lights(l);
    cache.begin_frame(gl, key);
    const LightCache::Plan plan = cache.assign(gl, refine);
    cache.end_frame();
    return plan;
  };
  LightCache::Plan p = pass_frame(lights);
  EXPECT_EQ(p.recompute.size(), 3u);
  EXPECT_EQ(p.blend, kCacheSlots) << "first passes need no blend";
  EXPECT_TRUE(p.total);
  EXPECT_TRUE(p.refining);
  for (uint32_t s : p.recompute) EXPECT_EQ(p.pass[s], 0u);
  const std::vector<uint32_t> rect_slots = {p.slot_of[0], p.slot_of[2]};
  for (uint32_t s : rect_slots) EXPECT_TRUE(cache.slot(s).cached);
  // Passes 1-3 of the first rect light, then of the second: 6 frames, one light each. In a frame
  // where the point light moves (the third), it is shaded alone and the refine waits.
  for (int f = 0; f < 6; ++f) {
    SCOPED_TRACE("refine frame " + std::to_string(f));
    if (f == 2) {
      lights[1].position.y += 0.05f;
      p = pass_frame(lights);
      ASSERT_EQ(p.recompute.size(), 1u);
      EXPECT_EQ(p.recompute[0], p.slot_of[1]);
      EXPECT_EQ(p.blend, kCacheSlots);
      EXPECT_TRUE(p.refining);
    }
    p = pass_frame(lights);
    ASSERT_EQ(p.recompute.size(), 1u);
    const uint32_t s = rect_slots[f / 3];
    EXPECT_EQ(p.recompute[0], s);
    EXPECT_EQ(p.blend, s);
    EXPECT_EQ(p.pass[s], uint32_t(f % 3 + 1));
    EXPECT_FALSE(p.total) << "a blended pass: the sum pass adds the slots";
    EXPECT_EQ(p.refining, f < 5);
    EXPECT_TRUE(cache.slot(s).cached);
  }
  p = pass_frame(lights);
  EXPECT_TRUE(p.recompute.empty());
  EXPECT_FALSE(p.refining);
  // A lone rect light moving frame after frame (the fused total, which leaves lights that move
  // out of the cache) stays cached while it refines: the frame after it stops shades pass 1.
  LightCache lone_cache;
  std::vector<Light> lone = {lights[0]};
  for (int f = 0; f < 3; ++f) {
    lone[0].position.x += 0.05f;
    const std::vector<GpuLight> gl = upload_lights(lone);
    lone_cache.begin_frame(gl, key);
    const LightCache::Plan q = lone_cache.assign(gl, refine);
    lone_cache.end_frame();
    EXPECT_TRUE(q.total);
    EXPECT_TRUE(lone_cache.slot(q.slot_of[0]).cached) << "frame " << f;
  }
  {
    const std::vector<GpuLight> gl = upload_lights(lone);
    lone_cache.begin_frame(gl, key);
    const LightCache::Plan q = lone_cache.assign(gl, refine);
    lone_cache.end_frame();
    EXPECT_EQ(q.blend, q.slot_of[0]);
    EXPECT_EQ(q.pass[q.slot_of[0]], 1u);
  }
  // The point light moves: shaded alone, nothing to refine.
  lights[1].position.x += 0.1f;
  p = pass_frame(lights);
  ASSERT_EQ(p.recompute.size(), 1u);
  EXPECT_EQ(p.recompute[0], p.slot_of[1]);
  EXPECT_FALSE(p.refining);
  // Without the refine: the rect lights again (at once), the point light kept.
  const Frame at_once = frame(cache, lights, kKey, kSettings);
  EXPECT_EQ(sorted(at_once.plan.recompute), sorted(rect_slots));
  EXPECT_FALSE(at_once.plan.refining);
  EXPECT_EQ(at_once.plan.blend, kCacheSlots);
}

TEST(LightCache, SlotsAreKeyedByTheLightsPlaceInTheList) {
  LightCache cache;
  std::vector<Light> lights = rig(3);
  Frame a = frame(cache, lights);
  // Disabling light 0 moves neither of the others, and shades neither again.
  lights[0].enabled = false;
  Frame b = frame(cache, lights);
  EXPECT_TRUE(b.plan.recompute.empty());
  EXPECT_EQ(slots_of(b, lights, {1, 2}), slots_of(a, rig(3), {1, 2}));
  // Its slot kept its term: enabled again, it is not shaded again either.
  lights[0].enabled = true;
  Frame c = frame(cache, lights);
  EXPECT_TRUE(c.plan.recompute.empty());
  EXPECT_EQ(c.plan.slot_of, a.plan.slot_of);
}

TEST(LightCache, NewLightsTakeFreeSlotsThenTheLeastRecentlyUsed) {
  LightCache cache;
  const std::vector<Light> all = rig(10);
  auto only = [&](std::vector<uint32_t> on) {
    std::vector<Light> l = all;
    for (size_t i = 0; i < l.size(); ++i) l[i].enabled = std::find(on.begin(), on.end(), i) != on.end();
    return l;
  };
  const std::vector<Light> l0123 = only({0, 1, 2, 3});
  Frame a = frame(cache, l0123);
  EXPECT_EQ(sorted(a.plan.slot_of), (std::vector<uint32_t>{0, 1, 2, 3}));
  // A new light takes a free slot: no light is evicted.
  const std::vector<Light> l01234 = only({0, 1, 2, 3, 4});
  Frame b = frame(cache, l01234);
  EXPECT_EQ(slots_of(b, l01234, {4}), std::vector<uint32_t>{4});
  EXPECT_EQ(b.plan.recompute, std::vector<uint32_t>{4});
  // Eight lights fill the slots.
  Frame c = frame(cache, only({0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(c.plan.recompute, (std::vector<uint32_t>{5, 6, 7}));
  // Light 0 off for a frame, then back with light 1 off: its slot kept its term.
  EXPECT_TRUE(frame(cache, only({1, 2, 3, 4, 5, 6, 7})).plan.recompute.empty());
  EXPECT_TRUE(frame(cache, only({0, 2, 3, 4, 5, 6, 7})).plan.recompute.empty());
  // Light 8 on, with 0 and 1 off: it takes the slot used least recently, 1's (0's was used a
  // frame later), though 0's comes first.
  const std::vector<Light> l8 = only({2, 3, 4, 5, 6, 7, 8});
  Frame f = frame(cache, l8);
  EXPECT_EQ(slots_of(f, l8, {8}), slots_of(a, l0123, {1}));
  EXPECT_EQ(f.plan.recompute, slots_of(a, l0123, {1}));
  // Light 0 back: still in its slot. Light 1 back: evicted, so shaded again, in the one slot no
  // light of the frame holds (0's, with light 0 off).
  EXPECT_TRUE(frame(cache, only({0, 2, 3, 4, 5, 6, 7, 8})).plan.recompute.empty());
  const std::vector<Light> l1 = only({1, 2, 3, 4, 5, 6, 7, 8});
  Frame h = frame(cache, l1);
  EXPECT_EQ(slots_of(h, l1, {1}), slots_of(a, l0123, {0}));
  EXPECT_EQ(h.plan.recompute, slots_of(a, l0123, {0}));
}

TEST(LightCache, LightsMovingEveryFrameAreLeftOutOfTheCache) {
  LightCache cache;
  std::vector<Light> lights = rig(2);
  frame(cache, lights);
  EXPECT_TRUE(frame(cache, lights).start.unchanged);  // a still frame
  // Both move after a still frame: cached.
  lights[0].position.x += 0.02f, lights[1].position.x -= 0.02f;
  Frame a = frame(cache, lights);
  EXPECT_TRUE(a.plan.total);
  for (uint32_t s : a.plan.recompute) EXPECT_TRUE(cache.slot(s).cached);
  // Both move again: the fused pass writes their total and caches neither.
  lights[0].position.y -= 0.02f, lights[1].position.y -= 0.02f;
  Frame b = frame(cache, lights);
  EXPECT_TRUE(b.plan.total);
  for (uint32_t s : b.plan.recompute) EXPECT_FALSE(cache.slot(s).cached);
  // Light 1's intensity alone: neither light's term is in its slot, so both are shaded again.
  lights[1].intensity *= 2;
  Frame c = frame(cache, lights);
  EXPECT_EQ(c.plan.recompute.size(), 2u);
  // Only light 1 moves: light 0 comes from the slot the frame before filled.
  lights[1].position.z -= 0.02f;
  Frame d = frame(cache, lights);
  EXPECT_EQ(d.plan.recompute, slots_of(d, lights, {1}));
  EXPECT_FALSE(d.plan.total);
}

TEST(LightCache, AFrameThatFailedPartWayIsTrustedInNothing) {
  LightCache cache;
  const std::vector<Light> lights = rig(3);
  const std::vector<GpuLight> gl = upload_lights(lights);
  frame(cache, lights);
  // A frame begun, planned and never ended (an exception while it was recorded or run).
  EXPECT_TRUE(cache.begin_frame(gl, kKey).unchanged);
  // The next: not the composite alone, every slot forgotten, every light shaded again.
  const LightCache::Start start = cache.begin_frame(gl, kKey);
  EXPECT_FALSE(start.unchanged);
  EXPECT_TRUE(start.reset);
  EXPECT_EQ(cache.assign(gl, kSettings).recompute.size(), 3u);
  cache.end_frame();
  EXPECT_FALSE(frame(cache, lights).start.reset);
}

}  // namespace
}  // namespace relight::gpu
