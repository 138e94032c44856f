#include <gtest/gtest.h>

#include "core/error.h"
#include "core/rng.h"
#include "scene/raytracer.h"
#include "scene/scene.h"
#include "scene/shading.h"
#include "test_util.h"

namespace relight {
namespace {

// A minimal valid scene; `extra` is spliced into the top-level object, `light` replaces
// the light list entry.
std::string scene_json(const std::string& camera_extra = "", const std::string& film = "",
                       const std::string& lights = "", const std::string& geometry = "",
                       const std::string& extra = "") {
  return R"({ "camera": { "position": [0, 1, 3], "target": [0, 0, 0], "fov": )" +
         (camera_extra.empty() ? std::string("40") : camera_extra) + R"( },
    "film": )" + (film.empty() ? std::string(R"({ "width": 32, "height": 24 })") : film) + R"(,
    "materials": { "grey": { "baseColor": [0.5, 0.5, 0.5], "specular": 0, "roughness": 1 } },
    "geometry": )" + (geometry.empty() ? std::string(R"([ { "shape": "quad", "material": "grey",
       "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ])") : geometry) + R"(,
    "lights": [ )" + (lights.empty() ? std::string(R"({ "type": "point", "position": [0, 1, 0], "intensity": 1 })") : lights) + R"( ])" +
         extra + "}";
}

// Loads and expects an Error whose message contains every fragment.
void expect_error(const std::string& path, std::initializer_list<std::string> fragments) {
  try {
    load_scene(path);
    FAIL() << "expected an error for " << path;
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "error must be one line: " << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << msg << " lacks " << f;
  }
}

TEST(SceneJson, LoadsAValidScene) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", scene_json()));
  EXPECT_EQ(s.triangles.size(), 2u);
  EXPECT_EQ(s.film.width, 32);
  EXPECT_EQ(s.lights.size(), 1u);
  EXPECT_NEAR(s.total_area, 4.0, 1e-5);
  EXPECT_NEAR(s.camera.yfov, 40 * kPi / 180, 1e-6);
  // Orthonormal camera frame, right-handed: right x up = -forward.
  EXPECT_NEAR(dot(s.camera.right, s.camera.up), 0, 1e-6);
  Vec3 back = cross(s.camera.right, s.camera.up);
  EXPECT_NEAR(dot(back, -s.camera.forward), 1, 1e-5);
}

TEST(SceneJson, OverridesKeepVerticalFov) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", scene_json()), {100, 50, 0});
  EXPECT_EQ(s.film.width, 100);
  EXPECT_EQ(s.film.height, 50);
  EXPECT_NEAR(s.camera.yfov, 40 * kPi / 180, 1e-6);
}

TEST(SceneJson, LightUnitsAndColour) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", scene_json("", "",
      R"({ "type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0], "intensity": 3,
           "exposure": 1, "coneAngle": 30, "softness": 0.5, "temperature": 3000 },
         { "type": "rect", "position": [0, 2, 0], "target": [0, 0, 0], "size": [0.5, 2],
           "intensity": 1, "enabled": false, "shadows": false })")));
  ASSERT_EQ(s.lights.size(), 2u);
  const Light& spot = s.lights[0];
  EXPECT_EQ(spot.type, Light::Type::Spot);
  EXPECT_NEAR(luminance(spot.scaled()), 6.0f, 1e-4);  // 3 W/sr x 2^1, temperature keeps luminance
  EXPECT_GT(spot.color.x, spot.color.z);
  EXPECT_NEAR(spot.cone_angle, 30 * kPi / 180, 1e-6);
  const Light& rect = s.lights[1];
  EXPECT_FALSE(rect.enabled);
  EXPECT_FALSE(rect.shadows);
  EXPECT_NEAR(length(cross(rect.rect_u, rect.rect_v)), 1.0f, 1e-5);
  EXPECT_NEAR(dot(normalize(cross(rect.rect_u, rect.rect_v)), rect.direction), 1.0f, 1e-5);
}

TEST(SceneJson, ObjGeometryWithTransformAndMtl) {
  Scene s = load_scene(test::source_dir() + "/scenes/cornell_box.json");
  EXPECT_EQ(s.triangles.size(), 2u * (5 + 10));
  // Scaled from millimetres to metres.
  EXPECT_NEAR(s.bounds_max.y, 0.5488f, 1e-4);
  bool red = false;
  for (const auto& m : s.materials) red |= m.name == "red" && std::fabs(m.base_color.x - 0.63f) < 1e-6;
  EXPECT_TRUE(red);
}

