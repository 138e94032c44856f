#include <gtest/gtest.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image.h"
#include "scene/shot.h"
#include "test_util.h"

namespace relight {
namespace {

constexpr float kDeg = kPi / 180.0f;

// A scene with a point light "key" and a spot "spot".
std::string scene_text() {
  return R"({ "camera": { "position": [0, 1, 3], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 16, "height": 12 },
    "geometry": [ { "shape": "quad", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ],
    "lights": [ { "name": "key", "type": "point", "position": [0, 1, 0], "intensity": 2 },
                { "name": "spot", "type": "spot", "position": [0, 2, 0], "direction": [0, -1, 0],
                  "intensity": 3, "coneAngle": 30 } ] })";
}

// A shot with `lights` as its rig and `extra` spliced into the top level.
std::string shot_text(const std::string& lights, const std::string& extra = "") {
  return R"({ "scene": "scene.json", "transfer": "x.xfer", "frames": { "start": 1, "end": 9 },
    "output": "out/f.####.exr", "lights": [ )" + lights + " ]" + extra + "}";
}

struct Loaded {
  Scene scene;
  Shot shot;
};

Loaded load(const test::TempDir& dir, const std::string& shot) {
  dir.write("scene.json", scene_text());
  Loaded l{load_scene(dir / "scene.json"), load_shot(dir.write("shot.json", shot))};
  bind_shot(l.shot, l.scene);
  return l;
}

void expect_shot_error(const test::TempDir& dir, const std::string& shot,
                       std::initializer_list<std::string> fragments) {
  try {
    load(dir, shot);
    FAIL() << "expected an error for " << shot;
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << msg << " lacks " << f;
  }
}

Curve keys(Interpolation in, std::vector<double> f, std::vector<float> v) {
  Curve c;
  c.interpolation = in;
  c.frames = std::move(f);
  for (float x : v) c.values.emplace_back(x, 0, 0);
  return c;
}

TEST(Curve, LinearAtAndBetweenKeys) {
  Curve c = keys(Interpolation::Linear, {1, 5, 9}, {0, 4, 2});
  EXPECT_FLOAT_EQ(c.evaluate(1).x, 0);
  EXPECT_FLOAT_EQ(c.evaluate(5).x, 4);
  EXPECT_FLOAT_EQ(c.evaluate(9).x, 2);
  EXPECT_FLOAT_EQ(c.evaluate(3).x, 2);
  EXPECT_FLOAT_EQ(c.evaluate(7).x, 3);
  EXPECT_FLOAT_EQ(c.evaluate(-10).x, 0);  // holds outside the keys
  EXPECT_FLOAT_EQ(c.evaluate(100).x, 2);
}

TEST(Curve, StepHoldsUntilTheNextKey) {
  Curve c = keys(Interpolation::Step, {1, 5}, {1, 0});
  EXPECT_FLOAT_EQ(c.evaluate(1).x, 1);
  EXPECT_FLOAT_EQ(c.evaluate(4.999).x, 1);
  EXPECT_FLOAT_EQ(c.evaluate(5).x, 0);
  EXPECT_FLOAT_EQ(c.evaluate(8).x, 0);
}

