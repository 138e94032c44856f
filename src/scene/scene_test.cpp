#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>

#include "core/color.h"
#include "core/error.h"
#include "core/rng.h"
#include "scene/builder.h"
#include "scene/env_sampling.h"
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

// Texture wrap modes per axis: repeat (the period taken out before the texel coordinate),
// clamp to the edge texels, mirrored repeat (period 2: u and -u, 1 + u and 1 - u read alike).
TEST(SceneTexture, WrapModesRepeatClampAndMirror) {
  Texture t;
  t.width = 4, t.height = 1;
  t.texels = {Vec3(0), Vec3(1), Vec3(2), Vec3(3)};  // texel k's centre at u = (k + 0.5) / 4
  auto at = [&](float u) { return t.sample({u, 0.5f}).x; };
  EXPECT_FLOAT_EQ(at(1.125f), 0);   // repeat: texel 0's centre again
  EXPECT_FLOAT_EQ(at(-0.875f), 0);
  EXPECT_FLOAT_EQ(at(1.0f), 1.5f);  // between texels 3 and 0 (wrapped): (3 + 0) / 2
  t.wrap_s = Texture::Wrap::Clamp;
  EXPECT_FLOAT_EQ(at(1.5f), 3);
  EXPECT_FLOAT_EQ(at(-0.3f), 0);
  EXPECT_FLOAT_EQ(at(1.0f), 3);
  EXPECT_FLOAT_EQ(at(0.375f), 1);
  t.wrap_s = Texture::Wrap::Mirror;
  EXPECT_FLOAT_EQ(at(1.125f), 3);   // 1 + 1/8 reads as 1 - 1/8: texel 3's centre
  EXPECT_FLOAT_EQ(at(1.875f), 0);   // 2 - 1/8 reads as 1/8
  EXPECT_FLOAT_EQ(at(-0.125f), 0);  // -1/8 reads as 1/8
  EXPECT_FLOAT_EQ(at(-0.375f), 1);
  EXPECT_FLOAT_EQ(at(1.0f), 3);     // the edge: texel 3 and its mirror image
}

// An image whose header claims more pixels than this machine could hold (a corrupt or hostile
// file: here a PNG of 300000 x 300000 with no pixel data) is one error naming it and its size,
// as an environment map and as a texture, not an allocation failure blamed on the film.
TEST(SceneJson, AnImageTooLargeForMemoryIsAnErrorNamingIt) {
  test::TempDir dir;
  auto be32 = [](std::string& s, uint32_t x) {
    for (int k = 24; k >= 0; k -= 8) s += static_cast<char>((x >> k) & 0xff);
  };
  auto crc = [](const std::string& d) {
    uint32_t c = 0xffffffffu;
    for (unsigned char b : d) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
  };
  std::string png = "\x89PNG\r\n\x1a\n", ihdr = "IHDR";
  be32(ihdr, 300000), be32(ihdr, 300000);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bits, RGB
  be32(png, 13);
  png += ihdr;
  be32(png, crc(ihdr));
  const std::string idat = std::string("IDAT") + "\x78\x01";  // (a reader stops at the first IDAT)
  be32(png, 2), png += idat, be32(png, crc(idat));
  be32(png, 0), png += "IEND", be32(png, crc("IEND"));
  dir.write("huge.png", png);
  expect_error(dir.write("e.json", scene_json("", "", "", "", R"(, "environment": { "file": "huge.png" })")),
               {"huge.png", "300000x300000", "GiB", "more than this machine's"});
  const std::string textured = R"({ "camera": { "position": [0, 1, 3], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 8, "height": 8 }, "materials": { "t": { "baseColorTexture": "huge.png" } },
    "geometry": [ { "shape": "quad", "material": "t", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ],
    "lights": [ { "type": "point", "position": [0, 1, 0], "intensity": 1 } ] })";
  expect_error(dir.write("t.json", textured), {"huge.png", "300000x300000", "GiB"});
}

