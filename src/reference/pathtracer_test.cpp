// Known answers for the reference path tracer: its radiometry must be exact.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "core/error.h"
#include "core/image.h"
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


// The environment -------------------------------------------------------------------------------

// A scene seen from above: an upward diffuse plane (albedo `albedo`, pure Lambert) under the
// map env.exr, with `extra_geometry` and `rotation` spliced in.
std::string env_plane_scene(float albedo, const std::string& rotation = "",
                            const std::string& extra_geometry = "", const std::string& plane_material = "m") {
  const std::string a = std::to_string(albedo);
  return R"({ "camera": { "position": [0, 3, 0.001], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 16, "height": 16 },
    "materials": { "m": { "baseColor": [)" + a + "," + a + "," + a + R"(], "specular": 0, "roughness": 1 },
                   "black": { "baseColor": [0, 0, 0], "specular": 0 },
                   "glossy": { "baseColor": [0.6, 0.5, 0.4], "roughness": 0.3, "specular": 1 } },
    "geometry": [ { "shape": "quad", "material": ")" + plane_material + R"(",
       "corners": [[-50, 0, -50], [-50, 0, 50], [50, 0, 50], [50, 0, -50]] } )" + extra_geometry + R"( ],
    "lights": [ ],
    "environment": { "file": "env.exr")" + (rotation.empty() ? "" : R"(, "rotation": )" + rotation) + " } }";
}

Image constant_map(Vec3 l) {
  Image m(16, 8, {"R", "G", "B"});
  for (int i = 0; i < 16 * 8; ++i) m.data[i * 3] = l.x, m.data[i * 3 + 1] = l.y, m.data[i * 3 + 2] = l.z;
  return m;
}

// The mean of channels c0 … c0 + 2 over the film.
Vec3 film_mean(const Image& img, int c0) {
  double s[3] = {};
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) s[c] += img.at(x, y, c0 + c);
  const double n = double(img.width) * img.height;
  return Vec3(float(s[0] / n), float(s[1] / n), float(s[2] / n));
}

Image render_with(const Scene& s, int spp, bool env_nee, uint64_t seed = 0) {
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.spp = spp, opt.seed = seed, opt.progress = false, opt.environment_nee = env_nee;
  return PathTracer(rt, opt).render();
}

// A Lambert plane of albedo a under a constant environment L, nothing above it: outgoing
// radiance a·L, all of it direct, with and without next-event estimation of the environment.
TEST(ReferenceEnvironment, DiffusePlaneUnderAConstantSkyReflectsAlbedoTimesL) {
  test::TempDir dir;
  const Vec3 L(1, 2, 0.5f);
  const float a = 0.6f;
  write_exr(dir / "env.exr", constant_map(L), "lin_rec709");
  const Scene s = load_scene(dir.write("s.json", env_plane_scene(a, R"({ "axis": [1, 1, 0], "angle": 33 })")));
  for (bool nee : {true, false}) {
    const Image img = render_with(s, 64, nee);
    const Vec3 direct = film_mean(img, 4), indirect = film_mean(img, 7);
    std::printf("constant sky, env NEE %s: direct / (a L) = %.4f %.4f %.4f\n", nee ? "on" : "off",
                direct.x / (a * L.x), direct.y / (a * L.y), direct.z / (a * L.z));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(direct[c] / (a * L[c]), 1.0, 0.01) << "nee " << nee << " channel " << c;
    EXPECT_EQ(max_component(indirect), 0.0f);
    EXPECT_EQ(img.data, render_with(s, 64, nee).data);  // deterministic for a seed
  }
}

