// Known answers for the reference path tracer: its radiometry must be exact.
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/metrics.h"
#include "reference/pathtracer.h"
#include "scene/camera.h"
#include "scene/shading.h"
#include "test_util.h"

namespace relight {
namespace {

std::string plane_scene(const std::string& lights, float albedo) {
  std::string a = std::to_string(albedo);
  return R"({ "camera": { "position": [0, 3, 0.001], "target": [0, 0, 0], "fov": 60 },
    "film": { "width": 16, "height": 16 },
    "materials": { "m": { "baseColor": [)" + a + "," + a + "," + a + R"(], "specular": 0, "roughness": 1 } },
    "geometry": [ { "shape": "quad", "material": "m",
       "corners": [[-50, 0, -50], [-50, 0, 50], [50, 0, 50], [50, 0, -50]] } ],
    "lights": [ )" + lights + " ] }";
}

// Irradiance at p on the y = 0 plane, recovered from the direct radiance of a Lambert surface.
double irradiance_at(const PathTracer& pt, const Vec3& p, float albedo, int paths) {
  Rng rng(7, 11);
  double sum = 0;
  Vec3 eye(0.1f, 2, 0.2f);
  for (int i = 0; i < paths; ++i) {
    RadianceSample rs = pt.radiance(Ray{eye, normalize(p - eye)}, rng);
    EXPECT_TRUE(rs.hit);
    sum += rs.direct.y;
  }
  return sum / paths * kPi / albedo;
}

TEST(Reference, PointLightOverDiffusePlaneGivesICosOverR2) {
  test::TempDir dir;
  const float I = 2.5f;
  Scene s = load_scene(dir.write("s.json", plane_scene(
      R"({ "type": "point", "position": [0.3, 1.2, -0.4], "intensity": 2.5 })", 0.5f)));
  RayTracer rt(s);
  PathTracer pt(rt, {});
  const Vec3 light(0.3f, 1.2f, -0.4f);
  for (Vec3 p : {Vec3(0, 0, 0), Vec3(1, 0, 0.5f), Vec3(-2, 0, 1), Vec3(3, 0, -3), Vec3(0.3f, 0, -0.4f)}) {
    Vec3 d = light - p;
    double expected = I * (d.y / length(d)) / length2(d);
    double got = irradiance_at(pt, p, 0.5f, 4);
    EXPECT_NEAR(got / expected, 1.0, 0.01) << "at " << p.x << "," << p.z;
  }
}

TEST(Reference, SpotAndDirectionalLightsGiveTheirIrradiance) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", plane_scene(
      R"({ "type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": 4, "coneAngle": 40, "softness": 0.5 },
         { "type": "directional", "direction": [1, -2, 0], "intensity": 3, "exposure": -1 })", 0.8f)));
  RayTracer rt(s);
  PathTracer pt(rt, {});
  for (float x : {0.0f, 0.5f, 1.0f, 1.4f, 2.5f}) {
    Vec3 p(x, 0, 0);
    Vec3 d = Vec3(0, 2, 0) - p;
    double spot = 4 * spot_falloff(s.lights[0], normalize(p - Vec3(0, 2, 0))) * (d.y / length(d)) / length2(d);
    double sun = 1.5 * (2 / std::sqrt(5.0));
    EXPECT_NEAR(irradiance_at(pt, p, 0.8f, 4) / (spot + sun), 1.0, 0.01) << "x = " << x;
  }
}

// Irradiance from a Lambertian rectangle (radiance L) at a point under one of its corners,
// parallel at height h: E = L * (1/2) [A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2))] * 2,
// with A = a/h, B = b/h (the differential-area-to-parallel-rectangle form factor times pi).
double corner_irradiance(double L, double a, double b, double h) {
  double A = a / h, B = b / h;
  double F = (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
              B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) / (2 * kPi);
  return kPi * L * F;
}

TEST(Reference, RectLightGivesTheFormFactorIrradiance) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", plane_scene(
      R"({ "type": "rect", "position": [0, 1, 0], "direction": [0, -1, 0], "size": [1, 0.6], "intensity": 2 })", 0.5f)));
  RayTracer rt(s);
  PathTracer pt(rt, {});
  // Directly below the centre: four corner rectangles of 0.5 x 0.3.
  double expected = 4 * corner_irradiance(2, 0.5, 0.3, 1);
  EXPECT_NEAR(irradiance_at(pt, Vec3(0, 0, 0), 0.5f, 40000) / expected, 1.0, 0.01);
}