// The environment's look keys (as a shot's): radiance = intensity x 2^exposure x tint x map, none
// while off; bad values name the key.
TEST(SceneJson, EnvironmentLookKeys) {
  test::TempDir dir;
  Image env(4, 2, {"R", "G", "B"});
  for (int p = 0; p < 8; ++p) env.data[p * 3 + 0] = 1, env.data[p * 3 + 1] = 2, env.data[p * 3 + 2] = 3;
  write_exr(dir / "env.exr", env, "lin_rec709");
  auto with = [&](const std::string& keys) {
    return scene_json("", "", "", "", R"(, "environment": { "file": "env.exr", "intensity": 2)" + keys + " }");
  };
  Scene s = load_scene(dir.write("s.json", with(R"(, "exposure": -1, "tint": [1, 0.5, 0.25])")));
  ASSERT_TRUE(s.environment.has_value());
  EXPECT_TRUE(s.environment->enabled);
  const Vec3 l = s.environment->radiance(Vec3(0, 1, 0));
  EXPECT_FLOAT_EQ(l.x, 1);
  EXPECT_FLOAT_EQ(l.y, 1);
  EXPECT_FLOAT_EQ(l.z, 0.75f);
  Scene off = load_scene(dir.write("off.json", with(R"(, "enabled": false)")));
  EXPECT_FALSE(off.environment->enabled);
  EXPECT_EQ(max_component(off.environment->radiance(Vec3(0, 1, 0))), 0);
  // The defaults: radiance = intensity x map, as before.
  Scene plain = load_scene(dir.write("plain.json", with("")));
  EXPECT_EQ(plain.environment->exposure, 0);
  EXPECT_FLOAT_EQ(plain.environment->radiance(Vec3(0, 1, 0)).z, 6);
  expect_error(dir.write("a.json", with(R"(, "tint": [1, -0.5, 1])")), {"a.json", "environment.tint", "negative"});
  expect_error(dir.write("b.json", with(R"(, "tint": [1, 1])")), {"b.json", "environment.tint", "3 numbers"});
  expect_error(dir.write("c.json", with(R"(, "exposure": "up")")), {"c.json", "environment.exposure", "number"});
  expect_error(dir.write("d.json", with(R"(, "enabled": 1)")), {"d.json", "environment.enabled", "true or false"});
  expect_error(dir.write("e.json", with(R"(, "exposure": 100)")), {"e.json", "environment.exposure", "largest supported"});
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

// Face indices tinyobjloader does not check (a normal index past the vn count crashed; an index
// past int wrapped into range) are errors naming the file and line; messages are one line.
TEST(SceneErrors, ObjFaceIndices) {
  test::TempDir dir;
  const std::string quad = "v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nvn 0 1 0\nvt 0 0\n";
  const char* bad[][2] = {{"f 1//1 2//1 3//1000000\n", "line 7: 'f' normal index 1000000 is out of range"},
                          {"f 1//1 2//1 3//5\n", "'f' normal index 5"},
                          {"f 1/9 2/1 3/1\n", "texture coordinate index 9"},
                          {"f 1 2 99999999999999999999\n", "line 7: 'f' value '99999999999999999999'"},
                          {"f 1 2 -7\n", "vertex index -7 is out of range"},
                          {"f 0 1 2\n", "vertex index 0"},
                          {"f 1 2 5\n", "vertex index 5 is out of range"}};
  for (int k = 0; k < 7; ++k) {
    const std::string obj = "f" + std::to_string(k) + ".obj";
    dir.write(obj, quad + bad[k][0]);
    expect_error(dir.write("f" + std::to_string(k) + ".json", scene_json("", "", "", R"([ { "file": ")" + obj + R"(" } ])")),
                 {obj, bad[k][1]});
  }
  // A comment after the indices is a comment; a degenerate face is a one-line warning.
  dir.write("c.obj", quad + "f -4/1/1 2/1/1 3/1/1 4 # a comment\nf 1 2\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(load_scene(dir.write("c.json", scene_json("", "", "", R"([ { "file": "c.obj" } ])"))).triangles.size(), 2u);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find("c.obj: Degenerated face found\n"), std::string::npos) << err;
}

// What Blender and Windows tools write: a UTF-8 BOM (OBJ and MTL), `mtllib` naming a file with
// a blank, and `Kd 0.5` (the MTL spec: g and b default to r); MTL Pr/Pm outside [0, 1] refused.
TEST(SceneJson, ObjAndMtlAsExportersWriteThem) {
  test::TempDir dir;
  const std::string json = dir.write("s.json", scene_json("", "", "", R"([ { "file": "m.obj" } ])"));
  dir.write("my mats.mtl", "\xEF\xBB\xBFnewmtl red\nKd 0.5\nKs 0.25\n");
  dir.write("m.obj", "\xEF\xBB\xBFmtllib my mats.mtl\nv -1 0 -1\nv -1 0 1\nv 1 0 1\nusemtl red\nf 1 2 3\n");
  testing::internal::CaptureStderr();
  Scene s = load_scene(json);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "");
  ASSERT_EQ(s.triangles.size(), 1u);
  const Material& m = s.materials[s.triangles[0].material];
  EXPECT_EQ(m.name, "red");
  EXPECT_EQ(m.base_color.x, 0.5f);
  EXPECT_EQ(m.base_color.y, 0.5f);
  EXPECT_EQ(m.base_color.z, 0.5f);
  EXPECT_EQ(m.specular, 1.0f);
  dir.write("my mats.mtl", "newmtl red\nKd 0.5\nPr 7\n");
  expect_error(json, {"my mats.mtl", "line 3: 'Pr' value '7' must be in [0, 1]"});
  dir.write("my mats.mtl", "newmtl red\nKd 0.5\nPm -0.5\n");
  expect_error(json, {"my mats.mtl", "line 3: 'Pm' value '-0.5'"});
  // A missing library: one warning line, the default material.
  dir.write("m.obj", "mtllib gone.mtl\nv -1 0 -1\nv -1 0 1\nv 1 0 1\nusemtl red\nf 1 2 3\n");
  testing::internal::CaptureStderr();
  load_scene(json);
  const std::string warned = testing::internal::GetCapturedStderr();
  EXPECT_NE(warned.find("material library 'gone.mtl' not found"), std::string::npos) << warned;
  EXPECT_EQ(std::count(warned.begin(), warned.end(), '\n'), 2) << warned;  // and tinyobj's usemtl line
}

// A grey + alpha texture is grey (its alpha was read as green); RGBA is read unassociated (OIIO
// premultiplied it, darkening the colour where alpha < 1), the alpha ignored with a warning.
TEST(SceneJson, TextureAlphaIsIgnored) {
  test::TempDir dir;
  auto png = [&](const std::string& name, int channels, const std::vector<uint8_t>& px) {
    auto out = OIIO::ImageOutput::create((dir / name).string());
    OIIO::ImageSpec spec(1, 1, channels, OIIO::TypeDesc::UINT8);
    if (channels == 2 || channels == 4) spec.alpha_channel = channels - 1;
    spec.attribute("oiio:UnassociatedAlpha", 1);  // the bytes as given (PNG's alpha is straight)
    ASSERT_TRUE(out->open((dir / name).string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  };
  png("la.png", 2, {128, 64});
  png("rgba.png", 4, {128, 255, 0, 128});
  testing::internal::CaptureStderr();
  const Texture la = detail::load_texture_file((dir / "la.png").string());
  const Texture rgba = detail::load_texture_file((dir / "rgba.png").string());
  const std::string err = testing::internal::GetCapturedStderr();
  const float g = srgb_to_linear(128 / 255.0f);
  ASSERT_EQ(la.texels.size(), 1u);
  EXPECT_NEAR(la.texels[0].x, g, 1e-4);
  EXPECT_NEAR(la.texels[0].y, g, 1e-4);
  EXPECT_NEAR(la.texels[0].z, g, 1e-4);
  EXPECT_NEAR(rgba.texels[0].x, g, 1e-4);
  EXPECT_NEAR(rgba.texels[0].y, 1.0f, 1e-4);
  EXPECT_NEAR(rgba.texels[0].z, 0.0f, 1e-4);
  EXPECT_NE(err.find("la.png: the texture's alpha channel is ignored"), std::string::npos) << err;
  EXPECT_NE(err.find("rgba.png: the texture's alpha channel is ignored"), std::string::npos) << err;
}

// Silent mistakes of the scene JSON refused, naming the key: a key given twice (nlohmann kept the
// last), two lights of one name (a shot binds one), a mesh index past uint32 (it wrapped), a
// matrix's bottom row (ignored), a zero camera matrix; a UTF-8 BOM is accepted.
TEST(SceneErrors, SilentJsonMistakes) {
  test::TempDir dir;
  expect_error(dir.write("a.json", scene_json("", "", R"({ "type": "point", "position": [0, 1, 0], "intensity": 5, "intensity": 5000 })")),
               {"a.json", "lights[0].intensity", "duplicate key"});
  expect_error(dir.write("b.json", scene_json("40, \"fov\": 50")), {"b.json", "camera.fov", "duplicate key"});
  expect_error(dir.write("c.json", scene_json("", "", R"({ "name": "a", "type": "point", "position": [0, 1, 0], "intensity": 1 },
      { "name": "a", "type": "point", "position": [0, 2, 0], "intensity": 1 })")),
               {"c.json", "lights[1].name", "'a'", "lights[0]"});
  expect_error(dir.write("d.json", scene_json("", "", "", R"([ { "shape": "mesh",
      "positions": [[0,0,0],[1,0,0],[0,0,1]], "indices": [0, 1, 4294967298] } ])")),
               {"d.json", "geometry[0].indices[2]", "4294967298", "out of range"});
  const std::string quad = R"("shape": "quad", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]])";
  for (const char* row : {"0, 0, 0, 2", "0, 0, 0, 0", "0, 0.5, 0, 1"})
    expect_error(dir.write("e.json", scene_json("", "", "", "[ { " + quad + R"(, "transform": { "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, )" +
                                                              row + "] } } ]")),
                 {"e.json", "geometry[0].transform.matrix", "bottom row"});
  EXPECT_EQ(load_scene(dir.write("f.json", "\xEF\xBB\xBF" + scene_json())).triangles.size(), 2u);
  // A rect light too large for area sampling (1e8: a near point got 1e-7 of its light).
  expect_error(dir.write("g.json", scene_json("", "", R"({ "type": "rect", "position": [0, 2, 0], "target": [0, 0, 0],
      "size": [1e8, 1e8], "intensity": 1 })")), {"g.json", "lights[0].size", "1e+08", "1e+06"});
}

// A camera matrix's axes are directions: a scaled matrix (exporters write matrix_world) is the
// unscaled camera; a zero axis is refused naming camera.matrix.
TEST(SceneJson, ScaledCameraMatrixIsTheUnscaledCamera) {
  test::TempDir dir;
  auto with_matrix = [&](const std::string& name, const std::string& m) {
    std::string text = scene_json("45");
    const std::string aim = R"("position": [0, 1, 3], "target": [0, 0, 0], )";
    text.replace(text.find(aim), aim.size(), R"("matrix": [)" + m + "], ");
    return dir.write(name, text);
  };
  const Scene unit = load_scene(with_matrix("u.json", "1, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 1, 4, 0, 0, 0, 1"));
  for (const char* m : {"1, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 3, 4, 0, 0, 0, 1", "100, 0, 0, 0, 0, 100, 0, 0.5, 0, 0, 100, 4, 0, 0, 0, 1",
                        "1, 0, 0, 0, 0, 1e-30, 0, 0.5, 0, 0, 1e-30, 4, 0, 0, 0, 1"}) {
    const Scene s = load_scene(with_matrix("s.json", m));
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(s.camera.forward[c], unit.camera.forward[c], 1e-6) << m;
      EXPECT_NEAR(s.camera.up[c], unit.camera.up[c], 1e-6) << m;
      EXPECT_NEAR(s.camera.right[c], unit.camera.right[c], 1e-6) << m;
      EXPECT_NEAR(s.camera.position[c], unit.camera.position[c], 1e-6) << m;
    }
  }
  expect_error(with_matrix("z.json", "0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1"), {"z.json", "camera.matrix", "zero"});
  expect_error(with_matrix("p.json", "1, 0, 0, 0, 0, 0, 0, 0.5, 0, 1, 1, 4, 0, 0, 0, 1"), {"p.json", "camera.matrix", "parallel"});
}

// The map's largest texel x intensity must stay in float (each alone was accepted: Inf images).
TEST(SceneErrors, EnvironmentTexelTimesIntensity) {
  test::TempDir dir;
  Image map(4, 2, {"R", "G", "B"});
  for (float& v : map.data) v = 1;
  map.data[5] = 1e30f;
  write_exr(dir / "env.exr", map, "lin_rec709");
  expect_error(dir.write("a.json", scene_json("", "", "", "", R"(, "environment": { "file": "env.exr", "intensity": 1e18 })")),
               {"a.json", "environment.intensity", "largest texel", "1e+48"});
  expect_error(dir.write("b.json", scene_json("", "", "", "", R"(, "environment": { "file": "env.exr", "exposure": 1 })")),
               {"b.json", "environment.exposure", "largest texel"});
  EXPECT_TRUE(load_scene(dir.write("c.json", scene_json("", "", "", "", R"(, "environment": { "file": "env.exr", "intensity": 1e-13 })")))
                  .environment.has_value());
}

// An 8-bit panorama (PNG) is display-referred and sRGB-encoded: decoded to linear, not read as
// if its values were radiance.
TEST(Scene, EightBitEnvironmentMapsAreDecodedFromSrgb) {
  test::TempDir dir;
  const std::string png = (dir / "env.png").string();
  {
    std::vector<uint8_t> px(8 * 4 * 3, 128);
    auto out = OIIO::ImageOutput::create(png);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(png, OIIO::ImageSpec(8, 4, 3, OIIO::TypeDesc::UINT8)));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
    out->close();
  }
  const Image map = detail::load_environment_map(png);
  ASSERT_EQ(map.nc(), 3);
  EXPECT_NEAR(map.data[0], srgb_to_linear(128.0f / 255.0f), 1e-5);
  EXPECT_NEAR(map.data[0], 0.2159, 1e-3);
  // An EXR keeps its values.
  Image hdr(8, 4, {"R", "G", "B"});
  for (float& v : hdr.data) v = 0.5f;
  write_exr(dir / "env.exr", hdr, "lin_rec709");
  EXPECT_EQ(detail::load_environment_map((dir / "env.exr").string()).data[0], 0.5f);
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


// Environment rotation and sampling -----------------------------------------------------------

// A map whose texels all differ (so a lookup in the wrong texel shows), with a black row, a
// bright texel and luminances over four decades.
Image varied_map(int w, int h) {
  Image m(w, h, {"R", "G", "B"});
  Rng rng(17, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float k = y == h / 3 ? 0.0f : std::pow(10.0f, 2 * rng.uniform() - 1);
      m.at(x, y, 0) = k * (0.5f + rng.uniform()), m.at(x, y, 1) = k * (0.5f + rng.uniform());
      m.at(x, y, 2) = k * (0.5f + rng.uniform());
    }
  m.at(w / 4, h / 2, 0) = 500, m.at(w / 4, h / 2, 1) = 400, m.at(w / 4, h / 2, 2) = 300;
  return m;
}

Environment env_from_json(const test::TempDir& dir, const Image& map, const std::string& rotation) {
  write_exr(dir / "env.exr", map, "lin_rec709");
  const std::string extra = R"(, "environment": { "file": "env.exr", "intensity": 1.5)" +
                            (rotation.empty() ? std::string() : R"(, "rotation": )" + rotation) + " }";
  Scene s = load_scene(dir.write("s.json", scene_json("", "", "", "", extra)));
  EXPECT_TRUE(s.environment.has_value());
  return *s.environment;
}

Vec3 random_unit(Rng& rng) {
  const float z = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform();
  const float r = std::sqrt(std::max(0.0f, 1 - z * z));
  return Vec3(r * std::cos(phi), z, r * std::sin(phi));
}

// Of `n` random directions, how many read a different radiance from the two functions (a
// direction on a texel border may fall either side by rounding: a handful in 10^4).
template <class A, class B>
int radiance_mismatches(A a, B b, int n) {
  Rng rng(5, 9);
  int bad = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 d = random_unit(rng);
    const Vec3 la = a(d), lb = b(d);
    if (la.x != lb.x || la.y != lb.y || la.z != lb.z) ++bad;
  }
  return bad;
}

// Resampled HDR maps ring slightly below zero beside bright sources (Debian's blender-data maps
// do): clamped to 0. A clearly negative value (here a normals-like -0.5) is refused.
TEST(EnvironmentMap, SlightlyNegativeTexelsAreClampedAndOthersRefused) {
  test::TempDir dir;
  Image map(8, 4, {"R", "G", "B"});
  for (float& v : map.data) v = 1;
  map.at(2, 1, 0) = 5000, map.at(3, 1, 1) = -0.003f;
  write_exr(dir / "ring.exr", map, "lin_rec709");
  const Image loaded = detail::load_environment_map((dir / "ring.exr").string());
  EXPECT_EQ(loaded.at(3, 1, 1), 0.0f);
  EXPECT_EQ(loaded.at(2, 1, 0), 5000.0f);
  map.at(3, 1, 1) = -0.5f, map.at(2, 1, 0) = 1;
  write_exr(dir / "bad.exr", map, "lin_rec709");
  try {
    detail::load_environment_map((dir / "bad.exr").string());
    ADD_FAILURE() << "a map with -0.5 loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.exr: environment map has a negative value at (3, 1)"), std::string::npos)
        << e.what();
  }
}