// env.R/G/B: the environment's share of beauty, after render_channels(), only when the scene has
// an environment. Under a constant sky L with a point light: env = a·L (as above) and beauty −
// env = the light's part; without the light env and beauty are the same sums.
TEST(ReferenceEnvironment, EnvChannelsHoldTheEnvironmentsShare) {
  test::TempDir dir;
  const Vec3 L(1, 2, 0.5f);
  const float a = 0.6f;
  write_exr(dir / "env.exr", constant_map(L), "lin_rec709");
  std::string text = env_plane_scene(a);
  const std::string no_lights = R"("lights": [ ])";
  text.replace(text.find(no_lights), no_lights.size(),
               R"("lights": [ { "type": "point", "position": [0, 1, 0], "intensity": 1 } ])");
  const Scene lit = load_scene(dir.write("lit.json", text));
  std::vector<std::string> want = render_channels();
  for (const char* c : {"env.R", "env.G", "env.B"}) want.push_back(c);
  EXPECT_EQ(reference_channels(lit), want);
  const Image img = render_with(lit, 64, true);
  ASSERT_EQ(img.channels, want);
  const int env = img.channel("env.R");
  const Vec3 e = film_mean(img, env), beauty = film_mean(img, 0);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(e[c] / (a * L[c]), 1.0, 0.01) << "channel " << c;
  EXPECT_GT(beauty.x - e.x, 0.01f);  // the point light's part (a/π · I cos/r² at the centre ≈ 0.19)
  const Image sky = render_with(load_scene(dir.write("sky.json", env_plane_scene(a))), 16, true);
  for (int y = 0; y < sky.height; ++y)
    for (int x = 0; x < sky.width; ++x)
      for (int c = 0; c < 3; ++c) ASSERT_EQ(sky.at(x, y, env + c), sky.at(x, y, c)) << x << ", " << y;
  // No environment: exactly the channels of before.
  const Scene plain = load_scene(dir.write("plain.json", plane_scene(
      R"({ "type": "point", "position": [0, 1, 0], "intensity": 1 })", a)));
  EXPECT_EQ(reference_channels(plain), render_channels());
  EXPECT_EQ(render_with(plain, 4, true).channels, render_channels());
}