TEST(Curve, SmoothPassesThroughKeysEasesAtEndsAndIsC1) {
  Curve c = keys(Interpolation::Smooth, {0, 10}, {0, 10});
  // Two keys: ease in and out (smoothstep): 0, 10 at the keys, 5 in the middle, slow near ends.
  EXPECT_FLOAT_EQ(c.evaluate(0).x, 0);
  EXPECT_FLOAT_EQ(c.evaluate(10).x, 10);
  EXPECT_NEAR(c.evaluate(5).x, 5, 1e-5);
  EXPECT_NEAR(c.evaluate(1).x, 10 * (3 * 0.01f - 2 * 0.001f), 1e-4);
  // Three keys: Catmull-Rom interior tangent (p2 - p0) / (t2 - t0) = (0 - 0) / 8 at the middle
  // key, so the middle key is an extremum; continuous slope across it.
  Curve d = keys(Interpolation::Smooth, {0, 4, 8}, {0, 4, 0});
  EXPECT_FLOAT_EQ(d.evaluate(4).x, 4);
  float h = 1e-3f;
  float left = (d.evaluate(4).x - d.evaluate(4 - h).x) / h, right = (d.evaluate(4 + h).x - d.evaluate(4).x) / h;
  EXPECT_NEAR(left, right, 1e-2);
  EXPECT_NEAR(left, 0, 1e-2);
  // Non-uniform spacing: tangent at key 1 of (0,0) (1,1) (3,3) is (3 - 0) / 3 = 1; the curve
  // between keys 1 and 2 is then exactly linear with slope 1 except the eased last key.
  Curve e = keys(Interpolation::Smooth, {0, 1, 3}, {0, 1, 3});
  EXPECT_NEAR((e.evaluate(1 + h).x - e.evaluate(1).x) / h, 1, 1e-2);
}