TEST(EnvironmentRotation, AxisAngleAboutYIsTheLegacyForm) {
  test::TempDir dir;
  const Image map = varied_map(64, 32);
  const Environment legacy = env_from_json(dir, map, "30");
  const Environment general = env_from_json(dir, map, R"({ "axis": [0, 2, 0], "angle": 30 })");
  const Environment none = env_from_json(dir, map, "");
  EXPECT_FLOAT_EQ(legacy.rotation, 30 * kPi / 180);
  const Mat3 a = legacy.rotation_matrix(), b = general.rotation_matrix();
  // sh::environment_rotation(r): R_y(−r), rows (c, 0, −s), (0, 1, 0), (s, 0, c).
  const float c = std::cos(legacy.rotation), sn = std::sin(legacy.rotation);
  const float expected[3][3] = {{c, 0, -sn}, {0, 1, 0}, {sn, 0, c}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(a.m[i][j], expected[i][j], 1e-6f) << i << j;
      EXPECT_NEAR(b.m[i][j], expected[i][j], 1e-6f) << i << j;
    }
  const int n = 20000;
  EXPECT_LE(radiance_mismatches([&](Vec3 d) { return legacy.radiance(d); },
                                [&](Vec3 d) { return general.radiance(d); }, n), n / 1000);
  // ... and both differ from the unrotated map almost everywhere.
  EXPECT_GT(radiance_mismatches([&](Vec3 d) { return legacy.radiance(d); },
                                [&](Vec3 d) { return none.radiance(d); }, n), n / 2);
}