// Shadow rays: a black square (half-size 1, height 1) over the point the camera sees removes
// its form factor from the sky's irradiance: E = π L − 4 · corner_irradiance(L, 1, 1, 1).
TEST(ReferenceEnvironment, OccluderRemovesItsFormFactor) {
  test::TempDir dir;
  write_exr(dir / "env.exr", constant_map(Vec3(2)), "lin_rec709");
  const Scene s = load_scene(dir.write("s.json", env_plane_scene(0.5f, "", R"(,
      { "shape": "quad", "material": "black", "corners": [[-1, 1, -1], [-1, 1, 1], [1, 1, 1], [1, 1, -1]] })")));
  RayTracer rt(s);
  for (bool nee : {true, false}) {
    ReferenceOptions opt;
    opt.environment_nee = nee;
    PathTracer pt(rt, opt);
    Rng rng(7, 11);
    const Vec3 eye(0.1f, 0.5f, 0.2f);
    double sum = 0;
    const int kPaths = 40000;
    for (int i = 0; i < kPaths; ++i) {
      RadianceSample rs = pt.radiance(Ray{eye, normalize(Vec3(0) - eye)}, rng);
      ASSERT_TRUE(rs.hit);
      EXPECT_EQ(max_component(rs.indirect), 0.0f);
      EXPECT_FLOAT_EQ(rs.environment.x, rs.direct.x);  // (no lights: all of it is the environment's)
      sum += rs.direct.x;
    }
    const double E = sum / kPaths * kPi / 0.5, expected = kPi * 2 - 4 * corner_irradiance(2, 1, 1, 1);
    std::printf("occluded sky, env NEE %s: E / expected = %.4f\n", nee ? "on" : "off", E / expected);
    EXPECT_NEAR(E / expected, 1.0, 0.01) << "nee " << nee;
  }
}

// A lat-long map (rotation 0): `sky` everywhere, `sun` inside the disc of angular radius alpha
// around map direction `centre`; each texel the mean of ss × ss sub-texels uniform in solid angle.
Image disc_map(int w, int h, Vec3 centre, float alpha, float sun, float sky, int ss) {
  Image m(w, h, {"R", "G", "B"});
  const float cos_alpha = std::cos(alpha);
  for (int y = 0; y < h; ++y) {
    const double c0 = std::cos(M_PI * y / h), c1 = std::cos(M_PI * (y + 1) / h);
    for (int x = 0; x < w; ++x) {
      int inside = 0;
      for (int j = 0; j < ss; ++j)
        for (int i = 0; i < ss; ++i) {
          const double z = c0 + (c1 - c0) * (j + 0.5) / ss, phi = 2 * M_PI * (x + (i + 0.5) / ss) / w;
          const double r = std::sqrt(std::max(0.0, 1 - z * z));
          const Vec3 d(float(r * std::sin(phi)), float(z), float(-r * std::cos(phi)));
          inside += dot(d, centre) >= cos_alpha;
        }
      const float v = sky + (sun - sky) * inside / float(ss * ss);
      m.at(x, y, 0) = m.at(x, y, 1) = m.at(x, y, 2) = v;
    }
  }
  return m;
}

// A bright disc ("sun") of angular radius α at θ from the normal, over a dim sky: irradiance
//   E = π L_sky + (L_sun − L_sky) π sin²α cos θ
// (∫_cap n·ω dω = n · ∫_cap ω dω = cos θ · 2π ∫_{cos α}^1 t dt = π sin²α cos θ, the cap wholly
// above the horizon). The disc sits elsewhere in the map and the general rotation brings it
// there, so sampling and lookup must agree on the rotation. At 16 spp the MIS estimate is within
// a few % per pixel; BRDF sampling alone mostly misses the sun (p ≈ sin²α cos θ = 0.4 % a path).
TEST(ReferenceEnvironment, SunConvergesWithMisNotWithBrdfSamplingAlone) {
  test::TempDir dir;
  const float alpha = 4 * kPi / 180, theta = 40 * kPi / 180, L_sun = 1000, L_sky = 0.2f, albedo = 0.5f;
  const float m_theta = 80 * kPi / 180, m_phi = 30 * kPi / 180, t_phi = 25 * kPi / 180;
  const Vec3 m0(std::sin(m_theta) * std::sin(m_phi), std::cos(m_theta), -std::sin(m_theta) * std::cos(m_phi));
  const Vec3 t(std::sin(theta) * std::cos(t_phi), std::cos(theta), std::sin(theta) * std::sin(t_phi));
  const Vec3 axis = normalize(cross(t, m0));
  const float angle = std::acos(dot(m0, t)) * 180 / kPi;
  char rotation[160];
  std::snprintf(rotation, sizeof rotation, R"({ "axis": [%.9g, %.9g, %.9g], "angle": %.9g })", axis.x, axis.y, axis.z, angle);
  write_exr(dir / "env.exr", disc_map(256, 128, m0, alpha, L_sun, L_sky, 8), "lin_rec709");
  const Scene s = load_scene(dir.write("s.json", env_plane_scene(albedo, rotation)));
  ASSERT_GT(s.environment->radiance(t).x, 0.99f * L_sun);  // the rotation brought the sun to t

  const double E = kPi * L_sky + (L_sun - L_sky) * kPi * std::pow(std::sin(alpha), 2) * std::cos(theta);
  // The map's own irradiance (midpoint rule over the upper hemisphere): the disc as rasterised.
  double E_map = 0;
  const int nz = 1000, nphi = 4000;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      const float z = (i + 0.5f) / nz, phi = 2 * kPi * (j + 0.5f) / nphi, r = std::sqrt(1 - z * z);
      E_map += s.environment->radiance(Vec3(r * std::cos(phi), z, r * std::sin(phi))).x * z;
    }
  E_map *= 2 * M_PI / (double(nz) * nphi);
  EXPECT_NEAR(E_map / E, 1.0, 0.01);
  const double expected = albedo * E / kPi;

  auto errors = [&](const Image& img, double& rel_rmse, double& mean_ratio) {
    double se = 0, sum = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const double v = img.at(x, y, 4);  // direct.R
        se += (v - expected) * (v - expected), sum += v;
        EXPECT_EQ(img.at(x, y, 7), 0.0f);  // indirect.R: nothing to bounce off
      }
    const double n = double(img.width) * img.height;
    rel_rmse = std::sqrt(se / n) / expected, mean_ratio = sum / n / expected;
  };
  double mis_err = 0, mis_mean = 0, brdf_err = 0, brdf_mean = 0;
  errors(render_with(s, 16, true), mis_err, mis_mean);
  errors(render_with(s, 16, false), brdf_err, brdf_mean);
  std::printf("sun (alpha 4 deg, theta 40 deg, E = %.3f, map %.3f), 16 spp, 16x16: relRMSE MIS %.4f (mean %.4f), "
              "BRDF sampling alone %.3f (mean %.3f)\n", E, E_map, mis_err, mis_mean, brdf_err, brdf_mean);
  EXPECT_LT(mis_err, 0.1);
  EXPECT_NEAR(mis_mean, 1.0, 0.02);
  EXPECT_GT(brdf_err, 10 * mis_err);
}

