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

}  // namespace
}  // namespace relight