// MTL features relight does not model are named in one warning (the Cornell box's MTL has none).
TEST(SceneJson, UnsupportedMtlFeaturesAreNamed) {
  test::TempDir dir;
  dir.write("m.mtl", "newmtl glow\nKd 0.5 0.5 0.5\nKe 1 1 1\nd 0.5\n");
  dir.write("m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 1\nusemtl glow\nf 1 2 3\n");
  testing::internal::CaptureStderr();
  load_scene(dir.write("s.json", scene_json("", "", "", R"([ { "file": "m.obj" } ])")));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("m.obj: material features ignored (not modelled by relight): emission Ke/map_Ke"), std::string::npos)
      << err;
  EXPECT_NE(err.find("transparency d/map_d (opaque) in 1 material"), std::string::npos) << err;
  testing::internal::CaptureStderr();
  load_scene(test::source_dir() + "/scenes/cornell_box.json");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(SceneJson, DegenerateTrianglesAreDroppedAndCounted) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", scene_json("", "", "", R"([ { "shape": "mesh",
      "positions": [[0,0,0],[1,0,0],[0,0,1],[2,0,0],[3,0,0],[5,5,5]],
      "indices": [0,1,2, 0,1,3, 4,4,5, 1,2,0] } ])")));
  EXPECT_EQ(s.dropped_triangles, 2u);
  EXPECT_EQ(s.triangles.size(), 2u);
}

// The degenerate test is scale-free: a ground quad 1e10 across (its squared area overflows a
// float) and one 2e-12 across (it underflows) are kept, with their areas, and face normals.
TEST(SceneJson, HugeAndTinyTrianglesAreNotDegenerate) {
  test::TempDir dir;
  for (double half : {5e9, 1e-12}) {
    char corners[256];
    std::snprintf(corners, sizeof corners,
                  R"([ { "shape": "quad", "material": "grey", "corners": [[-%g, 0, -%g], [-%g, 0, %g], [%g, 0, %g], [%g, 0, -%g]] } ])",
                  half, half, half, half, half, half, half, half);
    Scene s = load_scene(dir.write("s.json", scene_json("", "", "", corners)));
    EXPECT_EQ(s.dropped_triangles, 0u) << half;
    ASSERT_EQ(s.triangles.size(), 2u) << half;
    EXPECT_NEAR(s.total_area / (4 * half * half), 1.0, 1e-5) << half;
    EXPECT_NEAR(std::fabs(s.face_normal(0).y), 1.0f, 1e-6f) << half;
  }
}

// An environment map is read from its R, G and B channels, whatever else the file holds (a
// render's EXR: its normals are negative); a negative radiance in them is an error naming the pixel.
TEST(SceneJson, EnvironmentMapTakesItsRgbChannels) {
  test::TempDir dir;
  Image env(4, 2, {"R", "G", "B", "N.X"});
  for (int p = 0; p < 8; ++p) {
    env.data[p * 4 + 0] = 1, env.data[p * 4 + 1] = 2, env.data[p * 4 + 2] = 3;
    env.data[p * 4 + 3] = -1;
  }
  write_exr(dir / "env.exr", env, "lin_rec709");
  const std::string with_env = R"(, "environment": { "file": "env.exr", "intensity": 2 })";
  Scene s = load_scene(dir.write("s.json", scene_json("", "", "", "", with_env)));
  ASSERT_TRUE(s.environment.has_value());
  const Vec3 l = s.environment->radiance(Vec3(0, 1, 0));
  EXPECT_FLOAT_EQ(l.x, 2);
  EXPECT_FLOAT_EQ(l.y, 4);
  EXPECT_FLOAT_EQ(l.z, 6);
  env.data[5 * 4 + 1] = -0.5f;  // pixel (1, 1), G
  write_exr(dir / "env.exr", env, "lin_rec709");
  expect_error(dir.write("t.json", scene_json("", "", "", "", with_env)), {"env.exr", "negative", "(1, 1)"});
}

// Bad input: one clear line naming the file and the key.
TEST(SceneErrors, MissingFile) { expect_error("/nonexistent/scene.json", {"/nonexistent/scene.json", "not found"}); }