TEST(FrameList, RangesStepsAndLists) {
  EXPECT_EQ(parse_frame_list("1-5"), (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(parse_frame_list("1-9x3"), (std::vector<int>{1, 4, 7}));
  EXPECT_EQ(parse_frame_list("1,5,9"), (std::vector<int>{1, 5, 9}));
  EXPECT_EQ(parse_frame_list("1-3,10-20x5,2"), (std::vector<int>{1, 2, 3, 10, 15, 20}));
  EXPECT_EQ(parse_frame_list("7"), (std::vector<int>{7}));
  EXPECT_EQ(parse_frame_list("-2-1"), (std::vector<int>{-2, -1, 0, 1}));
  // The longest list: a shot's most frames; one more is refused before it is expanded.
  EXPECT_EQ(parse_frame_list("1-1000000").size(), 1000000u);
  EXPECT_EQ(parse_frame_list("1-100000000x100").size(), 1000000u);
  for (const char* bad : {"", "a", "1-", "5-1", "1-5x0", "1,,2", "1-5x", "1.5", "3-4-5", "1-100000000",
                          "1-600000,600001-1200000"}) {
    try {
      parse_frame_list(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--frames"), std::string::npos) << e.what();
    }
  }
}

TEST(FramePattern, PaddingAndErrors) {
  EXPECT_EQ(expand_frame_pattern("out/f.####.exr", 7), "out/f.0007.exr");
  EXPECT_EQ(expand_frame_pattern("out/f.#.exr", 123), "out/f.123.exr");
  EXPECT_EQ(expand_frame_pattern("f_###.exr", -4), "f_-004.exr");
  EXPECT_THROW(check_frame_pattern("f.exr", "s.json", "output"), Error);
  EXPECT_THROW(check_frame_pattern("f.##.x.##.exr", "s.json", "output"), Error);
  check_frame_pattern("a/b.####.exr", "s.json", "output");
}

TEST(Shot, OverridesSceneLightsAndAddsNewOnes) {
  test::TempDir dir;
  auto l = load(dir, shot_text(R"(
    { "name": "key", "intensity": { "keys": [ { "frame": 1, "value": 2 }, { "frame": 9, "value": 0 } ] } },
    { "name": "spot", "target": { "keys": [ { "frame": 1, "value": [-1, 0, 0] }, { "frame": 9, "value": [1, 0, 0] } ],
                                  "interpolation": "linear" },
      "coneAngle": { "keys": [ { "frame": 1, "value": 20 }, { "frame": 9, "value": 40 } ] },
      "enabled": { "keys": [ { "frame": 1, "value": true }, { "frame": 8, "value": false } ] } },
    { "name": "rim", "type": "rect", "position": [0, 1, -1], "target": [0, 0, 0], "size": [0.5, 0.25],
      "temperature": 3200, "intensity": 4 })"));
  EXPECT_EQ(l.shot.scene, (dir / "scene.json").lexically_normal());
  EXPECT_EQ(l.shot.output, (dir / "out/f.####.exr").lexically_normal().string());
  auto f5 = l.shot.lights_at(l.scene, 5);
  ASSERT_EQ(f5.size(), 3u);
  EXPECT_FLOAT_EQ(f5[0].intensity, 1);              // halfway from 2 to 0
  EXPECT_EQ(f5[0].position.y, 1);                    // static parameters from the scene
  EXPECT_NEAR(f5[1].direction.x, 0, 1e-6);           // target halfway: straight down
  EXPECT_NEAR(f5[1].direction.y, -1, 1e-6);
  EXPECT_NEAR(f5[1].cone_angle, 30 * kDeg, 1e-6);
  EXPECT_FLOAT_EQ(f5[1].intensity, 3);
  EXPECT_TRUE(f5[1].enabled);
  EXPECT_FALSE(l.shot.lights_at(l.scene, 8)[1].enabled);  // step at frame 8
  EXPECT_EQ(f5[2].type, Light::Type::Rect);
  EXPECT_NEAR(length(f5[2].rect_u), 0.5f, 1e-6);
  EXPECT_NEAR(length(f5[2].rect_v), 0.25f, 1e-6);
  EXPECT_NEAR(dot(normalize(cross(f5[2].rect_u, f5[2].rect_v)), f5[2].direction), 1, 1e-5);
  Vec3 c = blackbody_rgb(3200);
  EXPECT_NEAR(f5[2].color.x, c.x, 1e-6);
  // Time keys: 24 fps by default, time 0 is frame.start.
  auto t = load(dir, shot_text(R"({ "name": "key", "exposure": { "keys": [ { "time": 0, "value": 0 },
      { "time": 0.25, "value": 6 } ] } })", R"(, "sceneLights": false)"));
  auto t4 = t.shot.lights_at(t.scene, 4);  // frame 4 = 3 / 24 s = 0.125 s: halfway
  ASSERT_EQ(t4.size(), 1u);                // sceneLights false: only the rig's
  EXPECT_FLOAT_EQ(t4[0].exposure, 3);
}

TEST(Shot, BadInputNamesTheKey) {
  test::TempDir dir;
  expect_shot_error(dir, shot_text(R"({ "name": "nobody", "intensity": 1 })"), {"shot.json", "lights[0].name", "nobody"});
  // The value's key comes before the frame it failed at: "lights 'key'.intensity at frame 1".
  expect_shot_error(dir, shot_text(R"({ "name": "key", "intensity": -1 })"), {"lights 'key'.intensity at frame 1"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "intensity": { "keys": [ { "frame": 1, "value": 1 },
      { "frame": 9, "value": -1 } ] } })"), {"frame 6", "intensity", "negative"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "exposure": { "keys": [ { "frame": 1, "value": 0 },
      { "frame": 9, "value": 400 } ] } })"), {"frame 3", "intensity", "1e+18"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "intensity": { "keys": [ { "frame": 5, "value": 1 },
      { "frame": 2, "value": 1 } ] } })"), {"lights[0].intensity.keys[1].frame", "increasing"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "enabled": { "keys": [ { "frame": 1, "value": true } ],
      "interpolation": "linear" } })"), {"interpolation", "step"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "intensity": { "keys": [], "interpolation": "cubic" } })"),
                    {"interpolation", "cubic"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "brightness": 1 })"), {"lights[0].brightness", "unknown key"});
  expect_shot_error(dir, shot_text(R"({ "name": "key" })", R"(, "shadingRate": "half")"), {"shot.json", "shadingRate", "half"});
  EXPECT_EQ(load(dir, shot_text(R"({ "name": "key" })", R"(, "shadingRate": "pixel")")).shot.shading_rate, ShadingRate::Pixel);
  expect_shot_error(dir, shot_text(R"({ "name": "key" })", R"(, "shadowMapSize": 32)"), {"shot.json", "shadowMapSize", "32", "[64, 4096]"});
  expect_shot_error(dir, shot_text(R"({ "name": "key" })", R"(, "shadowMapSize": 512.5)"), {"shot.json", "shadowMapSize", "integer"});
  EXPECT_EQ(load(dir, shot_text(R"({ "name": "key" })", R"(, "shadowMapSize": 512)")).shot.shadow_map_size, 512u);
  EXPECT_FALSE(load(dir, shot_text(R"({ "name": "key" })", "")).shot.shadow_map_size);
  EXPECT_FALSE(load(dir, shot_text(R"({ "name": "key" })")).shot.shading_rate.has_value());
  expect_shot_error(dir, shot_text(R"({ "name": "spot", "type": "point" })"), {"lights[0].type", "differs"});
  expect_shot_error(dir, shot_text(R"({ "name": "new", "type": "spot", "position": [0, 1, 0], "intensity": 1 })"),
                    {"lights[0].direction", "missing"});
  expect_shot_error(dir, shot_text(R"({ "name": "spot", "target": [0, 2, 0] })"), {"lights 'spot'.target at frame 1", "coincides"});
  // A target far enough away that the squared distance overflows a float still aims the light.
  const Loaded far = load(dir, shot_text(R"({ "name": "spot", "target": [0, -1e30, 0] })"));
  EXPECT_NEAR(far.shot.lights_at(far.scene, 1)[1].direction.y, -1.0f, 1e-6f);
  expect_shot_error(dir, shot_text(R"({ "name": "spot", "coneAngle": 120 })"), {"spot", "cone"});
  expect_shot_error(dir, shot_text("", R"(, "aovs": ["beauty", "specular"])"), {"aovs", "specular"});
  expect_shot_error(dir, R"({ "scene": "scene.json", "frames": { "start": 1, "end": 9 }, "output": "out/f.exr" })",
                    {"output", "'#'"});
  expect_shot_error(dir, R"({ "scene": "scene.json", "frames": { "start": 5, "end": 1 }, "output": "f.#.exr" })",
                    {"frames.end"});
  // A range too long to check on load (a typo): refused at once, not minutes of evaluation.
  expect_shot_error(dir, R"({ "scene": "scene.json", "frames": { "start": 1, "end": 100000000 }, "output": "f.#.exr" })",
                    {"frames.end", "100000000 frames", "1000000"});
  expect_shot_error(dir, shot_text(R"({ "name": "key", "temperature": { "keys": [ { "frame": 1, "value": 2000 },
      { "frame": 9, "value": 500 } ] } })"), {"temperature", "frame 7"});
  // The shot's exposure, as render --exposure: 2^500 made non-finite frames.
  expect_shot_error(dir, shot_text("", R"(, "exposure": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 9, "value": 500 } ] })"),
                    {"shot.json", "exposure at frame 3", "[-64, 64]"});
  expect_shot_error(dir, shot_text("", R"(, "exposure": -65)"), {"exposure at frame 1", "[-64, 64]"});
  EXPECT_EQ(load(dir, shot_text("", R"(, "exposure": 64)")).shot.exposure_at(5), 64.0f);
  expect_shot_error(dir, shot_text(R"({ "name": "key", "intensity": 1, "intensity": 2 })"), {"shot.json", "lights[0].intensity", "duplicate key"});
}