// radiance(ω) = intensity · map(Rᵀω): the rotated environment at ω is the unrotated one at Rᵀω,
// and R turns by −angle about the axis (the map is read at ω turned by +angle).
TEST(EnvironmentRotation, RotatedMapIsTheMapAtTheInverseRotatedDirection) {
  test::TempDir dir;
  const Image map = varied_map(64, 32);
  const Environment none = env_from_json(dir, map, "");
  const Environment rotated = env_from_json(dir, map, R"({ "axis": [1, 2, -0.5], "angle": 70 })");
  const Environment both = env_from_json(dir, map, R"({ "axis": [-0.3, 0.2, 1], "angle": -125 })");
  for (const Environment* e : {&rotated, &both}) {
    const Mat3 r = e->rotation_matrix();
    const int n = 20000;
    EXPECT_LE(radiance_mismatches([&](Vec3 d) { return e->radiance(d); },
                                  [&](Vec3 d) { return none.radiance(r.transpose_times(d)); }, n), n / 1000);
    // R is a proper rotation.
    const Mat3 i = r * r.transpose();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(i.m[a][b], a == b ? 1.0f : 0.0f, 1e-5f);
    // map_direction inverts map_uv.
    Rng rng(2, 2);
    for (int k = 0; k < 100; ++k) {
      const Vec3 d = random_unit(rng);
      const Vec2 uv = e->map_uv(d);
      const Vec3 back = e->map_direction(uv.x, std::cos(uv.y * kPi));
      EXPECT_NEAR(length(back - d), 0, 1e-4f);
    }
  }
  // The sense: the axis stays put, and a vector perpendicular to it turns by −70° about it.
  const Mat3 r = rotated.rotation_matrix();
  const Vec3 axis = normalize(Vec3(1, 2, -0.5f));
  EXPECT_NEAR(length(r * axis - axis), 0, 1e-5f);
  const Vec3 v = normalize(cross(axis, Vec3(0, 0, 1))), rv = r * v;
  EXPECT_NEAR(dot(v, rv), std::cos(70 * kPi / 180), 1e-5f);
  EXPECT_NEAR(dot(cross(v, rv), axis), -std::sin(70 * kPi / 180), 1e-5f);
}