TEST(Reference, ClosedSphereFurnace) {
  // A closed diffuse sphere of albedo rho, point light of intensity I at its centre:
  // E = I / R^2 everywhere, indirect radiance rho^2 E / (pi (1 - rho)).
  test::TempDir dir;
  const float R = 2, I = 3, rho = 0.5f;
  Scene s = load_scene(dir.write("s.json", R"({ "camera": { "position": [0, 0, 0], "direction": [0, 0, -1], "fov": 90 },
    "film": { "width": 8, "height": 8 },
    "materials": { "m": { "baseColor": [0.5, 0.5, 0.5], "specular": 0, "roughness": 1 } },
    "geometry": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 2, "segments": 256, "inward": true, "material": "m" } ],
    "lights": [ { "type": "point", "position": [0, 0, 0], "intensity": 3 } ] })"));
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.max_bounces = 200;
  PathTracer pt(rt, opt);
  const double E = I / (R * R);
  const double direct = rho * E / kPi, indirect = rho * rho * E / (kPi * (1 - rho));
  Rng rng(3, 5);
  double sd = 0, si = 0;
  const int kPaths = 40000;
  for (int i = 0; i < kPaths; ++i) {
    Vec3 d(rng.uniform() * 2 - 1, rng.uniform() * 2 - 1, rng.uniform() * 2 - 1);
    if (length2(d) < 1e-4f) d = Vec3(0, 0, 1);
    RadianceSample r = pt.radiance(Ray{Vec3(0.05f, -0.02f, 0.03f), normalize(d)}, rng);
    sd += r.direct.x;
    si += r.indirect.x;
  }
  EXPECT_NEAR(sd / kPaths / direct, 1.0, 0.01);
  EXPECT_NEAR(si / kPaths / indirect, 1.0, 0.01);
}

TEST(Reference, DeterministicForASeed) {
  Scene s = load_scene(test::source_dir() + "/scenes/cornell_box.json", {24, 24, 0});
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.spp = 4;
  opt.progress = false;
  Image a = PathTracer(rt, opt).render();
  Image b = PathTracer(rt, opt).render();
  opt.seed = 1;
  Image c = PathTracer(rt, opt).render();
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
  for (float v : a.data) ASSERT_TRUE(std::isfinite(v));
  // beauty = direct + indirect
  for (int i = 0; i < 24 * 24; ++i) {
    const float* p = &a.data[i * a.nc()];
    EXPECT_NEAR(p[0], p[4] + p[7], 1e-5f * (1 + p[0]));
  }
}

// The glossy spheres (finely tessellated spheres and torus, all four kinds of light) scaled by
// 1e-5 and 1e6, lights scaled to match, render the image they render at scale 1, path for path
// (the ray offsets, the light sampling and the degenerate-triangle test are relative to the scene).
TEST(Reference, TheSameImageAtAnySceneScale) {
  const Scene one = load_scene(test::source_dir() + "/scenes/glossy_spheres.json", {32, 20, 0});
  ReferenceOptions opt;
  opt.spp = 4;
  opt.progress = false;
  auto render = [&](const Scene& s) {
    RayTracer rt(s);
    return PathTracer(rt, opt).render();
  };
  const Image reference = render(one);
  for (float k : {1e-5f, 1e6f}) {
    const Image img = render(test::scaled(one, k));
    EXPECT_LT(compare_images(img, reference, {"R", "G", "B"}).rel_rmse, 1e-3) << "scale " << k;
  }
}

TEST(Reference, ContinuationAddsIndependentSamples) {
  // Samples [8, 16) continue samples [0, 8): their own random stream, the same low-discrepancy
  // point sets, so the mean of the two halves is a 16-spp estimate like a one-shot 16-spp render.
  Scene s = load_scene(test::source_dir() + "/scenes/cornell_box.json", {32, 32, 0});
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.progress = false;
  opt.spp = 8;
  Image first = PathTracer(rt, opt).render();
  opt.first_sample = 8, opt.spp = 16;
  Image second = PathTracer(rt, opt).render();
  opt.first_sample = 0;
  Image oneshot = PathTracer(rt, opt).render();
  opt.seed = 5;
  Image other = PathTracer(rt, opt).render();
  EXPECT_NE(first.data, second.data);
  auto mse = [&](auto value) {  // beauty MSE against the independent 16-spp render
    double e = 0;
    for (int i = 0; i < 32 * 32; ++i)
      for (int c = 0; c < 3; ++c) {
        double d = value(i * first.nc() + c) - other.data[i * first.nc() + c];
        e += d * d;
      }
    return e;
  };
  const double merged = mse([&](int k) { return 0.5 * (first.data[k] + second.data[k]); });
  const double single = mse([&](int k) { return oneshot.data[k]; });
  const double half = mse([&](int k) { return first.data[k]; });
  EXPECT_NEAR(merged / single, 1.0, 0.25);
  EXPECT_GT(half / merged, 1.2);  // 8 spp is noisier: the continuation's samples count
  opt.first_sample = 16;
  EXPECT_THROW(PathTracer(rt, opt).render(), Error);  // an empty slice
}

}  // namespace
}  // namespace relight