// A keyed environment intensity times the map's largest texel must stay in float.
TEST(Shot, EnvironmentTexelTimesKeyedIntensity) {
  test::TempDir dir;
  Image map(8, 4, {"R", "G", "B"});
  for (float& v : map.data) v = 1;
  map.data[7] = 1e10f;
  write_exr(dir / "env.exr", map, "lin_rec709");
  std::string scene = scene_text();
  scene.insert(scene.rfind('}'), R"(, "environment": { "file": "env.exr", "intensity": 1e-9 })");
  dir.write("scene.json", scene);
  Loaded l{load_scene(dir / "scene.json"),
           load_shot(dir.write("shot.json", shot_text("", R"(, "environment": { "intensity": { "keys": [ { "frame": 1, "value": 1 },
               { "frame": 9, "value": 1e9 } ] } })")))};
  try {
    bind_shot(l.shot, l.scene);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("environment.intensity at frame 2: the map's largest texel"), std::string::npos) << msg;
  }
}

// scene_text() with `environment` (the JSON object) added; its map env.exr written beside it.
Loaded load_with_environment(const test::TempDir& dir, const std::string& shot,
                             const std::string& environment = R"({ "file": "env.exr", "intensity": 2, "rotation": 30 })") {
  Image map(8, 4, {"R", "G", "B"});
  for (float& v : map.data) v = 0.5f;
  write_exr(dir / "env.exr", map, "lin_rec709");
  std::string scene = scene_text();
  scene.insert(scene.rfind('}'), R"(, "environment": )" + environment);
  dir.write("scene.json", scene);
  Loaded l{load_scene(dir / "scene.json"), load_shot(dir.write("shot.json", shot))};
  bind_shot(l.shot, l.scene);
  return l;
}