TEST(EnvironmentRotation, BadValuesNameTheFileAndKey) {
  test::TempDir dir;
  write_exr(dir / "env.exr", varied_map(8, 4), "lin_rec709");
  auto with = [&](const std::string& rotation) {
    return dir.write("s.json", scene_json("", "", "", "",
        R"(, "environment": { "file": "env.exr", "rotation": )" + rotation + " }"));
  };
  expect_error(with(R"({ "axis": [0, 0, 0], "angle": 10 })"), {"s.json", "environment.rotation.axis", "zero"});
  expect_error(with(R"({ "axis": [0, 1], "angle": 10 })"), {"s.json", "environment.rotation.axis", "3 numbers"});
  expect_error(with(R"({ "axis": [0, "up", 0], "angle": 10 })"), {"s.json", "environment.rotation.axis[1]", "number"});
  expect_error(with(R"({ "axis": [0, 1, 0], "angle": "ten" })"), {"s.json", "environment.rotation.angle", "number"});
  expect_error(with(R"({ "axis": [0, 1, 0] })"), {"s.json", "environment.rotation.angle", "missing"});
  expect_error(with(R"({ "axis": [0, 1, 0], "angle": 10, "order": "xyz" })"), {"s.json", "environment.rotation.order", "unknown key"});
  expect_error(with(R"("30")"), {"s.json", "environment.rotation", "must be a number"});
  expect_error(with(R"([0, 30, 0])"), {"s.json", "environment.rotation", "must be a number"});
}