// MIS changes the noise, not the answer: a glossy plane and a diffuse sphere under a smooth map
// with a broad bright lobe, direct and indirect, agree between MIS and BRDF sampling alone
// (measured over 8 seeds at 1024 spp: the indirect means spread by 1 % with MIS, 2.7 % without;
// here 4096 and 16384 spp).
TEST(ReferenceEnvironment, MisAndBrdfSamplingAgreeOnGlossyAndIndirectLight) {
  test::TempDir dir;
  Image map(64, 32, {"R", "G", "B"});
  const Vec3 lobe = normalize(Vec3(0.5f, 0.6f, -0.4f));
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const float th = kPi * (y + 0.5f) / 32, ph = 2 * kPi * (x + 0.5f) / 64;
      const Vec3 d(std::sin(th) * std::sin(ph), std::cos(th), -std::sin(th) * std::cos(ph));
      const float glow = 20 * std::pow(std::max(0.0f, dot(d, lobe)), 8.0f);
      map.at(x, y, 0) = 0.3f + glow, map.at(x, y, 1) = 0.4f + 0.8f * glow, map.at(x, y, 2) = 0.6f + 0.5f * glow;
    }
  write_exr(dir / "env.exr", map, "lin_rec709");
  const Scene s = load_scene(dir.write("s.json", env_plane_scene(0.5f, "20", R"(,
      { "shape": "sphere", "center": [0.2, 0.4, 0], "radius": 0.4, "segments": 48, "material": "m" })", "glossy")));
  const Image mis = render_with(s, 4096, true), brdf = render_with(s, 16384, false, 1);
  const Vec3 d_mis = film_mean(mis, 4), d_brdf = film_mean(brdf, 4);
  const Vec3 i_mis = film_mean(mis, 7), i_brdf = film_mean(brdf, 7);
  std::printf("glossy + sphere: direct MIS/BRDF %.4f, indirect %.4f (indirect/direct %.3f)\n",
              d_mis.x / d_brdf.x, i_mis.x / i_brdf.x, i_mis.x / d_mis.x);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(d_mis[c] / d_brdf[c], 1.0, 0.01) << c;
    EXPECT_NEAR(i_mis[c] / i_brdf[c], 1.0, 0.03) << c;
  }
  EXPECT_GT(i_mis.x, 0.02f * d_mis.x);  // the sphere and plane do light each other
}

// The bidir strategy (light tracing with MIS, reference/bidir.h) --------------------------------

Image render_strategy(const Scene& s, ReferenceStrategy strategy, int spp, uint64_t seed, int first_sample = 0) {
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.spp = spp, opt.seed = seed, opt.progress = false, opt.strategy = strategy, opt.first_sample = first_sample;
  return PathTracer(rt, opt).render();
}

// The means of channels c0 ... c0 + 2 over n x n blocks, one value a block and channel.
std::vector<double> block_means(const Image& img, int c0, int n) {
  std::vector<double> out;
  for (int by = 0; by + n <= img.height; by += n)
    for (int bx = 0; bx + n <= img.width; bx += n)
      for (int c = 0; c < 3; ++c) {
        double s = 0;
        for (int y = by; y < by + n; ++y)
          for (int x = bx; x < bx + n; ++x) s += img.at(x, y, c0 + c);
        out.push_back(s / (n * n));
      }
  return out;
}