void expect_same(const Mat3& a, const Mat3& b) {
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.m[i][k], b.m[i][k], 1e-6) << "(" << i << ", " << k << ")";
}

TEST(Shot, EnvironmentKeysOverTheScenesOwn) {
  test::TempDir dir;
  // No "environment" in the shot: the scene's look (intensity 2, 30 degrees about +Y).
  auto plain = load_with_environment(dir, shot_text(""));
  const EnvironmentLook own = *plain.shot.environment_at(plain.scene, 3);
  EXPECT_TRUE(own.enabled);
  EXPECT_FLOAT_EQ(own.intensity, 2);
  EXPECT_FLOAT_EQ(own.exposure, 0);
  EXPECT_EQ(own.tint.x, 1);
  EXPECT_EQ(own.tint.y, 1);
  EXPECT_EQ(own.tint.z, 1);
  expect_same(own.rotation, plain.scene.environment->rotation_matrix());

  auto l = load_with_environment(dir, shot_text("", R"(, "environment": {
      "exposure": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 9, "value": 4 } ] },
      "tint": [1, 0.5, 0.25],
      "rotation": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 9, "value": 90 } ] },
      "enabled": { "keys": [ { "frame": 1, "value": true }, { "frame": 7, "value": false } ] } })"));
  const EnvironmentLook f5 = *l.shot.environment_at(l.scene, 5);
  EXPECT_FLOAT_EQ(f5.intensity, 2);  // not keyed: the scene's
  EXPECT_FLOAT_EQ(f5.exposure, 2);   // halfway from 0 to 4
  EXPECT_FLOAT_EQ(f5.tint.y, 0.5f);
  EXPECT_TRUE(f5.enabled);
  EXPECT_FALSE(l.shot.environment_at(l.scene, 7)->enabled);  // step at frame 7
  // 45 degrees about +Y at frame 5, in the scene's convention: as a scene "rotation": 45 (which
  // the shot's rotation replaces, not adds to).
  Environment e45;
  e45.rotation = 45 * kDeg;
  expect_same(f5.rotation, e45.rotation_matrix());
  expect_same(l.shot.environment_at(l.scene, 1)->rotation, Mat3::identity());

  // The general form: the axis (any length) fixed, the angle keyed, as the scene's axis form.
  auto a = load_with_environment(dir, shot_text("", R"(, "environment": { "intensity": 0.5,
      "rotation": { "axis": [2, 0, 0], "angle": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 9, "value": 80 } ] } } })"));
  auto ref = load_with_environment(dir, shot_text(""), R"({ "file": "env.exr", "rotation": { "axis": [1, 0, 0], "angle": 40 } })");
  const EnvironmentLook a5 = *a.shot.environment_at(a.scene, 5);
  EXPECT_FLOAT_EQ(a5.intensity, 0.5f);
  expect_same(a5.rotation, ref.scene.environment->rotation_matrix());

  // "file": another map for the whole shot, next to the shot file; read by bind_shot.
  Image other(6, 3, {"R", "G", "B", "A"});
  write_exr(dir / "other.exr", other, "lin_rec709");
  auto f = load_with_environment(dir, shot_text("", R"(, "environment": { "file": "other.exr" })"));
  EXPECT_EQ(f.shot.environment->file, (dir / "other.exr").lexically_normal());
  EXPECT_EQ(f.shot.environment->map.width, 6);
  EXPECT_EQ(f.shot.environment->map.channels, (std::vector<std::string>{"R", "G", "B"}));

  // A scene without an environment has no look.
  auto none = load(dir, shot_text(""));
  EXPECT_FALSE(none.shot.environment_at(none.scene, 1).has_value());
}