// The exact probability of texel (x, y) under a luminance × solid-angle distribution, computed
// here from the map alone.
std::vector<double> texel_probabilities(const Image& map) {
  std::vector<double> p(static_cast<size_t>(map.width) * map.height);
  double sum = 0;
  for (int y = 0; y < map.height; ++y) {
    const double omega = 2 * M_PI / map.width * (std::cos(M_PI * y / map.height) - std::cos(M_PI * (y + 1) / map.height));
    for (int x = 0; x < map.width; ++x) {
      const double l = 0.2126 * map.at(x, y, 0) + 0.7152 * map.at(x, y, 1) + 0.0722 * map.at(x, y, 2);
      sum += p[static_cast<size_t>(y) * map.width + x] = l * omega;
    }
  }
  for (double& v : p) v /= sum;
  return p;
}

TEST(EnvironmentSampling, PdfIntegratesToOneAndIsProportionalToLuminance) {
  test::TempDir dir;
  const Image map = varied_map(24, 12);
  const Environment env = env_from_json(dir, map, R"({ "axis": [0.4, 1, 0.3], "angle": 50 })");
  const EnvSampler sampler(env);
  ASSERT_TRUE(sampler.valid());
  // Midpoint rule on a world-space grid uniform in (z, φ) (uniform in solid angle), not aligned
  // with the rotated texels.
  const int nz = 1500, nphi = 3000;
  double integral = 0;
  for (int i = 0; i < nz; ++i)
    for (int j = 0; j < nphi; ++j) {
      const float z = -1 + 2 * (i + 0.5f) / nz, phi = 2 * kPi * (j + 0.5f) / nphi;
      const float r = std::sqrt(std::max(0.0f, 1 - z * z));
      integral += sampler.pdf(Vec3(r * std::cos(phi), z, r * std::sin(phi)));
    }
  integral *= 4 * M_PI / (double(nz) * nphi);
  std::printf("environment pdf over the sphere (%dx%d midpoint): %.6f\n", nz, nphi, integral);
  EXPECT_NEAR(integral, 1.0, 2e-3);
  // pdf = luminance / Σ luminance·Ω at every texel centre, computed from the map here.
  const std::vector<double> p = texel_probabilities(map);
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      const double c0 = std::cos(M_PI * y / map.height), c1 = std::cos(M_PI * (y + 1) / map.height);
      const double omega = 2 * M_PI / map.width * (c0 - c1);
      const Vec3 d = env.map_direction((x + 0.5f) / map.width, static_cast<float>(0.5 * (c0 + c1)));
      EXPECT_NEAR(sampler.pdf(d), p[static_cast<size_t>(y) * map.width + x] / omega,
                  1e-4 * p[static_cast<size_t>(y) * map.width + x] / omega + 1e-9) << x << "," << y;
    }
  // A black map has nothing to sample.
  Environment black = env;
  std::fill(black.image.data.begin(), black.image.data.end(), 0.0f);
  const EnvSampler none(black);
  EXPECT_FALSE(none.valid());
  EXPECT_FALSE(none.sample(0.3f, 0.6f).valid);
  EXPECT_EQ(none.pdf(Vec3(0, 1, 0)), 0.0f);
}