// Two estimators (a, b), each rendered with two seeds, against each other on block means:
//   chi2  = sum (mean_a - mean_b)^2 / sum (var mean_a + var mean_b), each variance estimated from
//           its pair ((a1 - a2)^2 / 4 for the mean of two): about 1 when they agree in expectation;
//   diff  = sum (mean_a - mean_b) / sum mean_b: the relative difference of the film sums;
//   noise = sqrt(sum (var mean_a + var mean_b)) / sum mean_b: its standard deviation were the
//           blocks independent (a light path splats into several blocks, and a variance from one
//           pair is rough: measured, |diff| / noise reaches 5 on Lambertian direct light, where
//           noise is 3e-5);
//   block_noise = sqrt(sum (var mean_a + var mean_b) / sum mean_b^2): a block's, so that a test
//           knows its power.
struct Agreement {
  double chi2 = 0, diff = 0, noise = 0, block_noise = 0;
};
Agreement agreement(const Image& a1, const Image& a2, const Image& b1, const Image& b2, int c0, int n) {
  const auto A1 = block_means(a1, c0, n), A2 = block_means(a2, c0, n), B1 = block_means(b1, c0, n),
             B2 = block_means(b2, c0, n);
  double d2 = 0, var = 0, dsum = 0, bsum = 0, b2sum = 0;
  for (size_t i = 0; i < A1.size(); ++i) {
    const double a = 0.5 * (A1[i] + A2[i]), b = 0.5 * (B1[i] + B2[i]);
    const double v = (A1[i] - A2[i]) * (A1[i] - A2[i]) / 4 + (B1[i] - B2[i]) * (B1[i] - B2[i]) / 4;
    d2 += (a - b) * (a - b), var += v, dsum += a - b, bsum += b, b2sum += b * b;
  }
  Agreement g;
  g.chi2 = var > 0 ? d2 / var : INFINITY;
  g.diff = bsum > 0 ? dsum / bsum : INFINITY;
  g.noise = bsum > 0 ? std::sqrt(var) / bsum : INFINITY;
  g.block_noise = b2sum > 0 ? std::sqrt(var / b2sum) : INFINITY;
  return g;
}

// A Lambertian corner (floor, two walls, a box) under all four kinds of light, where camera
// paths with NEE converge well: the bidirectional estimate has the same expectation, per block of
// 4 x 4 pixels and over the film, in direct and in indirect light. Measured over ten sets of
// seeds: chi2 0.4 to 2.0 (direct; its variance is in few blocks) and 0.5 to 1.0 (indirect);
// |diff| up to 1.3e-4 (direct, noise 3e-5) and 3e-3 (indirect, noise 1.7e-3). A bias of 1 %
// in the indirect light over the film, or of a few percent over part of it, fails.
TEST(ReferenceBidir, AgreesWithPathTracingOnALambertianScene) {
  test::TempDir dir;
  const Scene s = load_scene(dir.write("s.json", R"({
    "camera": { "position": [1.6, 1.3, 2.6], "target": [0, 0.4, 0], "fov": 55 },
    "film": { "width": 32, "height": 24 },
    "materials": { "w": { "baseColor": [0.7, 0.7, 0.7], "specular": 0, "roughness": 1 },
                   "r": { "baseColor": [0.7, 0.2, 0.15], "specular": 0, "roughness": 1 } },
    "geometry": [
      { "shape": "quad", "material": "w", "corners": [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]] },
      { "shape": "quad", "material": "w", "corners": [[-2, 0, -2], [2, 0, -2], [2, 2, -2], [-2, 2, -2]] },
      { "shape": "quad", "material": "r", "corners": [[-2, 0, -2], [-2, 2, -2], [-2, 2, 2], [-2, 0, 2]] },
      { "shape": "box", "material": "w", "min": [-0.6, 0, -0.9], "max": [0.2, 0.7, -0.1] } ],
    "lights": [
      { "type": "point", "position": [0.8, 1.5, 0.6], "intensity": 1.5 },
      { "type": "spot", "position": [-1.2, 1.8, 1.2], "target": [-1.5, 0.3, -1], "coneAngle": 35, "softness": 0.4, "intensity": 4 },
      { "type": "rect", "position": [1.2, 1.7, -1.0], "target": [0, 0, -1], "size": [0.6, 0.4], "intensity": 6 },
      { "type": "directional", "direction": [-0.5, -1, -0.3], "intensity": 0.6 } ] })"));
  const int spp = 192;
  const Image p1 = render_strategy(s, ReferenceStrategy::PathTracing, spp, 1);
  const Image p2 = render_strategy(s, ReferenceStrategy::PathTracing, spp, 2);
  const Image b1 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 3);
  const Image b2 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 4);
  for (const char* aov : {"direct.R", "indirect.R"}) {
    const int c0 = p1.channel(aov);
    const Agreement g = agreement(b1, b2, p1, p2, c0, 4);
    std::printf("%s: bidir against pt, 4x4 blocks: chi2 %.3f, film sums differ by %.5f (noise %.5f, of a block "
                "%.4f)\n", aov, g.chi2, g.diff, g.noise, g.block_noise);
    EXPECT_LT(g.chi2, 3.0) << aov;
    EXPECT_LT(std::fabs(g.diff), 5 * g.noise + 1e-3) << aov;
    EXPECT_LT(g.noise, 0.003) << aov;  // (the power to see 1 %)
    EXPECT_LT(g.block_noise, 0.03) << aov;
  }
}