TEST(SceneErrors, UnreadableFile) {
  if (getuid() == 0) GTEST_SKIP() << "root can read anything";
  test::TempDir dir;
  std::string f = dir.write("s.json", scene_json());
  std::filesystem::permissions(f, std::filesystem::perms::none);
  expect_error(f, {"s.json", "cannot open"});
}

TEST(SceneErrors, MalformedJson) {
  test::TempDir dir;
  expect_error(dir.write("s.json", "{ \"camera\": { "), {"s.json", "malformed JSON"});
}

TEST(SceneErrors, UnknownKeyNamesThePath) {
  test::TempDir dir;
  expect_error(dir.write("s.json", scene_json("40, \"fvo\": 3")), {"s.json", "camera.fvo", "unknown key"});
  expect_error(dir.write("t.json", scene_json("", "", "", "", R"(, "lihgts": [])")), {"lihgts", "unknown key"});
}

TEST(SceneErrors, WrongType) {
  test::TempDir dir;
  expect_error(dir.write("s.json", scene_json("\"wide\"")), {"camera.fov", "must be a number"});
  expect_error(dir.write("t.json", scene_json("", R"({ "width": 32.5, "height": 24 })")), {"film.width", "integer"});
}

TEST(SceneErrors, NonFiniteNumbers) {
  test::TempDir dir;
  // JSON has no NaN literal; an overflowing literal is the way a non-finite number arrives.
  expect_error(dir.write("s.json", scene_json("", "",
      R"({ "type": "point", "position": [0, 1e999, 0], "intensity": 1 })")), {"s.json", "1e999"});
  expect_error(dir.write("t.json", "{ \"camera\": { \"fov\": NaN } }"), {"t.json", "malformed JSON"});
}

TEST(SceneErrors, NegativeIntensity) {
  test::TempDir dir;
  expect_error(dir.write("s.json", scene_json("", "",
      R"({ "type": "point", "position": [0, 1, 0], "intensity": -2 })")), {"lights[0].intensity", "negative"});
}

// Errors name the key as the file spells it.
TEST(SceneErrors, SpotConeAndSoftness) {
  test::TempDir dir;
  const char* spot = R"({ "type": "spot", "position": [0, 1, 0], "target": [0, 0, 0], "intensity": 1, "coneAngle": %s, "softness": %s })";
  char a[256], b[256];
  std::snprintf(a, sizeof a, spot, "95", "0.5");
  std::snprintf(b, sizeof b, spot, "30", "1.5");
  expect_error(dir.write("a.json", scene_json("", "", a)), {"a.json", "lights[0].coneAngle", "(0, 90]"});
  expect_error(dir.write("b.json", scene_json("", "", b)), {"b.json", "lights[0].softness", "[0, 1]"});
}

// A light so strong (intensity, exposure) that frames would overflow float: an error that names
// its key, not a frame of infinities.
TEST(SceneErrors, LightBeyondTheFloatRange) {
  test::TempDir dir;
  expect_error(dir.write("s.json", scene_json("", "",
      R"({ "type": "point", "position": [0, 1, 0], "intensity": 1e38 })")), {"lights[0].intensity", "1e+38", "1e+18"});
  expect_error(dir.write("t.json", scene_json("", "",
      R"({ "type": "point", "position": [0, 1, 0], "intensity": 1, "exposure": 200 })")), {"lights[0].intensity", "1e+18"});
}

// A camera or geometry beyond kMaxCoordinate (1e17) is refused on load: Embree asserts on rays
// that start beyond ~1.8e18 (a camera at 1e19 aborted the process). A huge but sane scene loads.
TEST(SceneErrors, SceneBeyondTheCoordinateRange) {
  test::TempDir dir;
  const std::string far_camera = R"({ "camera": { "position": [0, 1, 1e19], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 8, "height": 8 },
    "geometry": [ { "shape": "quad", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ],
    "lights": [ { "type": "point", "position": [0, 1, 0], "intensity": 1 } ] })";
  expect_error(dir.write("c.json", far_camera), {"c.json", "camera.position", "1e+17"});
  expect_error(dir.write("g.json", scene_json("", "", "", R"([ { "shape": "quad", "material": "grey",
       "corners": [[1e18, 0, -1e17], [1e18, 0, 1e17], [1.2e18, 0, 1e17], [1.2e18, 0, -1e17]] } ])")),
               {"g.json", "geometry", "1e+17"});
  EXPECT_NO_THROW(load_scene(dir.write("big.json", scene_json("", "", "", R"([ { "shape": "quad", "material": "grey",
       "corners": [[-1e6, 0, -1e6], [-1e6, 0, 1e6], [1e6, 0, 1e6], [1e6, 0, -1e6]] } ])"))));
}