// Samples land in texels as often as the map's luminance × solid angle says (Pearson's χ²), and
// each sample's pdf and radiance are pdf() and radiance() at its direction.
TEST(EnvironmentSampling, SamplesFollowThePdf) {
  test::TempDir dir;
  const Image map = varied_map(16, 8);
  const Environment env = env_from_json(dir, map, R"({ "axis": [1, 0.5, 0], "angle": -40 })");
  const EnvSampler sampler(env);
  const std::vector<double> p = texel_probabilities(map);
  std::vector<double> counts(p.size(), 0);
  const int n = 400000;
  int pdf_mismatch = 0, radiance_mismatch = 0;
  Rng rng(8, 1);
  for (int i = 0; i < n; ++i) {
    const EnvSample s = sampler.sample(rng.uniform(), rng.uniform());
    ASSERT_TRUE(s.valid);
    EXPECT_NEAR(length(s.wi), 1.0f, 1e-5f);
    const Vec2 uv = env.map_uv(s.wi);
    counts[static_cast<size_t>(uv.y * map.height) * map.width + static_cast<size_t>(uv.x * map.width)] += 1;
    if (std::fabs(sampler.pdf(s.wi) - s.pdf) > 1e-5f * s.pdf) ++pdf_mismatch;
    const Vec3 l = env.radiance(s.wi);
    if (l.x != s.radiance.x || l.y != s.radiance.y || l.z != s.radiance.z) ++radiance_mismatch;
  }
  double chi2 = 0;
  int bins = 0;
  for (size_t k = 0; k < p.size(); ++k) {
    const double expected = n * p[k];
    if (expected < 5) {
      EXPECT_LT(counts[k], 5 + 10 * expected) << "texel " << k;  // (the black row: none)
      continue;
    }
    chi2 += (counts[k] - expected) * (counts[k] - expected) / expected;
    ++bins;
  }
  const double dof = bins - 1;
  std::printf("environment sampling: chi2 %.1f over %d texels (dof %.0f); pdf mismatches %d, radiance %d of %d\n",
              chi2, bins, dof, pdf_mismatch, radiance_mismatch, n);
  EXPECT_LT(chi2, dof + 5 * std::sqrt(2 * dof));
  EXPECT_LE(pdf_mismatch, n / 10000);
  EXPECT_LE(radiance_mismatch, n / 10000);
}