// A near-mirror sphere (GGX alpha 0.0025) over a diffuse floor, a spot aimed at it: the light the
// sphere throws onto the floor (light -> mirror -> floor -> camera) is found by camera paths only
// when the floor's BRDF sample hits the sphere and its NEE falls in the lobe (fireflies), by light
// paths directly. Measured over twelve pairs of seeds at 128 spp, indirect relRMSE of the two
// seeds: pt 0.69 to 39, bidir 0.17 to 0.29 (ratio 2.4 to 200), bidir's mean ratio 0.978 to 1.026.
TEST(ReferenceBidir, LightReflectedByANearMirrorConverges) {
  test::TempDir dir;
  const Scene s = load_scene(dir.write("s.json", R"({
    "camera": { "position": [0, 2.2, 2.6], "target": [0, 0, 0], "fov": 50 },
    "film": { "width": 32, "height": 24 },
    "materials": { "floor": { "baseColor": [0.6, 0.6, 0.6], "specular": 0, "roughness": 1 },
                   "mirror": { "baseColor": [0.95, 0.93, 0.9], "metallic": 1, "roughness": 0.05 } },
    "geometry": [
      { "shape": "quad", "material": "floor", "corners": [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]] },
      { "shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "segments": 96, "material": "mirror" } ],
    "lights": [ { "type": "spot", "position": [0.9, 1.6, -0.4], "target": [0, 0.5, 0], "coneAngle": 22, "softness": 0.2,
                  "intensity": 8 } ] })"));
  const int spp = 128;
  const Image p1 = render_strategy(s, ReferenceStrategy::PathTracing, spp, 61);
  const Image p2 = render_strategy(s, ReferenceStrategy::PathTracing, spp, 62);
  const Image b1 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 63);
  const Image b2 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 64);
  const std::vector<std::string> indirect = {"indirect.R", "indirect.G", "indirect.B"};
  const ImageMetrics pt = compare_images(p1, p2, indirect), bd = compare_images(b1, b2, indirect);
  std::printf("mirror over a floor, indirect, %d spp: relRMSE of two seeds pt %.3f (mean ratio %.3f), bidir %.3f "
              "(mean ratio %.4f): %.1f times closer\n", spp, pt.rel_rmse, pt.mean_ratio, bd.rel_rmse, bd.mean_ratio,
              pt.rel_rmse / bd.rel_rmse);
  EXPECT_GT(pt.rel_rmse / bd.rel_rmse, 2.0);
  EXPECT_LT(bd.rel_rmse, 0.35);
  EXPECT_NEAR(bd.mean_ratio, 1.0, 0.04);
  // (there is such light: measured, 13 % of the direct light over the film)
  const Vec3 di = film_mean(b1, b1.channel("direct.R")), in = film_mean(b1, b1.channel("indirect.R"));
  std::printf("indirect / direct over the film: %.3f\n", in.x / di.x);
  EXPECT_GT(in.x, 0.05f * di.x);
}

// Light paths are traced in fixed chunks, each with its own film, summed in chunk order: the same
// seed gives the same bits however many threads run them; another seed, or a continuation (samples
// [first_sample, spp), its own light paths), does not.
TEST(ReferenceBidir, DeterministicForASeedWhateverTheThreads) {
  const Scene s = load_scene(test::source_dir() + "/scenes/glossy_spheres.json", {32, 20, 0});
  const Image a = render_strategy(s, ReferenceStrategy::Bidirectional, 8, 0);
  const Image b = render_strategy(s, ReferenceStrategy::Bidirectional, 8, 0);
  Image one_thread;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = render_strategy(s, ReferenceStrategy::Bidirectional, 8, 0);
  }
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(a.data, one_thread.data);
  EXPECT_NE(a.data, render_strategy(s, ReferenceStrategy::Bidirectional, 8, 1).data);
  EXPECT_NE(a.data, render_strategy(s, ReferenceStrategy::PathTracing, 8, 0).data);
  const Image second = render_strategy(s, ReferenceStrategy::Bidirectional, 16, 0, 8);
  EXPECT_NE(a.data, second.data);
  for (float v : a.data) ASSERT_TRUE(std::isfinite(v));
  for (int i = 0; i < a.width * a.height; ++i) {  // beauty = direct + indirect
    const float* p = &a.data[i * a.nc()];
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], p[4 + c] + p[7 + c], 1e-5f * (1 + p[c]));
  }
  // The first-hit AOVs are the camera paths' alone: the same as pt's.
  const Image pt = render_strategy(s, ReferenceStrategy::PathTracing, 8, 0);
  for (const char* c : {"A", "albedo.R", "N.X", "Z"})
    for (int i = 0; i < a.width * a.height; ++i)
      ASSERT_EQ(a.data[i * a.nc() + a.channel(c)], pt.data[i * a.nc() + a.channel(c)]) << c;
}