TEST(SceneErrors, FovOutOfRange) {
  test::TempDir dir;
  expect_error(dir.write("a.json", scene_json("0")), {"camera.fov", "(0, 180)"});
  expect_error(dir.write("b.json", scene_json("180")), {"camera.fov"});
  expect_error(dir.write("c.json", scene_json("-10")), {"camera.fov"});
}

TEST(SceneErrors, ZeroSizedFilm) {
  test::TempDir dir;
  expect_error(dir.write("s.json", scene_json("", R"({ "width": 0, "height": 24 })")), {"s.json", "film"});
  EXPECT_THROW(load_scene(dir.write("t.json", scene_json()), {-1, 0, 0}), Error);
}

TEST(SceneErrors, NoGeometry) {
  test::TempDir dir;
  expect_error(dir.write("a.json", scene_json("", "", "", "[]")), {"a.json", "no geometry"});
  // Only degenerate triangles: nothing left after dropping them.
  expect_error(dir.write("b.json", scene_json("", "", "", R"([ { "shape": "mesh",
      "positions": [[0,0,0],[1,0,0],[2,0,0]], "indices": [0,1,2] } ])")), {"b.json", "no geometry"});
}

TEST(SceneErrors, BadReferences) {
  test::TempDir dir;
  expect_error(dir.write("a.json", scene_json("", "", "", R"([ { "shape": "quad", "material": "gold",
      "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ])")), {"geometry[0].material", "gold"});
  expect_error(dir.write("b.json", scene_json("", "", "", R"([ { "file": "missing.obj" } ])")), {"missing.obj", "not found"});
  expect_error(dir.write("c.json", scene_json("", "", R"({ "type": "laser", "intensity": 1 })")), {"lights[0].type", "laser"});
}

// An OBJ vertex value or an MTL colour or number that tinyobjloader cannot parse (it reads 0
// there) is an error naming the file and line; valid files load.
TEST(SceneErrors, ObjAndMtlValues) {
  test::TempDir dir;
  const std::string quad = "v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\n";
  dir.write("ok.obj", quad + "vn 0 1 0\r\nvt 0.5 +0.25\nf 1 2 3 4\n");
  EXPECT_EQ(load_scene(dir.write("ok.json", scene_json("", "", "", R"([ { "file": "ok.obj" } ])"))).triangles.size(), 2u);
  const char* bad[][2] = {{"v 0 nan 0\n", "line 5: 'v' value 'nan'"},
                          {"v 0 0 inf\n", "'inf'"},
                          {"vn 0 1.0f 0\n", "line 5: 'vn' value '1.0f'"},
                          {"vt 0.5 1e400\n", "'1e400'"},
                          {"v x 0 0\n", "line 5: 'v' value 'x'"}};
  for (int k = 0; k < 5; ++k) {
    const std::string obj = "b" + std::to_string(k) + ".obj";
    dir.write(obj, quad + bad[k][0] + "f 1 2 3 4\n");
    expect_error(dir.write("b" + std::to_string(k) + ".json", scene_json("", "", "", R"([ { "file": ")" + obj + R"(" } ])")),
                 {obj, bad[k][1], "not a finite number"});
  }
  dir.write("m.obj", "mtllib m.mtl\n" + quad + "usemtl red\nf 1 2 3 4\n");
  const std::string m_json = dir.write("m.json", scene_json("", "", "", R"([ { "file": "m.obj" } ])"));
  dir.write("m.mtl", "newmtl red\nKd 0.5 0.25 0.25\nKs 0 0 0\nNs 10\nKa spectral x.rfl\n");
  EXPECT_EQ(load_scene(m_json).triangles.size(), 2u);
  dir.write("m.mtl", "newmtl red\nKd 0.5 nan 0.25\n");
  expect_error(m_json, {"m.mtl", "line 2: 'Kd' value 'nan'", "not a finite number"});
  dir.write("m.mtl", "newmtl red\nKd 0.5 0.5 0.5\nNs 1e999\n");
  expect_error(m_json, {"m.mtl", "line 3: 'Ns' value '1e999'"});
}