TEST(Shot, BadEnvironmentNamesTheKey) {
  test::TempDir dir;
  auto expect_error = [&](const std::string& env, std::initializer_list<std::string> fragments) {
    try {
      load_with_environment(dir, shot_text("", R"(, "environment": )" + env));
      ADD_FAILURE() << "accepted " << env;
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << msg << " lacks " << f;
    }
  };
  expect_error(R"({ "brightness": 2 })", {"shot.json", "environment.brightness", "unknown key"});
  expect_error(R"({ "intensity": "bright" })", {"shot.json", "environment.intensity", "number"});
  expect_error(R"({ "intensity": { "keys": [ { "frame": 1, "value": 1 }, { "frame": 9, "value": -1 } ] } })",
               {"shot.json", "environment.intensity at frame 6", "negative"});
  expect_error(R"({ "exposure": 200 })", {"environment.intensity at frame 1", "1e+18"});
  expect_error(R"({ "tint": [1, 1] })", {"environment.tint", "3 numbers"});
  expect_error(R"({ "tint": [1, -1, 1] })", {"environment.tint at frame 1", "negative"});
  expect_error(R"({ "enabled": 1 })", {"environment.enabled", "true or false"});
  expect_error(R"({ "enabled": { "keys": [ { "frame": 1, "value": true } ], "interpolation": "linear" } })",
               {"environment.enabled", "step"});
  expect_error(R"({ "rotation": "north" })", {"environment.rotation", "degrees about +Y"});
  expect_error(R"({ "rotation": { "angle": 30 } })", {"environment.rotation", "axis"});
  expect_error(R"({ "rotation": { "axis": [0, 0, 0], "angle": 30 } })", {"environment.rotation.axis", "zero"});
  expect_error(R"({ "rotation": { "axis": [0, 1, 0] } })", {"environment.rotation.angle", "missing"});
  expect_error(R"({ "rotation": { "axis": [0, 1, 0], "angle": 3, "speed": 1 } })", {"environment.rotation.speed", "unknown key"});
  expect_error(R"({ "rotation": { "keys": [ { "frame": 4, "value": 0 }, { "frame": 2, "value": 9 } ] } })",
               {"environment.rotation.keys[1].frame", "increasing"});
  expect_error(R"({ "file": "missing.exr" })", {"missing.exr"});
  expect_error(R"([1])", {"shot.json", "environment", "object"});
  // A shot environment over a scene without one: named at bind_shot.
  expect_shot_error(dir, shot_text("", R"(, "environment": { "intensity": 2 })"),
                    {"shot.json", "environment", "scene.json has no environment"});
}

TEST(Shot, DetectsShotFiles) {
  test::TempDir dir;
  EXPECT_TRUE(is_shot_file(dir.write("a.json", shot_text(""))));
  EXPECT_FALSE(is_shot_file(dir.write("scene.json", scene_text())));
  EXPECT_THROW(is_shot_file(dir.write("bad.json", "{ nope")), Error);  // not taken for a scene
  EXPECT_TRUE(is_shot_file(test::source_dir() + "/scenes/cornell_sweep.shot.json"));
}

}  // namespace
}  // namespace relight