// The closed diffuse sphere of ClosedSphereFurnace, rendered: every pixel sees direct rho E / pi
// and indirect rho^2 E / (pi (1 - rho)), by camera and light paths together.
TEST(ReferenceBidir, ClosedSphereFurnace) {
  test::TempDir dir;
  const Scene s = load_scene(dir.write("s.json", R"({ "camera": { "position": [0.3, -0.2, 0.1], "direction": [0.2, 0.1, -1], "fov": 90 },
    "film": { "width": 8, "height": 8 },
    "materials": { "m": { "baseColor": [0.5, 0.5, 0.5], "specular": 0, "roughness": 1 } },
    "geometry": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 2, "segments": 256, "inward": true, "material": "m" } ],
    "lights": [ { "type": "point", "position": [0, 0, 0], "intensity": 3 } ] })"));
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.max_bounces = 200, opt.spp = 512, opt.progress = false, opt.strategy = ReferenceStrategy::Bidirectional;
  const Image img = PathTracer(rt, opt).render();
  const double E = 3 / 4.0, rho = 0.5;
  const double direct = rho * E / kPi, indirect = rho * rho * E / (kPi * (1 - rho));
  const Vec3 d = film_mean(img, img.channel("direct.R")), i = film_mean(img, img.channel("indirect.R"));
  std::printf("bidir furnace: direct %.4f, indirect %.4f of the expected\n", d.x / direct, i.x / indirect);
  EXPECT_NEAR(d.x / direct, 1.0, 0.01);
  EXPECT_NEAR(i.x / indirect, 1.0, 0.01);
}

TEST(ReferenceBidir, StrategyNames) {
  EXPECT_EQ(parse_strategy("pt", "--strategy"), ReferenceStrategy::PathTracing);
  EXPECT_EQ(parse_strategy("bidir", "--strategy"), ReferenceStrategy::Bidirectional);
  EXPECT_STREQ(strategy_name(ReferenceStrategy::Bidirectional), "bidir");
  EXPECT_STREQ(strategy_name(ReferenceStrategy::PathTracing), "pt");
  EXPECT_THROW(parse_strategy("bdpt", "--strategy"), Error);
}

// ReferenceOptions::standins: the transfer's model of light, chains below `chain_roughness`.
Image render_standins(const Scene& s, float chain_roughness, int spp, uint64_t seed) {
  RayTracer rt(s);
  ReferenceOptions opt;
  opt.spp = spp, opt.seed = seed, opt.progress = false, opt.standins = true;
  opt.standin_chain_roughness = chain_roughness;
  return PathTracer(rt, opt).render();
}

// On Lambertian surfaces a stand-in is the surface itself (E = rho): the same paths, the same
// image.
TEST(ReferenceStandins, AreTheSurfacesThemselvesWhereTheyAreLambertian) {
  const Scene s = load_scene(test::source_dir() + "/scenes/cornell_box.json", {32, 32, 0});
  const Image full = render_strategy(s, ReferenceStrategy::PathTracing, 16, 5);
  const Image standins = render_standins(s, kDefaultChainRoughness, 16, 5);
  const ImageMetrics m = compare_images(standins, full, {"R", "G", "B", "indirect.R", "indirect.G", "indirect.B"});
  float peak = 0;
  for (int y = 0; y < full.height; ++y)
    for (int x = 0; x < full.width; ++x) peak = std::max(peak, full.at(x, y, 0));
  EXPECT_GT(peak, 0.0f);
  EXPECT_LT(m.max_abs, 1e-6 * peak);
  EXPECT_EQ(m.non_finite, 0u);
}


