// The eight-wide direct light (transfer/direct_lanes.h) is the scalar loop's to the bit, terms
// and shadow rays: over random points around point, spot, directional and rect lights (in
// front, behind, at the light, a light 1e20 away or 1e-20 close; rect strata at once and in
// refine passes), every BRDF class (pure Lambert, dielectrics, rough and polished metals, a near
// mirror, mixed within one batch of eight) and batches of any length (the scalar tail); and a
// CPU frame with it is the frame without it to the bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/rng.h"
#include "scene/direct.h"
#include "scene/scene.h"
#include "transfer/direct_lanes.h"
#include "transfer/precompute.h"
#include "transfer/relight_cpu.h"
#include "test_util.h"

namespace relight {
namespace {

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

Vec3 unit(Rng& rng) {
  for (;;) {
    const Vec3 v(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    if (length2(v) > 1e-3f && length2(v) <= 1) return normalize(v);
  }
}

Brdf random_brdf(Rng& rng) {
  Brdf b;
  const Vec3 base(rng.uniform(), rng.uniform(), rng.uniform());
  const uint32_t kind = rng.next() % 5;
  const float roughness = kind == 4 ? 0.02f : rng.uniform();
  b.alpha = std::max(kMinAlpha, roughness * roughness);
  if (kind == 0) {  // pure Lambert
    b.diffuse = base;
  } else if (kind == 1 || kind == 4) {  // glTF's default dielectric (4: a near mirror)
    b.diffuse = base, b.f0 = Vec3(0.04f), b.f90 = 1, b.spec_d = 1;
  } else if (kind == 2) {  // a metal
    b.f0 = base, b.f90 = 1;
  } else {  // half metal
    b.diffuse = base * 0.5f, b.f0 = Vec3(0.02f) + base * 0.5f, b.f90 = 1, b.spec_d = 0.5f;
  }
  return b;
}

// The light sample of rect light strata: what direct_batch's scalar loop passes.
Vec2 sample_u(const ShadedLight& l, const LightLanes& how, const DirectPoint& q, uint32_t s) {
  if (l.type != LIGHT_RECT) return Vec2(0.5f, 0.5f);
  const uint32_t side = static_cast<uint32_t>(how.side);
  return light_stratum(q.id, how.light, rect_pass_stratum(s, side, static_cast<uint32_t>(how.step),
                                                         static_cast<uint32_t>(how.pass)), side);
}

TEST(DirectLanes, EveryLightTypeIsTheScalarTextToTheBit) {
  if (!direct_lanes_available()) GTEST_SKIP() << "this CPU lacks AVX2";
  // (A ray tracer for its offset's epsilon: the Cornell box's.)
  const Scene scene = load_scene(test::source_dir() + "/scenes/cornell_box.json", {8, 8, 0});
  const RayTracer rt(scene);
  Rng rng(7, 11);
  size_t lit_terms = 0, compared = 0, rect_lit = 0, fallbacks = 0;
  for (uint32_t type : {LIGHT_POINT, LIGHT_SPOT, LIGHT_DIRECTIONAL, LIGHT_RECT}) {
    for (int trial = 0; trial < 24; ++trial) {
      ShadedLight l;
      l.type = type;
      l.position = Vec3(rng.uniform(), 1 + rng.uniform(), rng.uniform());
      l.direction = unit(rng);
      if (type != LIGHT_DIRECTIONAL && trial % 3 == 0) l.direction = Vec3(0, -1, 0);
      l.scaled = Vec3(1 + 9 * rng.uniform(), 5 * rng.uniform(), trial == 5 ? 0.0f : rng.uniform());
      l.cos_outer = std::cos(0.2f + rng.uniform());
      l.cos_inner = trial % 4 == 0 ? l.cos_outer : std::cos(0.1f + 0.5f * rng.uniform());
      l.rect_u = Vec3(0.2f + rng.uniform(), 0, 0), l.rect_v = Vec3(0, 0, 0.1f + rng.uniform());
      if (trial == 7) l.position = Vec3(1e20f, 1e20f, 0);  // far: its squared distance overflows
      if (trial == 8) l.position = Vec3(1e15f, 1e15f, 0);  // far, and lit (radiance ~1e-30)
      if (trial == 10) l.position = Vec3(0, 0, 0);         // near points beyond kMaxRadiance (below)
      LightLanes how;
      how.light = static_cast<uint32_t>(trial);
      how.shadows = trial % 5 != 1;
      if (type == LIGHT_RECT) {  // 4x4 strata at once, in passes of 2x2, 3x3 at once, 1x1
        const int sides[4][2] = {{4, 1}, {4, 2}, {3, 1}, {1, 1}};
        how.side = sides[trial % 4][0], how.step = sides[trial % 4][1];
        how.pass = how.step > 1 ? trial % (how.step * how.step) : 0;
      }
      const size_t S = size_t(how.side / how.step) * (how.side / how.step);
      const size_t n = 1 + rng.next() % 203;  // (the tail: n % 8 of every size)
      std::vector<DirectPoint> pts(n);
      for (size_t k = 0; k < n; ++k) {
        DirectPoint& q = pts[k];
        q.p = Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * (trial == 9 ? 1e6f : 1.0f);
        if (k % 11 == 4) q.p = -q.p;                               // (the offset's |p| of both signs)
        if (k % 37 == 3) q.p = l.position;                         // at the light
        if (trial == 10 && k % 2 == 0) q.p = Vec3(0, k % 4 == 0 ? 1e-13f : 1e-11f, 0);  // 1/r^2 ~ 1e26, 1e22
        q.ns = unit(rng);
        q.ng = k % 5 == 0 ? unit(rng) : q.ns;                      // mismatched normals too
        q.wo = k % 7 == 0 ? -q.ns : normalize(q.ns + unit(rng) * 0.9f);  // some from behind
        q.brdf = trial % 6 == 0 || k % 3 != 0 ? random_brdf(rng) : Brdf{Vec3(0.5f), Vec3(0), 0, 0, 1};
        // Outside the callers' contract, where the half vector takes normalize()'s scaled path
        // (the lanes' fallback): a huge wo (|wo + wi|^2 overflows), and a grazing wo almost
        // opposite wi with alpha below kMinAlpha (it underflows).
        if (trial % 4 == 2 && k % 13 == 6) q.wo = Vec3(1e20f, 1, 0) + q.ns;
        if (trial % 4 == 3 && k % 13 == 6 && type != LIGHT_RECT) {
          Vec3 w;
          float dist;
          Vec3 li;
          if (sample_light(l, q.p, 0.5f, 0.5f, w, dist, li)) {
            q.ns = q.ng = normalize(Vec3(w.y, -w.x, 0) + w * 1e-4f);  // wi grazing, just above
            q.wo = -w + q.ns * 2e-4f;                                   // just above, opposite wi
            q.brdf.alpha = 0.0f;
          }
        }
      }
      // The same points as view samples in a shuffled order (point k is samples[index[k]]), ids
      // the view points' (view_point_id).
      std::vector<uint32_t> index(n);
      for (size_t k = 0; k < n; ++k) index[k] = static_cast<uint32_t>(k);
      for (size_t k = n; k > 1; --k) std::swap(index[k - 1], index[rng.next() % k]);
      std::vector<ViewSample> samples(n);
      for (size_t k = 0; k < n; ++k) {
        DirectPoint& q = pts[k];
        q.id = view_point_id(index[k]);
        ViewSample& v = samples[index[k]];
        v.p = q.p, v.ng = q.ng, v.ns = q.ns, v.wo = q.wo;
        v.diffuse = q.brdf.diffuse, v.f0 = q.brdf.f0, v.f90 = q.brdf.f90;
        v.spec_d = q.brdf.spec_d, v.alpha = q.brdf.alpha;
        v.prim = rng.next(), v.depth = rng.uniform();  // (read by neither)
      }
      // The scalar loop (relight_cpu.cpp's direct_batch), after 3 rays already in the array.
      std::vector<Vec3> term(n * S, Vec3(-1)), expected(n * S);
      std::vector<int32_t> slot(n * S, -7), expected_slot(n * S);
      std::vector<Ray> rays(n * S + 3), expected_rays(n * S + 3);
      size_t rays_n = 3, expected_n = 3;
      for (size_t k = 0; k < n; ++k) {
        const DirectPoint& q = pts[k];
        for (uint32_t s = 0; s < S; ++s) {
          const Vec2 u = sample_u(l, how, q, s);
          Vec3 wi, f_li;
          float dist, cos_i;
          const bool lit = unshadowed_light(l, q.p, q.ng, q.ns, q.wo, q.brdf, u.x, u.y, wi, dist, f_li, cos_i);
          expected[k * S + s] = lit ? f_li * cos_i : Vec3(0);
          // (Where the lanes hand the term to the scalar text: the lobe read, its half vector
          // outside normalize()'s fast range.)
          const Vec3 v = q.wo + wi;
          const bool lobe = q.brdf.spec_d != 0 || q.brdf.has_specular();
          if (lobe && dot(q.ns, wi) > 0 && dot(q.ns, q.wo) > 0 && std::isfinite(dist) &&
              !(dot(v, v) >= std::numeric_limits<float>::min() && dot(v, v) <= std::numeric_limits<float>::max()))
            ++fallbacks;
          expected_slot[k * S + s] = -1;
          if (lit && how.shadows) {
            expected_slot[k * S + s] = static_cast<int32_t>(expected_n);
            set_shadow_ray(expected_rays[expected_n++], rt, q.p, q.ng, wi, dist);
          }
          lit_terms += lit;
          rect_lit += lit && type == LIGHT_RECT;
          ++compared;
        }
      }
      for (int source = 0; source < 2; ++source) {
        std::fill(term.begin(), term.end(), Vec3(-1));
        std::fill(slot.begin(), slot.end(), -7);
        rays_n = 3;
        if (source == 0) {
          ASSERT_TRUE(light_lanes(l, how, rt, {pts.data()}, n, term.data(), slot.data(), rays.data(), rays_n));
        } else {
          ASSERT_TRUE(light_lanes(l, how, rt, {nullptr, samples.data(), index.data()}, n, term.data(),
                                  slot.data(), rays.data(), rays_n));
        }
        const std::string what = "type " + std::to_string(type) + " trial " + std::to_string(trial) +
                                 (source == 0 ? ", points" : ", view samples in place");
        ASSERT_EQ(rays_n, expected_n) << what;
        std::vector<uint8_t> used(rays_n, 0);
        for (size_t t = 0; t < n * S; ++t) {
          ASSERT_TRUE(same_bits(term[t], expected[t]))
              << what << " term " << t << ": " << term[t].x << " vs " << expected[t].x;
          ASSERT_EQ(slot[t] < 0, expected_slot[t] < 0) << what << " term " << t;
          if (slot[t] < 0) continue;
          // (The kernel's rays come in its own order: each term's is compared.)
          ASSERT_GE(slot[t], 3) << what;
          ASSERT_LT(size_t(slot[t]), rays_n) << what;
          ASSERT_FALSE(used[slot[t]]) << what << ": two terms share ray " << slot[t];
          used[slot[t]] = 1;
          const Ray &a = rays[slot[t]], &e = expected_rays[expected_slot[t]];
          ASSERT_TRUE(same_bits(a.org, e.org) && same_bits(a.dir, e.dir) && same_bits(a.tmin, e.tmin) &&
                      same_bits(a.tmax, e.tmax))
              << what << " term " << t << ": tmax " << a.tmax << " vs " << e.tmax;
        }
      }
    }
  }
  // Enough of both outcomes to mean something.
  EXPECT_GT(lit_terms, compared / 5);
  EXPECT_LT(lit_terms, compared * 4 / 5);
  EXPECT_GT(rect_lit, 1000u);
  EXPECT_GT(fallbacks, 20u) << "the lanes' scalar fallback must be exercised";
}

TEST(DirectLanes, RefusesStrataThatDoNotFitTheLight) {
  const Scene scene = load_scene(test::source_dir() + "/scenes/cornell_box.json", {8, 8, 0});
  const RayTracer rt(scene);
  DirectPoint q;
  Vec3 term;
  int32_t slot;
  Ray ray;
  size_t rays_n = 0;
  ShadedLight point;
  LightLanes four;
  four.side = 4;
  EXPECT_FALSE(light_lanes(point, four, rt, {&q}, 1, &term, &slot, &ray, rays_n)) << "a point light has one stratum";
  ShadedLight rect;
  rect.type = LIGHT_RECT;
  LightLanes uneven;
  uneven.side = 4, uneven.step = 3;
  EXPECT_FALSE(light_lanes(rect, uneven, rt, {&q}, 1, &term, &slot, &ray, rays_n)) << "a step must divide the side";
  EXPECT_EQ(rays_n, 0u);
}

// A CPU frame of the glossy spheres (rect, spot and point lights and the sun: every light type,
// glossy and metal receivers, specular chains) with and without the lanes: the same bits.
TEST(DirectLanes, ACpuFrameIsTheScalarOneToTheBit) {
  Scene s = load_scene(test::source_dir() + "/scenes/glossy_spheres.json", {40, 24, 0});
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 200, ps.paths = 4, ps.gather_paths = 4;
  const Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  const CpuRelighter relight(rt, t);
  std::vector<Light> lights = s.lights;
  for (Light& l : lights) l.enabled = true;
  RelightOptions with, without;
  without.direct_lanes = false;
  for (ShadingRate rate : {ShadingRate::Sample, ShadingRate::Pixel}) {
    with.shading_rate = without.shading_rate = rate;
    const Image a = relight.render(lights, with), b = relight.render(lights, without);
    ASSERT_EQ(a.data.size(), b.data.size());
    EXPECT_EQ(std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)), 0)
        << shading_rate_name(rate);
    double direct = 0;
    for (size_t i = 4; i < a.data.size(); i += a.channels.size()) direct += a.data[i];
    EXPECT_GT(direct, 0) << "the frame must be lit";
  }
  // A progressive refine of the rect light (passes of 4 of its 16 strata), frame by frame.
  with.shading_rate = without.shading_rate = ShadingRate::Sample;
  with.rect_pass_samples = without.rect_pass_samples = 4;
  CpuLightCache a_cache, b_cache;
  for (int frame = 0; frame < 4; ++frame) {
    RelightStats a_st, b_st;
    const Image a = relight.render(lights, with, &a_st, &a_cache), b = relight.render(lights, without, &b_st, &b_cache);
    EXPECT_EQ(std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)), 0) << "refine frame " << frame;
    EXPECT_EQ(a_st.shadow_rays, b_st.shadow_rays);
    EXPECT_EQ(a_st.refining, frame < 3) << "refine frame " << frame;
  }
}

}  // namespace
}  // namespace relight