TEST(SceneErrors, MalformedGltf) {
  test::TempDir dir;
  expect_error(dir.write("a.gltf", "{ not json"), {"a.gltf", "glTF"});
  expect_error(dir.write("b.glb", "glTF but not really"), {"b.glb", "glTF"});
}

TEST(Shading, SpotFalloffMatchesGltf) {
  Light l;
  l.type = Light::Type::Spot;
  l.direction = Vec3(0, -1, 0);
  l.cone_angle = 0.6f;
  l.softness = 0.5f;  // inner = 0.3
  auto at = [&](float angle) { return spot_falloff(l, Vec3(std::sin(angle), -std::cos(angle), 0)); };
  EXPECT_NEAR(at(0.0f), 1.0f, 1e-6);
  EXPECT_NEAR(at(0.29f), 1.0f, 1e-6);
  EXPECT_NEAR(at(0.61f), 0.0f, 1e-6);
  float ci = std::cos(0.3f), co = std::cos(0.6f), cm = std::cos(0.45f);
  float t = (cm - co) / (ci - co);
  EXPECT_NEAR(at(0.45f), t * t, 1e-5);
}

TEST(Shading, LambertBrdfIsAlbedoOverPi) {
  Scene s;
  Material m;
  m.base_color = Vec3(0.5f);
  m.specular = 0;
  m.metallic = 0;
  s.materials.push_back(m);
  Brdf b = make_brdf(s, 0, {});
  Vec3 n(0, 0, 1);
  Vec3 f = brdf_eval(b, n, normalize(Vec3(0.3f, 0, 1)), normalize(Vec3(-0.5f, 0.2f, 1)));
  EXPECT_NEAR(f.x, 0.5f / kPi, 1e-6);
  EXPECT_FALSE(b.has_specular());
}

TEST(Shading, BrdfSamplingIsConsistentWithEval) {
  // The sample weight must equal f cos / pdf, and the estimator of directional albedo must
  // not exceed 1 (energy conservation) for a white rough dielectric and a metal.
  Scene s;
  Material a;
  a.base_color = Vec3(1);
  a.roughness = 0.3f;
  Material metal = a;
  metal.metallic = 1;
  s.materials = {a, metal};
  for (uint32_t mi = 0; mi < 2; ++mi) {
    Brdf b = make_brdf(s, mi, {});
    Vec3 n(0, 0, 1), wo = normalize(Vec3(0.5f, 0.1f, 0.8f));
    Rng rng(1, 2);
    double sum = 0;
    const int kN = 200000;
    for (int i = 0; i < kN; ++i) {
      BrdfSample bs = brdf_sample(b, n, wo, rng.uniform(), rng.uniform(), rng.uniform());
      if (!bs.valid) continue;
      Vec3 f = brdf_eval(b, n, wo, bs.wi);
      ASSERT_NEAR(bs.weight.x, f.x * dot(n, bs.wi) / bs.pdf, 1e-3f * std::max(1.0f, bs.weight.x));
      sum += bs.weight.y;
    }
    double albedo = sum / kN;
    EXPECT_LT(albedo, 1.0);
    EXPECT_GT(albedo, 0.8);
  }
}

TEST(RayTracer, HitsAndShadowsAQuad) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", scene_json()));
  RayTracer rt(s);
  Hit h = rt.intersect(Ray{Vec3(0.2f, 1, 0.1f), Vec3(0, -1, 0)});
  ASSERT_TRUE(h.valid());
  EXPECT_NEAR(h.t, 1.0f, 1e-6);
  SurfacePoint sp = rt.surface(h, Vec3(0, -1, 0));
  EXPECT_NEAR(sp.ng.y, 1.0f, 1e-6);  // faces the ray
  EXPECT_TRUE(rt.occluded(Ray{Vec3(0, 1, 0), Vec3(0, -1, 0), 0, 2}));
  EXPECT_FALSE(rt.occluded(Ray{Vec3(0, 1, 0), Vec3(0, 1, 0), 0, 2}));
  EXPECT_FALSE(rt.intersect(Ray{Vec3(3, 1, 0), Vec3(0, -1, 0)}).valid());
}

}  // namespace
}  // namespace relight