// A progressive refine's passes (rect_pass_step, rect_pass_stratum): for every side and pass
// size that divides it, the step^2 passes of (side / step)^2 strata cover every stratum of the
// side x side grid once, each pass has a stratum in every step x step block (spread over the
// whole light), and step 1 is the grid in order; sizes that do not divide, or are not smaller,
// refine nothing.
TEST(RectPasses, PassesPartitionTheGridAndSpreadOverTheLight) {
  EXPECT_EQ(rect_pass_step(16, 4), 2);
  EXPECT_EQ(rect_pass_step(16, 1), 4);
  EXPECT_EQ(rect_pass_step(36, 4), 3);
  EXPECT_EQ(rect_pass_step(36, 9), 2);
  EXPECT_EQ(rect_pass_step(16, 16), 1);
  EXPECT_EQ(rect_pass_step(16, 64), 1);
  EXPECT_EQ(rect_pass_step(16, 9), 1);   // (3 does not divide 4)
  EXPECT_EQ(rect_pass_step(16, 0), 1);
  EXPECT_EQ(rect_pass_step(4, 4), 1);
  for (uint32_t side : {1u, 2u, 4u, 6u, 8u, 12u})
    for (uint32_t step = 1; step <= side; ++step) {
      if (side % step) continue;
      SCOPED_TRACE("side " + std::to_string(side) + ", step " + std::to_string(step));
      const uint32_t m = side / step;
      std::vector<int> seen(side * side, 0);
      for (uint32_t pass = 0; pass < step * step; ++pass) {
        std::vector<int> block(m * m, 0);
        for (uint32_t s = 0; s < m * m; ++s) {
          const uint32_t k = rect_pass_stratum(s, side, step, pass);
          ASSERT_LT(k, side * side);
          ++seen[k];
          EXPECT_EQ(k % side % step, pass % step);
          EXPECT_EQ(k / side % step, pass / step);
          ++block[(k / side / step) * m + k % side / step];
          if (step == 1) {
            EXPECT_EQ(k, s);
          }
        }
        for (int b : block) EXPECT_EQ(b, 1) << "pass " << pass << ": one stratum a block";
      }
      for (int n : seen) EXPECT_EQ(n, 1);
    }
  // The running mean of equal passes' means is their mean.
  const Vec3 a(1, 2, 3), b(3, 2, 1), c(2, 8, 5);
  Vec3 mean = a;
  mean = refine_mean(mean, b, 1);
  mean = refine_mean(mean, c, 2);
  EXPECT_NEAR(mean.x, 2.0f, 1e-6f);
  EXPECT_NEAR(mean.y, 4.0f, 1e-6f);
  EXPECT_NEAR(mean.z, 3.0f, 1e-6f);
}

}  // namespace
}  // namespace relight