// A near-mirror floor (roughness 0.02: a chain) reflecting a glossy gold ball (roughness 0.45:
// no chain) in a Lambertian room, a narrow spot on the ball. The ball seen in the floor is a
// chain's end and keeps its BRDF in the stand-in model: the floor's reflection of the ball and
// its highlight agrees with the full (bidirectional) reference within the reference's noise, and
// is lost without the chains (the ball a stand-in there). The energy is the same (E is the BRDF's
// albedo); what differs elsewhere (the walls see the ball's lobe spread evenly) is noisy at this
// sample count and measured on the glossy spheres instead (docs/DESIGN.md).
TEST(ReferenceStandins, KeepTheBrdfAlongChains) {
  test::TempDir dir;
  const Scene s = load_scene(dir.write("s.json", R"({
    "camera": { "position": [0, 0.9, 3.0], "target": [0, 0.3, 0], "fov": 45 },
    "film": { "width": 40, "height": 30 },
    "materials": { "floor": { "baseColor": [0.9, 0.9, 0.9], "metallic": 1, "roughness": 0.02 },
                   "wall": { "baseColor": [0.7, 0.7, 0.7], "specular": 0, "roughness": 1 },
                   "ball": { "baseColor": [0.95, 0.8, 0.5], "metallic": 1, "roughness": 0.45 } },
    "geometry": [
      { "shape": "quad", "material": "floor", "corners": [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]] },
      { "shape": "quad", "material": "wall", "corners": [[-3, 0, -1.5], [3, 0, -1.5], [3, 3, -1.5], [-3, 3, -1.5]] },
      { "shape": "quad", "material": "wall", "corners": [[-1.8, 0, -3], [-1.8, 3, -3], [-1.8, 3, 3], [-1.8, 0, 3]] },
      { "shape": "sphere", "center": [0, 0.5, 0], "radius": 0.5, "segments": 96, "material": "ball" } ],
    "lights": [ { "type": "spot", "position": [0.6, 2.6, 0.9], "target": [0, 0.5, 0], "coneAngle": 9, "softness": 0.3,
                  "intensity": 40 } ] })"));
  const std::vector<std::string> ind = {"indirect.R", "indirect.G", "indirect.B"};
  const int spp = 256;
  const Image f1 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 1);
  const Image f2 = render_strategy(s, ReferenceStrategy::Bidirectional, spp, 2);
  const Image c1 = render_standins(s, kDefaultChainRoughness, spp, 3), c2 = render_standins(s, kDefaultChainRoughness, spp, 4);
  const Image n1 = render_standins(s, 0.0f, spp, 5);
  // Rows [y0, y1) of the film's indirect light.
  auto rows = [&](const Image& img, int y0, int y1) {
    Image out(img.width, y1 - y0, ind);
    for (int y = y0; y < y1; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) out.at(x, y - y0, c) = img.at(x, y, img.channel(ind[c]));
    return out;
  };
  const int floor0 = 22;  // (the 40x30 film's rows below the ball: its reflection)
  const ImageMetrics noise = compare_images(rows(f1, floor0, 30), rows(f2, floor0, 30), ind);
  const ImageMetrics chains = compare_images(rows(c1, floor0, 30), rows(f2, floor0, 30), ind);
  const ImageMetrics none = compare_images(rows(n1, floor0, 30), rows(f2, floor0, 30), ind);
  std::printf("the ball in the mirror floor, indirect relRMSE against the full reference: stand-ins with chains %.4f "
              "(mean ratio %.4f), without %.4f (%.4f); two full seeds %.4f\n",
              chains.rel_rmse, chains.mean_ratio, none.rel_rmse, none.mean_ratio, noise.rel_rmse);
  EXPECT_LT(chains.rel_rmse, 1.5 * noise.rel_rmse + 0.02);
  EXPECT_GT(none.rel_rmse, 2 * chains.rel_rmse);
  const ImageMetrics all = compare_images(c1, f2, ind), all_noise = compare_images(c1, c2, ind);
  std::printf("the whole film: stand-ins against the full reference %.4f (mean ratio %.4f), two stand-in seeds %.4f\n",
              all.rel_rmse, all.mean_ratio, all_noise.rel_rmse);
  EXPECT_NEAR(all.mean_ratio, 1.0, 0.1);
  EXPECT_EQ(all.non_finite + chains.non_finite + none.non_finite, 0u);
}

}  // namespace
}  // namespace relight
