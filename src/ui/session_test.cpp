// The interactive session's model (src/ui/session.h, replay.h) and the scene format's lights
// (src/scene/light_json.h).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>

#include "core/color.h"
#include "core/error.h"
#include "scene/light_json.h"
#include "scene/scene.h"
#include "scene/shot.h"
#include "test_util.h"
#include "ui/replay.h"
#include "ui/session.h"

namespace relight::ui {
namespace {

using nlohmann::json;
constexpr float kDeg = kPi / 180.0f;

// One light of each type; the spot is aimed with a target and coloured by temperature.
const char* kScene = R"({
  "camera": { "position": [0, 1, 4], "target": [0, 0.5, 0], "fov": 40 },
  "film": { "width": 32, "height": 24 },
  "materials": { "grey": { "baseColor": [0.5, 0.5, 0.5], "specular": 0 } },
  "geometry": [ { "shape": "box", "min": [-1, 0, -1], "max": [1, 2, 1], "material": "grey" } ],
  "lights": [
    { "name": "key", "type": "spot", "position": [0.5, 1.5, 0.5], "target": [0, 0, 0], "coneAngle": 30,
      "softness": 0.25, "temperature": 3200, "intensity": 2 },
    { "name": "fill", "type": "point", "position": [-0.5, 1, 0.3], "intensity": 0.5, "color": [0.9, 0.95, 1] },
    { "name": "sun", "type": "directional", "direction": [0.2, -1, 0.1], "intensity": 1.5, "enabled": false },
    { "name": "soft", "type": "rect", "position": [0, 1.9, 0], "direction": [0, -1, 0], "size": [0.4, 0.3],
      "intensity": 5, "shadows": false }
  ]
})";

// A shot over kScene (as s.json): the key's target and intensity animated, the fill's
// intensity constant, a rect light of the shot's own.
const char* kShot = R"({
  "scene": "s.json",
  "frames": { "start": 1, "end": 24 },
  "output": "out/s.####.exr",
  "lights": [
    { "name": "key",
      "target": { "keys": [ { "frame": 1, "value": [0, 0, 0] }, { "frame": 24, "value": [0.5, 0, 0] } ] },
      "intensity": { "keys": [ { "frame": 1, "value": 2 }, { "time": 0.5, "value": 1.5 }, { "frame": 24, "value": 1 } ] } },
    { "name": "fill", "intensity": 0.5 },
    { "name": "kicker", "type": "rect", "position": [0.8, 1, 0.8], "target": [0, 0.5, 0], "size": [0.2, 0.2],
      "temperature": 6500, "intensity": 3 }
  ]
})";

uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

// Bit for bit (not only ==: -0 and 0 differ).
::testing::AssertionResult bit_equal(const Light& a, const Light& b) {
  auto v = [](const Vec3& x, const Vec3& y) { return bits(x.x) == bits(y.x) && bits(x.y) == bits(y.y) && bits(x.z) == bits(y.z); };
  if (a.name != b.name || a.type != b.type || !v(a.position, b.position) || !v(a.direction, b.direction) ||
      !v(a.color, b.color) || bits(a.intensity) != bits(b.intensity) || bits(a.exposure) != bits(b.exposure) ||
      bits(a.cone_angle) != bits(b.cone_angle) || bits(a.softness) != bits(b.softness) || !v(a.rect_u, b.rect_u) ||
      !v(a.rect_v, b.rect_v) || a.enabled != b.enabled || a.shadows != b.shadows)
    return ::testing::AssertionFailure() << "lights '" << a.name << "' and '" << b.name << "' differ";
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult bit_equal(const std::vector<Light>& a, const std::vector<Light>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << a.size() << " lights, not " << b.size();
  for (size_t i = 0; i < a.size(); ++i)
    if (auto r = bit_equal(a[i], b[i]); !r) return r << " (light " << i << ")";
  return ::testing::AssertionSuccess();
}

std::vector<Light> rig(const Session& s) {
  std::vector<Light> out;
  for (const SessionLight& e : s.lights()) out.push_back(e.light);
  return out;
}

// Runs `f`, expecting an Error whose one-line message holds every fragment.
template <class F>
void expect_error(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    for (const std::string& frag : fragments) EXPECT_NE(msg.find(frag), std::string::npos) << msg << "\n  lacks: " << frag;
  }
}

json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

struct Fixture {
  test::TempDir& dir;
  std::string scene_path;
  Scene scene;
  explicit Fixture(test::TempDir& d) : dir(d), scene_path(d.write("s.json", kScene)), scene(load_scene(scene_path)) {}
};

// ---- light_json --------------------------------------------------------------------------

TEST(LightJson, EveryTypeReadsBackAsWritten) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("s.json", kScene));
  std::vector<Light> lights = s.lights;
  // And lights made by hand, with values a file would not round (directions off the axes,
  // cone angles in radians that are no round number of degrees).
  Light spot;
  spot.name = "odd";
  spot.type = Light::Type::Spot;
  spot.position = Vec3(0.1234567f, -3.5f, 1e-3f);
  spot.direction = normalize(Vec3(0.3f, -0.7f, 0.2f));
  spot.cone_angle = 0.4f;
  spot.softness = 0.3f;
  spot.color = Vec3(0.1f, 0.2f, 0.7f);
  spot.intensity = 123.456f;
  spot.exposure = -1.5f;
  spot.shadows = false;
  lights.push_back(spot);
  Light rect = s.lights[3];
  rect.name = "tilted";
  rect.direction = normalize(Vec3(0.5f, -1, 0.25f));
  const Vec3 u = normalize(cross(Vec3(0, 1, 0), rect.direction));
  rect.rect_u = u * 0.7f;
  rect.rect_v = cross(rect.direction, u) * 0.2f;
  lights.push_back(rect);
  for (const Light& l : lights) {
    const json j = light_to_json(l);
    const Light back = light_from_json(j, "x.json", "lights[0]");
    EXPECT_TRUE(same_light(back, l, 1e-6f)) << j.dump();
    EXPECT_EQ(back.intensity, l.intensity);
    EXPECT_EQ(back.color.x, l.color.x);
    if (l.type == Light::Type::Spot) {
      EXPECT_EQ(back.cone_angle, l.cone_angle) << j.dump();
    }
    // Written as the format has it.
    EXPECT_EQ(j["type"], light_type_name(l.type));
    EXPECT_EQ(j.contains("position"), l.type != Light::Type::Directional);
    EXPECT_EQ(j.contains("direction"), l.type != Light::Type::Point);
    EXPECT_EQ(j.contains("size") && j.contains("up"), l.type == Light::Type::Rect);
    EXPECT_EQ(j.contains("coneAngle"), l.type == Light::Type::Spot);
  }
  // Degrees and short decimals.
  EXPECT_EQ(light_to_json(s.lights[0])["coneAngle"].get<double>(), 30.0);
  EXPECT_EQ(light_to_json(s.lights[0])["softness"].dump(), "0.25");
  EXPECT_EQ(light_to_json(spot)["softness"].dump(), "0.3");
}

TEST(LightJson, ErrorsAreTheScenes) {
  expect_error([] { light_from_json(json::parse(R"({"type": "spot", "position": [0, 1, 0], "direction": [0, -1, 0], "intensity": 1, "coneAngle": 95})"), "s.json", "lights[1]"); },
               {"s.json: lights[1].coneAngle: must be in (0, 90] degrees"});
  expect_error([] { light_from_json(json::parse(R"({"type": "point", "position": [0, 1, 0], "intensity": 1, "direction": [0, 1, 0]})"), "s.json", "lights[0]"); },
               {"s.json: lights[0].direction: unknown key"});
  expect_error([] { light_from_json(json::parse(R"({"type": "point", "position": [0, 1, 0], "intensity": -1})"), "s.json", "lights[0]"); },
               {"s.json: lights[0].intensity: must not be negative"});
  expect_error([] { light_from_json(json::parse(R"({"type": "lamp", "intensity": 1})"), "s.json", "lights[2]"); },
               {"s.json: lights[2].type: unknown light type 'lamp'"});
}

// ---- Effective lights --------------------------------------------------------------------

TEST(Session, EffectiveLightsMuteWinsOverSolo) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  // key, fill, sun (disabled), soft.
  auto on = [&] {
    std::string out;
    for (const Light& l : s.effective_lights()) out += l.enabled ? "1" : "0";
    return out;
  };
  EXPECT_EQ(on(), "1101");
  EXPECT_EQ(s.effective_lights().size(), 4u);
  s.set_mute(1, true);
  EXPECT_EQ(on(), "1001");
  s.set_solo(0, true);
  EXPECT_EQ(on(), "1000");
  s.set_solo(1, true);  // soloed and muted: mute wins
  EXPECT_EQ(on(), "1000");
  s.set_mute(0, true);  // every soloed light muted: nothing is lit
  EXPECT_EQ(on(), "0000");
  s.set_solo(2, true);  // a disabled light stays off, soloed or not
  EXPECT_EQ(on(), "0000");
  s.set_mute(1, false);
  EXPECT_EQ(on(), "0100");
  s.set_solo(0, false), s.set_solo(1, false), s.set_solo(2, false);
  EXPECT_EQ(on(), "0101");
  s.set_enabled(2, true);
  EXPECT_EQ(on(), "0111");
  EXPECT_FALSE(s.lit(0));
  EXPECT_TRUE(s.lit(2));
  // The effective lights are the rig's but for `enabled`.
  for (size_t i = 0; i < s.size(); ++i) {
    Light l = s.effective_lights()[i];
    l.enabled = s.light(i).enabled;
    EXPECT_TRUE(bit_equal(l, s.light(i)));
  }
}

// ---- Undo --------------------------------------------------------------------------------

TEST(Session, EveryEditUndoesToTheBitAndRedoes) {
  test::TempDir dir;
  Fixture f(dir);
  const std::vector<std::pair<std::string, std::function<void(Session&)>>> edits = {
      {"add point", [](Session& s) { s.add(Light::Type::Point); }},
      {"add spot", [](Session& s) { s.add(Light::Type::Spot); }},
      {"add directional", [](Session& s) { s.add(Light::Type::Directional); }},
      {"add rect", [](Session& s) { s.add(Light::Type::Rect); }},
      {"duplicate", [](Session& s) { s.duplicate({0, 3}); }},
      {"remove", [](Session& s) { s.remove({1, 2}); }},
      {"rename", [](Session& s) { s.rename(0, "hero"); }},
      {"set intensity", [](Session& s) { s.set(0, "intensity", 0.7); }},
      {"set exposure", [](Session& s) { s.set(1, "exposure", -2); }},
      {"set color", [](Session& s) { s.set(0, "color", {0.3, 0.2, 0.1}); }},
      {"set temperature", [](Session& s) { s.set(1, "temperature", 5600); }},
      {"set position", [](Session& s) { s.set(3, "position", {0.1, 1.8, 0.2}); }},
      {"set direction", [](Session& s) { s.set(3, "direction", {0.3, -1, 0}); }},
      {"set target", [](Session& s) { s.set(0, "target", {0.2, 0.1, -0.3}); }},
      {"set coneAngle", [](Session& s) { s.set(0, "coneAngle", 12.5); }},
      {"set softness", [](Session& s) { s.set(0, "softness", 0.9); }},
      {"set size", [](Session& s) { s.set(3, "size", {1.0, 0.1}); }},
      {"set up", [](Session& s) { s.set(3, "up", {1, 0, 0}); }},
      {"set enabled", [](Session& s) { s.set(2, "enabled", true); }},
      {"set shadows", [](Session& s) { s.set(3, "shadows", true); }},
      {"set several", [](Session& s) { s.set(0, json{{"intensity", 3}, {"position", {0, 1, 0}}, {"target", {0, 0, 1}}}); }},
      {"set_enabled", [](Session& s) { s.set_enabled(0, false); }},
      {"set_solo", [](Session& s) { s.set_solo(1, true); }},
      {"set_mute", [](Session& s) { s.set_mute(1, true); }},
      {"toggle_solo", [](Session& s) { s.toggle_solo({0, 1}); }},
      {"toggle_mute", [](Session& s) { s.toggle_mute({2}); }},
      {"dim", [](Session& s) { s.dim({0, 1, 3}, 0.5f); }},
      {"move", [](Session& s) { s.move(0, Vec3(0.3f, 1.2f, 0.1f)); }},
      {"move sun", [](Session& s) { s.move(2, Vec3(0.3f, 3.2f, 0.1f)); }},
      {"aim", [](Session& s) { s.aim(3, Vec3(0.5f, 0, 0.5f)); }},
      {"aim sun", [](Session& s) { s.aim(2, Vec3(0.5f, 0, 0.5f)); }},
      {"place", [](Session& s) { s.place(0, Vec3(0, 0, 0.5f), Vec3(0, 1, 0), 0.75f); }},
  };
  for (const auto& [what, fn] : edits) {
    SCOPED_TRACE(what);
    Session s(f.scene);
    s.select(1);
    const std::vector<Light> before = rig(s), frame_before = s.effective_lights();
    EXPECT_FALSE(s.dirty());
    EXPECT_FALSE(s.can_undo());
    fn(s);
    const std::vector<Light> after = rig(s);
    const std::vector<SessionLight> after_full = s.lights();
    EXPECT_TRUE(s.dirty());
    ASSERT_TRUE(s.can_undo());
    EXPECT_FALSE(s.undo_label().empty());
    EXPECT_TRUE(s.undo());
    EXPECT_TRUE(bit_equal(rig(s), before));
    EXPECT_TRUE(bit_equal(s.effective_lights(), frame_before));  // the frame returns to the bit
    EXPECT_EQ(s.selection(), std::set<size_t>{1});
    EXPECT_FALSE(s.dirty());
    EXPECT_FALSE(s.undo());
    ASSERT_TRUE(s.can_redo());
    EXPECT_TRUE(s.redo());
    EXPECT_TRUE(bit_equal(rig(s), after));
    ASSERT_EQ(s.lights().size(), after_full.size());
    for (size_t i = 0; i < after_full.size(); ++i) {
      EXPECT_EQ(s.lights()[i].solo, after_full[i].solo);
      EXPECT_EQ(s.lights()[i].mute, after_full[i].mute);
    }
    EXPECT_FALSE(s.redo());
    EXPECT_TRUE(s.dirty());
  }
}

TEST(Session, OnlyTheParameterSetChanges) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  const Light key = s.light(0), soft = s.light(3);
  s.set(0, "intensity", 4);
  Light expect = key;
  expect.intensity = 4;
  EXPECT_TRUE(bit_equal(s.light(0), expect));
  s.set(0, "position", {1, 1, 1});
  expect.position = Vec3(1, 1, 1);
  EXPECT_TRUE(bit_equal(s.light(0), expect));  // the direction is kept
  s.set(3, "size", {0.8, 0.6});
  EXPECT_FLOAT_EQ(length(s.light(3).rect_u), 0.8f);
  EXPECT_FLOAT_EQ(length(s.light(3).rect_v), 0.6f);
  EXPECT_NEAR(dot(normalize(s.light(3).rect_u), normalize(soft.rect_u)), 1, 1e-6);  // resized in place
  s.aim(3, Vec3(1, 0, 0));
  EXPECT_FLOAT_EQ(length(s.light(3).rect_u), 0.8f);  // aimed: the size stays
  EXPECT_NEAR(dot(s.light(3).direction, normalize(Vec3(1, -1.9f, 0))), 1, 1e-6);
  EXPECT_NEAR(dot(s.light(3).direction, normalize(s.light(3).rect_u)), 0, 1e-6);
  for (int k = 0; k < 60; ++k) s.aim(3, Vec3(0.01f * k, 0, 0.3f));  // the size does not walk
  EXPECT_EQ(s.lights()[3].size.x, 0.8f);
  EXPECT_EQ(s.lights()[3].size.y, 0.6f);
  EXPECT_FLOAT_EQ(length(s.light(3).rect_u), 0.8f);
  // Aimed along its own up: the up turns with it instead of failing.
  s.set(3, "direction", {0, -1, 0});
  const Vec3 v = normalize(s.light(3).rect_v);
  s.set(3, "direction", {v.x, v.y, v.z});
  EXPECT_NEAR(dot(s.light(3).direction, v), 1, 1e-5);
  EXPECT_NEAR(length(s.light(3).rect_v), 0.6f, 1e-5);
  // Temperature in kelvin, as the format.
  s.set(1, "temperature", 4000);
  EXPECT_TRUE(s.lights()[1].temperature.has_value());
  EXPECT_EQ(s.light(1).color.x, blackbody_rgb(4000).x);
  s.set(1, "color", {1, 0, 0});
  EXPECT_FALSE(s.lights()[1].temperature.has_value());
  s.set(0, "coneAngle", 20);
  EXPECT_EQ(s.light(0).cone_angle, 20 * kDeg);
  // A directional light's gizmo point moves and aims it.
  s.move(2, Vec3(0, 5, 0));
  s.aim(2, Vec3(0, 0, 0));
  EXPECT_NEAR(s.light(2).direction.y, -1, 1e-7);
  // A value set to what it is is no undo step.
  const size_t r = s.revision();
  s.set(0, "coneAngle", 20);
  EXPECT_EQ(s.undo_label(), "Aim sun");
  EXPECT_EQ(s.revision(), r);
}

TEST(Session, BadValuesNameTheLightAndKey) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  const std::vector<Light> before = rig(s);
  expect_error([&] { s.set(0, "coneAngle", 95); }, {"lights 'key'.coneAngle", "(0, 90]"});
  expect_error([&] { s.set(0, "coneAngle", "wide"); }, {"lights 'key'.coneAngle", "must be a number"});
  expect_error([&] { s.set(0, "softness", 1.5); }, {"lights 'key'.softness", "[0, 1]"});
  expect_error([&] { s.set(0, "intensity", -1); }, {"lights 'key'.intensity", "must not be negative"});
  expect_error([&] { s.set(0, "exposure", 200); }, {"lights 'key'.intensity", "over the largest supported"});
  expect_error([&] { s.set(0, "temperature", 500); }, {"lights 'key'.temperature", "[1000, 40000] K"});
  expect_error([&] { s.set(0, "color", {1, 2}); }, {"lights 'key'.color", "array of 3 numbers"});
  expect_error([&] { s.set(0, "color", {1, -2, 0}); }, {"lights 'key'.color", "must not be negative"});
  expect_error([&] { s.set(0, "position", {1, "x", 0}); }, {"lights 'key'.position[1]", "must be a number"});
  expect_error([&] { s.set(0, "direction", {0, 0, 0}); }, {"lights 'key'.direction", "zero-length"});
  expect_error([&] { s.set(0, "target", {0.5, 1.5, 0.5}); }, {"lights 'key'.target", "zero-length"});
  expect_error([&] { s.set(0, "enabled", 1); }, {"lights 'key'.enabled", "true or false"});
  expect_error([&] { s.set(0, "shadows", "yes"); }, {"lights 'key'.shadows", "true or false"});
  expect_error([&] { s.set(0, "size", {1, 1}); }, {"lights 'key'.size", "a spot light has no size"});
  expect_error([&] { s.set(1, "direction", {0, 1, 0}); }, {"lights 'fill'.direction", "a point light has no direction"});
  expect_error([&] { s.set(1, "brightness", 1); }, {"lights 'fill'.brightness", "unknown key"});
  expect_error([&] { s.set(1, "type", "spot"); }, {"lights 'fill'.type", "cannot change"});
  expect_error([&] { s.set(3, "size", {0, 1}); }, {"lights 'soft'.size", "must be positive"});
  expect_error([&] { s.set(3, "size", {1}); }, {"lights 'soft'.size", "[width, height]"});
  expect_error([&] { s.set(3, "up", {0, -1, 0}); }, {"lights 'soft'.up", "parallel"});
  expect_error([&] { s.set(2, "target", {0, 0, 0}); }, {"lights 'sun'.target", "zero-length"});  // its gizmo is at 0
  expect_error([&] { s.set(0, json{{"direction", {0, -1, 0}}, {"target", {0, 0, 0}}}); }, {"lights 'key'.target", "either direction or target"});
  expect_error([&] { s.set(0, json{{"color", {1, 1, 1}}, {"temperature", 3000}}); }, {"lights 'key'.temperature", "either color or temperature"});
  // All or nothing: the good intensity is not applied either.
  expect_error([&] { s.set(0, json{{"intensity", 3}, {"coneAngle", 0}}); }, {"lights 'key'.coneAngle"});
  expect_error([&] { s.dim({0}, -1); }, {"dim", ">= 0"});
  expect_error([&] { s.move(7, Vec3(0)); }, {"lights[7]", "no light at index 7"});
  expect_error([&] { s.aim(1, Vec3(0)); }, {"lights 'fill'.target", "a point light has no target"});
  expect_error([&] { s.place(0, Vec3(0), Vec3(0, 1, 0), 0); }, {"lights 'key'.position", "distance"});
  expect_error([&] { s.select("nobody"); }, {"lights 'nobody'", "no light has this name", "key, fill, sun, soft"});
  EXPECT_TRUE(bit_equal(rig(s), before));
  EXPECT_FALSE(s.can_undo());
  EXPECT_FALSE(s.dirty());
}

TEST(Session, AGestureOfSixtyMovesUndoesInOneStep) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.set(1, "intensity", 0.75);
  const std::vector<Light> before = rig(s);
  s.begin_gesture("Drag fill");
  for (int k = 1; k <= 60; ++k) s.move(1, Vec3(-0.5f + 0.01f * k, 1, 0.3f));
  EXPECT_TRUE(s.in_gesture());
  s.end_gesture();
  EXPECT_FALSE(s.in_gesture());
  EXPECT_EQ(s.undo_label(), "Drag fill");
  const std::vector<Light> after = rig(s);
  EXPECT_NEAR(s.light(1).position.x, 0.1f, 1e-6);
  EXPECT_TRUE(s.undo());
  EXPECT_TRUE(bit_equal(rig(s), before));
  EXPECT_EQ(s.undo_label(), "Set intensity of fill");  // the step before the gesture
  EXPECT_TRUE(s.redo());
  EXPECT_TRUE(bit_equal(rig(s), after));
  // Nested gestures are one; a gesture that changes nothing leaves no step; cancel goes back.
  s.begin_gesture("Outer");
  s.begin_gesture("Inner");
  s.move(1, Vec3(0));
  s.end_gesture();
  s.move(1, Vec3(1, 1, 1));
  s.end_gesture();
  EXPECT_EQ(s.undo_label(), "Outer");
  s.undo();
  EXPECT_TRUE(bit_equal(rig(s), after));
  const std::string label = s.undo_label();
  s.begin_gesture("Nothing");
  s.move(1, Vec3(0));
  s.move(1, after[1].position);
  s.end_gesture();
  EXPECT_EQ(s.undo_label(), label);
  s.begin_gesture("Cancelled");
  for (int k = 0; k < 10; ++k) s.move(1, Vec3(0.1f * k));
  s.cancel_gesture();
  EXPECT_TRUE(bit_equal(rig(s), after));
  EXPECT_EQ(s.undo_label(), label);
  // Undo during a gesture closes it first.
  s.begin_gesture("Open");
  s.move(1, Vec3(2));
  EXPECT_TRUE(s.undo());
  EXPECT_FALSE(s.in_gesture());
  EXPECT_TRUE(bit_equal(rig(s), after));
}

TEST(Session, DirtyFollowsTheSavedRig) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  EXPECT_FALSE(s.dirty());
  s.select(0);  // selecting is no edit
  EXPECT_FALSE(s.dirty());
  s.set(0, "intensity", 1);
  EXPECT_TRUE(s.dirty());
  s.undo();
  EXPECT_FALSE(s.dirty());
  s.redo();
  s.save_scene(dir / "saved.json");
  EXPECT_FALSE(s.dirty());
  s.undo();
  EXPECT_TRUE(s.dirty());
  s.redo();
  EXPECT_FALSE(s.dirty());
}

// ---- Names -------------------------------------------------------------------------------

TEST(Session, RenameRules) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.rename(0, "hero");
  EXPECT_EQ(s.light(0).name, "hero");
  EXPECT_EQ(s.index_of("hero"), 0u);
  EXPECT_FALSE(s.find("key"));
  EXPECT_EQ(s.undo_label(), "Rename key to hero");
  expect_error([&] { s.rename(1, ""); }, {"lights 'fill'.name", "must not be empty"});
  expect_error([&] { s.rename(1, "hero"); }, {"lights 'fill'.name", "'hero' is the name of another light"});
  expect_error([&] { s.set(1, "name", 3); }, {"lights 'fill'.name", "must be a string"});
  s.rename(1, "fill");  // its own name: nothing to do
  EXPECT_EQ(s.undo_label(), "Rename key to hero");
  s.set(1, "name", "bounce");
  EXPECT_EQ(s.light(1).name, "bounce");
  s.undo();
  s.undo();
  EXPECT_EQ(s.light(0).name, "key");
}

TEST(Session, AddDuplicateRemoveKeepNamesUnique) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  EXPECT_EQ(s.add(Light::Type::Spot), 4u);
  EXPECT_EQ(s.light(4).name, "spot_1");
  EXPECT_EQ(s.selection(), std::set<size_t>{4});
  EXPECT_EQ(s.primary(), 4u);
  s.add(Light::Type::Spot);
  EXPECT_EQ(s.light(5).name, "spot_2");
  s.rename(4, "spot_3");
  EXPECT_EQ(s.light(s.add(Light::Type::Spot)).name, "spot_1");
  EXPECT_EQ(s.light(s.add(Light::Type::Point)).name, "point_1");
  EXPECT_EQ(s.light(s.add(Light::Type::Directional)).name, "directional_1");
  EXPECT_EQ(s.light(s.add(Light::Type::Rect)).name, "rect_1");
  std::vector<size_t> d = s.duplicate({0, 1});
  ASSERT_EQ(d, (std::vector<size_t>{2, 3}));
  EXPECT_EQ(s.light(2).name, "key_copy");
  EXPECT_EQ(s.light(3).name, "fill_copy");
  EXPECT_EQ(s.selection(), (std::set<size_t>{2, 3}));
  d = s.duplicate({0});
  EXPECT_EQ(s.light(d[0]).name, "key_copy2");
  d = s.duplicate({d[0]});
  EXPECT_EQ(s.light(d[0]).name, "key_copy2_copy");
  std::set<std::string> names;
  for (const SessionLight& e : s.lights()) EXPECT_TRUE(names.insert(e.light.name).second) << e.light.name;
  std::set<uint64_t> ids;
  for (const SessionLight& e : s.lights()) EXPECT_TRUE(ids.insert(e.id).second);
  // A copy is the light but for its name.
  Light copy = s.light(2);
  copy.name = "key";
  EXPECT_TRUE(bit_equal(copy, s.light(0)));
  const size_t n = s.size();
  s.select(0);
  s.select(1, true);
  s.remove(s.selection());
  EXPECT_EQ(s.size(), n - 2);
  EXPECT_TRUE(s.selection().empty());
  EXPECT_FALSE(s.primary());
  EXPECT_FALSE(s.find("key"));
  EXPECT_EQ(s.light(s.add(Light::Type::Point)).name, "point_2");
  s.rename(s.size() - 1, "key");  // the name is free again
  expect_error([&] { s.remove({99}); }, {"no light at index 99"});
}

// (A JSON scene refuses two lights of one name; a glTF's lights may share one, as a scene built
// in code may: the session names them apart.)
TEST(Session, UnnamedAndTwiceNamedSceneLightsGetNames) {
  test::TempDir dir;
  std::string text = kScene;
  text.replace(text.find(R"("name": "fill", )"), 16, "");
  Scene scene = load_scene(dir.write("s.json", text));
  ASSERT_EQ(scene.lights[3].name, "soft");
  scene.lights[3].name = "key";
  Session s(scene);
  EXPECT_EQ(s.light(0).name, "key");
  EXPECT_EQ(s.light(1).name, "point_1");
  EXPECT_EQ(s.light(3).name, "key_2");
}

TEST(Session, AddsLightsScaledToTheScene) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  Session big(test::scaled(f.scene, 10));
  const size_t i = s.add(Light::Type::Point), j = big.add(Light::Type::Point);
  EXPECT_NEAR(s.light(i).position.y, 1, 1e-6);  // the centre of the box
  EXPECT_NEAR(big.light(j).position.y, 10, 1e-5);
  EXPECT_NEAR(big.light(j).intensity / s.light(i).intensity, 100, 1e-3);  // the same irradiance
  const size_t r = s.add(Light::Type::Rect), rb = big.add(Light::Type::Rect);
  EXPECT_EQ(s.light(r).intensity, big.light(rb).intensity);  // radiance does not fall off
  EXPECT_NEAR(length(big.light(rb).rect_u) / length(s.light(r).rect_u), 10, 1e-4);
  const size_t sp = s.add(Light::Type::Spot);
  EXPECT_EQ(s.light(sp).direction.y, -1);
  EXPECT_NEAR(s.light(sp).cone_angle, 30 * kDeg, 1e-7);
}

// ---- Snapshots and selection -------------------------------------------------------------

TEST(Session, SnapshotsKeepTheRig) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.snapshot("A");
  const std::vector<Light> a = s.effective_lights();
  s.set(0, "intensity", 9);
  s.set_mute(1, true);
  s.snapshot("B");
  s.snapshot("A2");
  EXPECT_EQ(s.snapshot_names(), (std::vector<std::string>{"A", "B", "A2"}));
  EXPECT_TRUE(bit_equal(s.snapshot_lights("A"), a));
  EXPECT_FALSE(s.snapshot_lights("B")[1].enabled);
  s.restore_snapshot("A");
  EXPECT_TRUE(bit_equal(s.effective_lights(), a));
  EXPECT_EQ(s.undo_label(), "Restore A");
  s.undo();
  EXPECT_EQ(s.light(0).intensity, 9);
  s.snapshot("A");  // replaced, keeps its place
  EXPECT_EQ(s.snapshot_names(), (std::vector<std::string>{"A", "B", "A2"}));
  EXPECT_EQ(s.snapshot_lights("A")[0].intensity, 9);
  s.remove_snapshot("B");
  EXPECT_FALSE(s.has_snapshot("B"));
  expect_error([&] { s.restore_snapshot("B"); }, {"snapshot 'B'"});
}

TEST(Session, Selection) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.select("fill");
  s.select(3, true);
  EXPECT_EQ(s.selection(), (std::set<size_t>{1, 3}));
  EXPECT_EQ(s.primary(), 3u);
  s.deselect(3);
  EXPECT_EQ(s.primary(), 1u);
  s.select_all();
  EXPECT_EQ(s.selection().size(), 4u);
  s.clear_selection();
  EXPECT_TRUE(s.selection().empty());
  EXPECT_FALSE(s.primary());
  const uint64_t r = s.revision();
  s.select(0);
  EXPECT_GT(s.revision(), r);  // the view redraws
  EXPECT_FALSE(s.can_undo());  // selecting is no undo step
}

// ---- Saving a scene ----------------------------------------------------------------------

TEST(Session, SaveSceneRoundTrips) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.set(0, "intensity", 3.5);            // key: only its intensity changes
  s.move(1, Vec3(0.25f, 1.25f, -0.5f));  // fill
  s.set(3, json{{"size", {0.5, 0.25}}, {"temperature", 5000}, {"shadows", true}});
  s.aim(3, Vec3(0.3f, 0, 0.1f));  // soft: aimed at a point
  s.add(Light::Type::Spot);
  s.add(Light::Type::Directional);
  s.set(s.size() - 1, "direction", {0.1, -1, 0.3});
  s.set_mute(1, true);  // (monitoring: not saved)
  s.remove({2});        // sun
  s.rename(0, "hero");
  const std::filesystem::path out = dir / "saved.json";
  s.save_scene(out);
  EXPECT_FALSE(s.dirty());
  const Scene back = load_scene(out);
  ASSERT_EQ(back.lights.size(), s.size());
  for (size_t i = 0; i < s.size(); ++i) EXPECT_TRUE(same_light(back.lights[i], s.light(i))) << s.light(i).name;
  EXPECT_TRUE(back.lights[1].enabled);  // muted in the session only
  // The file: every other key as it was, in its order; changed lights keep what did not change.
  const json saved = read_json(out), orig = json::parse(kScene);
  for (const char* k : {"camera", "film", "materials", "geometry"}) EXPECT_EQ(saved[k], orig[k]) << k;
  std::vector<std::string> keys;
  for (auto it = saved.begin(); it != saved.end(); ++it) keys.push_back(it.key());
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_LT(text.find("\"camera\""), text.find("\"film\""));
  EXPECT_LT(text.find("\"geometry\""), text.find("\"lights\""));
  const json& hero = saved["lights"][0];
  EXPECT_EQ(hero["target"], orig["lights"][0]["target"]);  // as written
  EXPECT_EQ(hero["temperature"], 3200);
  EXPECT_EQ(hero["intensity"], 3.5);
  EXPECT_EQ(hero["name"], "hero");
  const json& soft = saved["lights"][2];
  EXPECT_EQ(soft["temperature"], 5000);           // as the artist gave it
  EXPECT_EQ(soft["target"], json({0.3, 0, 0.1}));  // aimed at a point: written as one
  EXPECT_EQ(soft["size"], json({0.5, 0.25}));
  EXPECT_EQ(soft["shadows"], true);
  EXPECT_EQ(saved["lights"][3]["type"], "spot");
  EXPECT_EQ(saved["lights"][3]["name"], "spot_1");
  // Saving again without edits writes the same file.
  s.save_scene(dir / "again.json");
  EXPECT_EQ(read_json(dir / "again.json"), saved);
  // An unchanged light's entry is kept as written.
  Session plain(f.scene);
  plain.set(1, "intensity", 0.25);
  plain.save_scene(dir / "plain.json");
  const json p = read_json(dir / "plain.json");
  EXPECT_EQ(p["lights"][0], orig["lights"][0]);
  EXPECT_EQ(p["lights"][2], orig["lights"][2]);
  EXPECT_EQ(p["lights"][3], orig["lights"][3]);
}

TEST(Session, SaveSceneElsewhereRebasesPaths) {
  test::TempDir dir;
  const Scene cornell = load_scene(test::source_dir() + "/scenes/cornell_box.json");
  Session s(cornell);
  s.set(s.index_of("warm_spot"), "intensity", 0.5);
  std::filesystem::create_directories(dir / "sub");
  s.save_scene(dir / "sub" / "cornell.json");
  const json saved = read_json(dir / "sub" / "cornell.json");
  const std::string obj = saved["geometry"][0]["file"];
  EXPECT_NE(obj, "cornell_box.obj");
  EXPECT_EQ(std::filesystem::weakly_canonical(dir / "sub" / obj),
            std::filesystem::weakly_canonical(test::source_dir() + "/scenes/cornell_box.obj"));
  const Scene back = load_scene(dir / "sub" / "cornell.json");
  EXPECT_EQ(back.triangles.size(), cornell.triangles.size());
  EXPECT_TRUE(same_light(back.lights[1], s.light(1)));
  EXPECT_EQ(saved["lights"][1]["temperature"], 3200);
  // The session goes on from the saved file: saving again rebases from there.
  s.set(0, "intensity", 0.1);
  s.save_scene(dir / "again.json");
  EXPECT_EQ(load_scene(dir / "again.json").triangles.size(), cornell.triangles.size());
  EXPECT_EQ(s.scene_path(), dir / "again.json");
  // Not a .json; not over a missing folder's parent that cannot be made.
  expect_error([&] { s.save_scene(dir / "x.gltf"); }, {"x.gltf", ".json"});
}

TEST(Session, SaveSceneIsAtomic) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  s.set(0, "intensity", 1);
  std::filesystem::create_directories(dir / "blocked.json");  // a folder where the file would go
  expect_error([&] { s.save_scene(dir / "blocked.json"); }, {"blocked.json"});
  EXPECT_TRUE(s.dirty());
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// One triangle, a camera and one light of each punctual kind (unnamed), as gltf_test.cpp's.
std::string gltf_text() {
  const float pos[9] = {-1, 0, -1, 1, 0, -1, 0, 0, 1};
  const uint16_t idx[3] = {0, 2, 1};
  std::vector<uint8_t> buf(44, 0);
  std::memcpy(buf.data(), pos, 36);
  std::memcpy(buf.data() + 36, idx, 6);
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (size_t i = 0; i < buf.size(); i += 3) {
    uint32_t v = buf[i] << 16 | (i + 1 < buf.size() ? buf[i + 1] << 8 : 0) | (i + 2 < buf.size() ? buf[i + 2] : 0);
    b64 += t[(v >> 18) & 63];
    b64 += t[(v >> 12) & 63];
    b64 += i + 1 < buf.size() ? t[(v >> 6) & 63] : '=';
    b64 += i + 2 < buf.size() ? t[v & 63] : '=';
  }
  return R"({
  "asset": { "version": "2.0" }, "scene": 0, "scenes": [ { "nodes": [0, 1, 2, 3, 4] } ],
  "nodes": [
    { "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] },
    { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0, 2, 0] },
    { "extensions": { "KHR_lights_punctual": { "light": 1 } }, "translation": [0, 3, 0], "rotation": [-0.70710678, 0, 0, 0.70710678] },
    { "extensions": { "KHR_lights_punctual": { "light": 2 } } }
  ],
  "cameras": [ { "type": "perspective", "perspective": { "yfov": 0.5, "aspectRatio": 2.0, "znear": 0.1 } } ],
  "extensionsUsed": [ "KHR_lights_punctual" ],
  "extensions": { "KHR_lights_punctual": { "lights": [
    { "type": "point", "intensity": 683, "color": [1, 0.5, 0.25] },
    { "type": "spot", "name": "Spot", "intensity": 1366, "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.4 } },
    { "type": "directional", "intensity": 6830 } ] } },
  "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0 }, "indices": 1 } ] } ],
  "buffers": [ { "byteLength": 44, "uri": "data:application/octet-stream;base64,)" + b64 + R"(" } ],
  "bufferViews": [ { "buffer": 0, "byteOffset": 0, "byteLength": 36 }, { "buffer": 0, "byteOffset": 36, "byteLength": 6 } ],
  "accessors": [
    { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1] },
    { "bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR" } ]
})";
}

TEST(Session, SaveOfAGltfSceneWritesARigShot) {
  test::TempDir dir;
  const std::string gltf = dir.write("a.gltf", gltf_text());
  const Scene scene = load_scene(gltf);
  Session s(scene);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s.light(0).name, "point_1");
  EXPECT_EQ(s.light(1).name, "Spot");
  s.set(1, "intensity", 1.5);
  s.set(0, "temperature", 2700);
  s.add(Light::Type::Rect);
  s.remove({2});
  std::filesystem::create_directories(dir / "rigs");
  const std::filesystem::path out = dir / "rigs" / "look.json";
  s.save_scene(out);
  EXPECT_FALSE(s.dirty());
  EXPECT_TRUE(std::filesystem::exists(gltf));
  EXPECT_TRUE(is_shot_file(out));
  const json j = read_json(out);
  EXPECT_EQ(j["scene"], "../a.gltf");
  EXPECT_EQ(j["sceneLights"], false);
  EXPECT_EQ(j["output"], "look.####.exr");
  EXPECT_EQ(j["lights"][0]["temperature"], 2700);
  // Rendered (Shot::lights_at) it gives the session's rig.
  Shot shot = load_shot(out);
  EXPECT_EQ(std::filesystem::weakly_canonical(shot.scene), std::filesystem::weakly_canonical(gltf));
  bind_shot(shot, scene);
  const std::vector<Light> got = shot.lights_at(scene, 1);
  ASSERT_EQ(got.size(), s.size());
  for (const Light& l : got) EXPECT_TRUE(same_light(l, s.light(s.index_of(l.name)))) << l.name;
  expect_error([&] { s.save_scene(gltf); }, {"a.gltf"});
  // A shot opens on it in the session (the look, at its one frame).
  Session again(shot, scene, 1);
  ASSERT_EQ(again.size(), s.size());
}

// ---- Shots -------------------------------------------------------------------------------

struct ShotFixture {
  test::TempDir dir;
  std::string scene_path = dir.write("s.json", kScene);
  std::string shot_path = dir.write("s.shot.json", kShot);
  Scene scene = load_scene(scene_path);
  Shot shot = [&] {
    Shot s = load_shot(shot_path);
    bind_shot(s, scene);
    return s;
  }();
  // The saved shot's lights at `frame`, against the session's by name.
  void expect_renders(const Session& s, const std::filesystem::path& path, int frame) {
    Shot saved = load_shot(path);
    bind_shot(saved, scene);
    const std::vector<Light> got = saved.lights_at(scene, frame);
    for (const SessionLight& e : s.lights()) {
      auto g = std::find_if(got.begin(), got.end(), [&](const Light& l) { return l.name == e.light.name; });
      ASSERT_NE(g, got.end()) << e.light.name;
      EXPECT_TRUE(same_light(*g, e.light)) << e.light.name;
    }
    for (const Light& l : got) {
      if (!s.find(l.name)) {
        EXPECT_FALSE(l.enabled) << l.name << " was removed in the session";
      }
    }
  }
};

TEST(Session, OpensAShotAtAFrame) {
  ShotFixture f;
  Session s(f.shot, f.scene, 12);
  EXPECT_TRUE(s.from_shot());
  EXPECT_EQ(s.frame(), 12);
  EXPECT_TRUE(bit_equal(rig(s), f.shot.lights_at(f.scene, 12)));
  EXPECT_EQ(s.light(4).name, "kicker");
  expect_error([&] { Session(f.shot, f.scene, 25); }, {"frame 25 is outside the shot", "1 to 24"});
  // Frames: the rig is the shot's there; solo, mute and the selection follow by name.
  s.select("fill");
  s.set_mute(0, true);
  s.set(1, "intensity", 0.9);
  s.set_frame(24);
  EXPECT_EQ(s.frame(), 24);
  EXPECT_TRUE(bit_equal(rig(s), f.shot.lights_at(f.scene, 24)));
  EXPECT_TRUE(s.lights()[0].mute);
  EXPECT_EQ(s.primary(), 1u);
  EXPECT_FALSE(s.dirty());  // what the file holds at frame 24
  s.undo();  // the edit made at frame 12 comes back
  EXPECT_EQ(s.frame(), 12);
  EXPECT_EQ(s.light(1).intensity, 0.9f);
  EXPECT_TRUE(s.dirty());
  expect_error([&] { s.set_frame(0); }, {"frame 0 is outside the shot"});
  Session scene_session(f.scene);
  expect_error([&] { scene_session.set_frame(2); }, {"a scene session has no frames"});
  expect_error([&] { scene_session.save_shot_keyframe(f.dir / "x.json", 1); }, {"no shot"});
}

TEST(Session, SaveShotKeyframeRendersTheSessionsLights) {
  ShotFixture f;
  Session s(f.shot, f.scene, 12);
  const std::vector<Light> at1 = f.shot.lights_at(f.scene, 1), at24 = f.shot.lights_at(f.scene, 24);
  s.set(0, "intensity", 5);                    // key: animated intensity, a key between two
  s.move(0, Vec3(0.6f, 1.4f, 0.4f));           // and a target curve, the aim kept
  s.set(1, "exposure", 1);                     // fill: a parameter the entry does not give
  s.set(1, "intensity", 0.8);                  // and one it gives as a constant
  s.set(3, "temperature", 4500);               // soft: a scene light the shot does not name
  s.aim(3, Vec3(0.2f, 0, 0.2f));               // an aimed rect
  s.set(4, "color", {0.2, 0.4, 1});            // kicker: a temperature becomes a colour
  s.set(4, "shadows", false);                  // a static parameter
  const size_t added = s.add(Light::Type::Spot);
  s.set(added, json{{"position", {0, 1.5, 0}}, {"target", {0, 0, 0}}, {"temperature", 3000}});
  s.remove({2});  // sun (off already: nothing to key)
  ASSERT_TRUE(s.dirty());
  const std::filesystem::path out = f.dir / "s.shot.json";
  s.save_shot_keyframe(out, 12);
  EXPECT_FALSE(s.dirty());
  f.expect_renders(s, out, 12);
  // Keys at 12 leave the animated parameters' other keys as they were.
  Shot saved = load_shot(out);
  bind_shot(saved, f.scene);
  EXPECT_EQ(saved.lights_at(f.scene, 1)[0].intensity, at1[0].intensity);
  EXPECT_EQ(saved.lights_at(f.scene, 24)[0].intensity, at24[0].intensity);
  const json j = read_json(out);
  const json& key = j["lights"][0];
  ASSERT_EQ(key["intensity"]["keys"].size(), 4u);
  EXPECT_EQ(key["intensity"]["keys"][1], json({{"frame", 12}, {"value", 5}}));
  EXPECT_EQ(key["intensity"]["keys"][2]["time"], 0.5);  // (frame 13) kept as written
  EXPECT_EQ(key["target"]["keys"].size(), 3u);
  EXPECT_EQ(key["position"]["keys"].size(), 1u);
  const json& fill = j["lights"][1];
  EXPECT_EQ(fill["intensity"], json({{"keys", {{{"frame", 12}, {"value", 0.8}}}}}));
  EXPECT_EQ(fill["exposure"]["keys"][0]["value"], 1);
  const json& kicker = j["lights"][2];
  EXPECT_FALSE(kicker.contains("temperature"));
  EXPECT_EQ(kicker["color"]["keys"][0]["value"], json({0.2, 0.4, 1}));
  EXPECT_EQ(kicker["shadows"], false);
  EXPECT_EQ(j["lights"][3]["name"], "soft");
  EXPECT_EQ(j["lights"][3]["temperature"]["keys"][0]["value"], 4500);
  EXPECT_EQ(j["lights"][4]["type"], "spot");
  EXPECT_EQ(j["lights"][4]["temperature"], 3000);
  EXPECT_EQ(j["output"], "out/s.####.exr");  // the shot's other keys
  // The session goes on with the saved shot: a frame change keeps the look at 12.
  s.set_frame(1);
  s.set_frame(12);
  f.expect_renders(s, out, 12);
  EXPECT_FALSE(s.dirty());
  // A second key at another frame makes an animation.
  s.set_frame(20);
  s.set(1, "intensity", 0.1);
  s.save_shot_keyframe(out, 20);
  f.expect_renders(s, out, 20);
  Shot twice = load_shot(out);
  bind_shot(twice, f.scene);
  EXPECT_FLOAT_EQ(twice.lights_at(f.scene, 12)[1].intensity, 0.8f);
  EXPECT_FLOAT_EQ(twice.lights_at(f.scene, 16)[1].intensity, 0.45f);
}

TEST(Session, SaveShotKeyframeElsewhereAndItsRefusals) {
  ShotFixture f;
  Session s(f.shot, f.scene, 6);
  s.remove({s.index_of("fill")});
  s.rename(s.index_of("kicker"), "rim");  // the shot's own light: its entry is renamed
  std::filesystem::create_directories(f.dir / "shots");
  const std::filesystem::path out = f.dir / "shots" / "look.shot.json";
  s.save_shot_keyframe(out, 6);
  const json j = read_json(out);
  EXPECT_EQ(j["scene"], "../s.json");
  EXPECT_EQ(j["output"], "../out/s.####.exr");
  EXPECT_EQ(j["lights"][1]["enabled"]["keys"][0], json({{"frame", 6}, {"value", false}}));
  EXPECT_EQ(j["lights"][2]["name"], "rim");
  f.expect_renders(s, out, 6);
  EXPECT_EQ(s.shot()->source, out.string());
  // Refused: renaming a scene light, shadows on for a light that has them off, a frame outside.
  s.rename(s.index_of("key"), "hero");
  expect_error([&] { s.save_shot_keyframe(out, 6); }, {"look.shot.json", "lights 'hero'.name", "renamed from 'key'"});
  s.undo();
  s.set(s.index_of("soft"), "shadows", true);
  expect_error([&] { s.save_shot_keyframe(out, 6); }, {"lights 'soft'.shadows", "only turn them off"});
  s.undo();
  expect_error([&] { s.save_shot_keyframe(out, 30); }, {"frame 30 is outside the shot"});
  // A key that makes another frame invalid: bind_shot's message, naming the file, not its
  // temporary; nothing written.
  const std::string before = read_json(out).dump();
  s.set_frame(2);
  s.set(s.index_of("key"), "intensity", 0);
  s.save_shot_keyframe(out, 2);  // fine: 2 -> 0 -> ...
  f.expect_renders(s, out, 2);
  EXPECT_NE(read_json(out).dump(), before);
}

TEST(Session, SaveShotKeyframeAtAnotherFrameAndRects) {
  ShotFixture f;
  Session s(f.shot, f.scene, 12);
  const size_t kicker = s.index_of("kicker"), soft = s.index_of("soft");
  s.aim(kicker, Vec3(-0.3f, 0, 0.2f));
  s.set(kicker, "size", {0.3, 0.1});
  s.set(kicker, "up", {1, 0, 0});  // rolled
  s.set(soft, "size", {0.2, 0.2});  // a scene rect resized, not aimed
  // Keyed at frame 3: the shot at 3 gives the session's lights (the key's animated target and
  // intensity included).
  s.save_shot_keyframe(f.dir / "s.shot.json", 3);
  f.expect_renders(s, f.dir / "s.shot.json", 3);
  const json j = read_json(f.dir / "s.shot.json");
  EXPECT_EQ(j["lights"][0]["intensity"]["keys"][1]["frame"], 3);
  EXPECT_EQ(j["lights"][2]["size"], json({0.3, 0.1}));
  EXPECT_TRUE(j["lights"][2].contains("up"));
  EXPECT_EQ(j["lights"][3]["size"], json({0.2, 0.2}));
  EXPECT_EQ(s.frame(), 12);
}

TEST(Session, SaveShotKeyframeNeedsANameOfItsOwn) {
  test::TempDir dir;
  std::string text = kScene;
  text.replace(text.find(R"("name": "fill", )"), 16, "");
  dir.write("s.json", text);
  const Scene scene = load_scene(dir / "s.json");
  std::string shot_text = kShot;
  const std::string fill = R"({ "name": "fill", "intensity": 0.5 },)";
  shot_text.replace(shot_text.find(fill), fill.size(), "");
  Shot shot = load_shot(dir.write("s.shot.json", shot_text));
  Session s(shot, scene, 1);
  ASSERT_EQ(s.light(1).name, "point_1");
  s.save_shot_keyframe(dir / "s.shot.json", 1);  // unchanged: nothing to key
  s.set(1, "intensity", 2);
  expect_error([&] { s.save_shot_keyframe(dir / "s.shot.json", 1); }, {"lights 'point_1'", "has no name in the scene"});
}

TEST(Session, SaveShotKeyframeFailsBeforeWritingABadShot) {
  ShotFixture f;
  // A smooth curve: a key of 0 at frame 5 makes it undershoot to a negative intensity at 6.
  std::string text = kShot;
  const std::string fill = R"({ "name": "fill", "intensity": 0.5 })";
  text.replace(text.find(fill), fill.size(),
               R"({ "name": "fill", "intensity": { "keys": [ { "frame": 1, "value": 0.5 }, { "frame": 10, "value": 0.05 }, { "frame": 20, "value": 0.5 } ], "interpolation": "smooth" } })");
  const std::string path = f.dir.write("smooth.shot.json", text);
  Shot shot = load_shot(path);
  bind_shot(shot, f.scene);
  Session s(shot, f.scene, 5);
  s.set(s.index_of("fill"), "intensity", 0);
  expect_error([&] { s.save_shot_keyframe(path, 5); },
               {"smooth.shot.json: lights 'fill'.intensity at frame 6: must not be negative"});
  EXPECT_EQ(read_json(path), json::parse(text));
  for (const auto& entry : std::filesystem::directory_iterator(f.dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  EXPECT_TRUE(s.dirty());
}

TEST(Session, SaveSceneFromAShot) {
  ShotFixture f;
  Session s(f.shot, f.scene, 12);
  expect_error([&] { s.save_scene(f.scene_path); }, {"is the shot's scene"});
  s.save_scene(f.dir / "baked.json");
  const Scene baked = load_scene(f.dir / "baked.json");
  ASSERT_EQ(baked.lights.size(), s.size());
  for (size_t i = 0; i < s.size(); ++i) EXPECT_TRUE(same_light(baked.lights[i], s.light(i))) << s.light(i).name;
}

// ---- Replay ------------------------------------------------------------------------------

TEST(Replay, ParsesEveryEvent) {
  test::TempDir dir;
  const std::string path = dir.write("events.json", R"({ "events": [
    { "select": "warm_spot" },
    { "set": { "intensity": 2, "color": [1, 0.5, 0.25], "enabled": true, "size": [1, 2], "name": "x" } },
    { "click": [10, 20.5] },
    { "drag": { "from": [1, 2], "to": [300, 4], "frames": 60 } },
    { "wheel": -1.5 },
    { "key": "Ctrl+Shift+Z" },
    { "snapshot": "before" },
    { "screenshot": "shots/out.png" },
    { "save": "/abs/rig.json" },
    { "wait": 0 },
    { "mode": "aim" },
    { "add": "rect" },
    { "solo": "a" },
    { "mute": "b" },
    { "undo": true },
    { "redo": true },
    { "frame": -3 }
  ] })");
  const std::vector<Event> ev = load_events(path);
  ASSERT_EQ(ev.size(), 17u);
  using K = Event::Kind;
  const K kinds[] = {K::Select, K::Set, K::Click, K::Drag, K::Wheel, K::Key, K::Snapshot, K::Screenshot, K::Save,
                     K::Wait, K::Mode, K::Add, K::Solo, K::Mute, K::Undo, K::Redo, K::Frame};
  for (size_t i = 0; i < ev.size(); ++i) {
    EXPECT_EQ(ev[i].kind, kinds[i]) << i;
    EXPECT_EQ(ev[i].index, i);
  }
  EXPECT_EQ(ev[0].name, "warm_spot");
  EXPECT_EQ(ev[1].values["intensity"], 2);
  EXPECT_EQ(ev[2].at.x, 10);
  EXPECT_EQ(ev[2].at.y, 20.5f);
  EXPECT_EQ(ev[3].at.y, 2);
  EXPECT_EQ(ev[3].to.x, 300);
  EXPECT_EQ(ev[3].count, 60);
  EXPECT_EQ(ev[4].delta, -1.5f);
  EXPECT_EQ(ev[5].name, "ctrl+shift+z");
  EXPECT_EQ(ev[6].name, "before");
  EXPECT_EQ(ev[7].name, (dir / "shots" / "out.png").string());  // beside the events file
  EXPECT_EQ(ev[8].name, "/abs/rig.json");
  EXPECT_EQ(ev[9].count, 0);
  EXPECT_EQ(ev[10].mode, Event::Mode::Aim);
  EXPECT_EQ(ev[11].light_type, Light::Type::Rect);
  EXPECT_EQ(ev[12].name, "a");
  EXPECT_EQ(ev[13].name, "b");
  EXPECT_EQ(ev[16].count, -3);
  EXPECT_EQ(ev[3].where(), path + ": events[3]");
  EXPECT_EQ(normalize_key("shift+CTRL+a", "k"), "ctrl+shift+a");
  EXPECT_EQ(normalize_key("F12", "k"), "f12");
  EXPECT_EQ(normalize_key("Delete", "k"), "delete");
}

TEST(Replay, BadFilesNameTheEventAndKey) {
  test::TempDir dir;
  auto bad = [&](const std::string& events, std::initializer_list<std::string> fragments) {
    SCOPED_TRACE(events);
    const std::string path = dir.write("bad.json", R"({ "events": [ { "wait": 1 }, )" + events + " ] }");
    std::vector<std::string> f(fragments);
    f.push_back("bad.json: ");
    try {
      load_events(path);
      ADD_FAILURE() << "expected an error";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.find('\n'), std::string::npos);
      for (const std::string& frag : f) EXPECT_NE(msg.find(frag), std::string::npos) << msg << " lacks " << frag;
    }
  };
  bad(R"({ "jump": 1 })", {"events[1].jump", "unknown event", "select, set, click"});
  bad(R"({ "select": "a", "mute": "b" })", {"events[1]", "one key"});
  bad(R"({ })", {"events[1]", "one key"});
  bad(R"(3)", {"events[1]", "one key"});
  bad(R"({ "select": 3 })", {"events[1].select", "must be a string"});
  bad(R"({ "select": "" })", {"events[1].select", "must not be empty"});
  bad(R"({ "set": { "brightness": 1 } })", {"events[1].set.brightness", "unknown key"});
  bad(R"({ "set": { "intensity": "high" } })", {"events[1].set.intensity", "must be a finite number"});
  bad(R"({ "set": { "position": [1, 2] } })", {"events[1].set.position", "array of 3 numbers"});
  bad(R"({ "set": { "enabled": 1 } })", {"events[1].set.enabled", "true or false"});
  bad(R"({ "set": {} })", {"events[1].set", "object of light parameters"});
  bad(R"({ "click": [1] })", {"events[1].click", "[x, y]"});
  bad(R"({ "click": [1, "a"] })", {"events[1].click[1]", "finite number"});
  bad(R"({ "drag": { "from": [0, 0], "frames": 3 } })", {"events[1].drag.to", "missing required key"});
  bad(R"({ "drag": { "from": [0, 0], "to": [1, 1], "frames": 0 } })", {"events[1].drag.frames", ">= 1"});
  bad(R"({ "drag": { "from": [0, 0], "to": [1, 1], "frames": 2.5 } })", {"events[1].drag.frames", "integer"});
  bad(R"({ "drag": { "from": [0, 0], "to": [1, 1], "frames": 2, "button": 1 } })", {"events[1].drag.button", "unknown key"});
  bad(R"({ "drag": [0, 0] })", {"events[1].drag", "from"});
  bad(R"({ "wheel": "up" })", {"events[1].wheel", "finite number"});
  bad(R"({ "key": "ctlr+z" })", {"events[1].key", "unknown modifier 'ctlr'"});
  bad(R"({ "key": "banana" })", {"events[1].key", "unknown key 'banana'"});
  bad(R"({ "key": "f13" })", {"events[1].key", "unknown key 'f13'"});
  bad(R"({ "screenshot": 1 })", {"events[1].screenshot", "must be a string"});
  bad(R"({ "wait": -1 })", {"events[1].wait", ">= 0"});
  bad(R"({ "mode": "scale" })", {"events[1].mode", "unknown mode 'scale'"});
  bad(R"({ "add": "spotlight" })", {"events[1].add", "unknown light type 'spotlight'"});
  bad(R"({ "undo": false })", {"events[1].undo", "must be true"});
  bad(R"({ "frame": 1.5 })", {"events[1].frame", "integer"});
  const std::string p1 = dir.write("top.json", R"({ "events": [], "speed": 2 })");
  expect_error([&] { load_events(p1); }, {"top.json: speed: unknown key"});
  const std::string p2 = dir.write("list.json", R"({ "events": { "select": "a" } })");
  expect_error([&] { load_events(p2); }, {"list.json: events: must be an array"});
  const std::string p3 = dir.write("none.json", R"([ { "select": "a" } ])");
  expect_error([&] { load_events(p3); }, {"none.json: (top level): must be an object"});
  const std::string p4 = dir.write("broken.json", R"({ "events": [ )");
  expect_error([&] { load_events(p4); }, {"broken.json: malformed JSON"});
  expect_error([&] { load_events(dir / "missing.json"); }, {"missing.json: cannot open file"});
}

TEST(Replay, AppliesTheModelsEvents) {
  test::TempDir dir;
  Fixture f(dir);
  Session s(f.scene);
  const std::vector<Light> before = rig(s);
  const std::string path = dir.write("events.json", R"({ "events": [
    { "select": "key" },
    { "set": { "intensity": 4, "coneAngle": 20 } },
    { "click": [1, 2] },
    { "drag": { "from": [1, 2], "to": [3, 4], "frames": 5 } },
    { "wheel": 1 },
    { "screenshot": "a.png" },
    { "wait": 3 },
    { "mode": "move" },
    { "key": "f" },
    { "snapshot": "look" },
    { "mute": "fill" },
    { "solo": "key" },
    { "add": "point" },
    { "key": "delete" },
    { "key": "ctrl+z" },
    { "undo": true },
    { "redo": true },
    { "key": "m" },
    { "key": "s" },
    { "key": "escape" },
    { "save": "out/rig.json" }
  ] })");
  const std::vector<Event> ev = load_events(path);
  std::vector<bool> done;
  for (const Event& e : ev) done.push_back(apply_model_event(s, e));
  EXPECT_EQ(done, (std::vector<bool>{true, true, false, false, false, false, false, false, false, false, true, true,
                                      true, true, true, true, true, true, true, true, true}));
  EXPECT_EQ(s.light(0).intensity, 4);
  EXPECT_EQ(s.light(0).cone_angle, 20 * kDeg);
  EXPECT_TRUE(s.has_snapshot("look"));
  EXPECT_EQ(s.snapshot_lights("look")[0].intensity, 4);
  EXPECT_TRUE(s.lights()[1].mute);
  ASSERT_EQ(s.size(), 5u);  // added, deleted, and the delete undone
  // "m" and "s" toggled the mute and solo of the selection (the added light).
  EXPECT_TRUE(s.lights()[4].mute);
  EXPECT_TRUE(s.lights()[4].solo);
  EXPECT_TRUE(s.selection().empty());  // escape
  EXPECT_FALSE(s.dirty());
  const Scene saved = load_scene(dir / "out" / "rig.json");
  EXPECT_TRUE(same_light(saved.lights[0], s.light(0)));
  EXPECT_EQ(saved.lights.size(), 5u);
  // Errors name the event.
  const std::string p2 = dir.write("e2.json", R"({ "events": [ { "select": "nobody" }, { "set": { "coneAngle": 120 } } ] })");
  const std::vector<Event> ev2 = load_events(p2);
  expect_error([&] { apply_model_event(s, ev2[0]); }, {"e2.json: events[0].select: lights 'nobody'", "no light has this name"});
  s.select("key");
  expect_error([&] { apply_model_event(s, ev2[1]); }, {"e2.json: events[1].set: lights 'key'.coneAngle", "(0, 90]"});
  s.clear_selection();
  expect_error([&] { apply_model_event(s, ev2[1]); }, {"events[1].set", "no light is selected"});
}

TEST(Replay, SaveInAShotKeysTheFrame) {
  ShotFixture f;
  Session s(f.shot, f.scene, 5);
  const std::string path = f.dir.write("events.json", R"({ "events": [
    { "frame": 8 }, { "select": "fill" }, { "set": { "intensity": 0.2 } }, { "save": "keyed.shot.json" } ] })");
  for (const Event& e : load_events(path)) EXPECT_TRUE(apply_model_event(s, e));
  EXPECT_EQ(s.frame(), 8);
  f.expect_renders(s, f.dir / "keyed.shot.json", 8);
}


// ---- The environment's look ------------------------------------------------------------------

// kScene with an environment (sky.exr beside it, written by EnvFixture), turned 30 degrees.
std::string env_scene(const std::string& environment = R"({ "file": "sky.exr", "intensity": 1.5, "rotation": 30 })") {
  std::string text = kScene;
  const size_t end = text.rfind('}');
  return text.substr(0, end) + ",\n  \"environment\": " + environment + "\n}\n";
}

void write_sky(const test::TempDir& dir) {
  Image sky(8, 4, {"R", "G", "B"});
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) sky.at(x, y, 0) = 0.2f + 0.1f * x, sky.at(x, y, 1) = 0.5f, sky.at(x, y, 2) = 1.0f - 0.2f * y;
  write_exr(dir / "sky.exr", sky, "lin_rec709");
}

struct EnvFixture {
  test::TempDir& dir;
  std::string scene_path;
  Scene scene;
  explicit EnvFixture(test::TempDir& d, const std::string& environment = "")
      : dir(d), scene_path((write_sky(d), d.write("s.json", environment.empty() ? env_scene() : env_scene(environment)))),
        scene(load_scene(scene_path)) {}
};

::testing::AssertionResult bit_equal(const SessionEnvironment& a, const SessionEnvironment& b) {
  auto v = [](const Vec3& x, const Vec3& y) { return bits(x.x) == bits(y.x) && bits(x.y) == bits(y.y) && bits(x.z) == bits(y.z); };
  if (a.enabled != b.enabled || bits(a.intensity) != bits(b.intensity) || bits(a.exposure) != bits(b.exposure) ||
      !v(a.tint, b.tint) || !v(a.axis, b.axis) || bits(a.angle) != bits(b.angle))
    return ::testing::AssertionFailure() << "the environment looks differ";
  return ::testing::AssertionSuccess();
}

// A look (as a frame engine takes it) against the session's, to float round-off.
void expect_look(const EnvironmentLook& got, const SessionEnvironment& e) {
  const EnvironmentLook want = e.look();
  EXPECT_EQ(got.enabled, want.enabled);
  EXPECT_FLOAT_EQ(got.intensity, want.intensity);
  EXPECT_FLOAT_EQ(got.exposure, want.exposure);
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(got.tint[c], want.tint[c]) << c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(got.rotation.m[i][k], want.rotation.m[i][k], 2e-6f) << i << k;
}

EnvironmentLook scene_look(const Scene& s) {
  EnvironmentLook l;
  const Environment& e = *s.environment;
  l.enabled = e.enabled, l.intensity = e.intensity, l.exposure = e.exposure, l.tint = e.tint;
  l.rotation = e.rotation_matrix();
  return l;
}

TEST(SessionEnvironment, OpensWithTheScenesLook) {
  test::TempDir dir;
  EnvFixture f(dir);
  Session s(f.scene);
  ASSERT_TRUE(s.has_environment());
  const SessionEnvironment& e = *s.environment();
  EXPECT_EQ(e.intensity, 1.5f);
  EXPECT_EQ(e.angle, 30.0f);  // the degrees the file gave
  EXPECT_TRUE(e.axis.x == 0 && e.axis.y == 1 && e.axis.z == 0);
  // Turned exactly as the scene's (the same float operations).
  const Mat3 r = e.rotation(), want = f.scene.environment->rotation_matrix();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r.m[i][k], want.m[i][k]) << i << k;
  // The axis form is read back as an axis and an angle.
  test::TempDir dir2;
  EnvFixture tilted(dir2, R"({ "file": "sky.exr", "rotation": { "axis": [1, 2, 0], "angle": -40 } })");
  Session t(tilted.scene);
  expect_look(scene_look(tilted.scene), *t.environment());
  EXPECT_NEAR(std::fabs(t.environment()->angle), 40, 1e-4);
  EXPECT_NEAR(std::fabs(dot(t.environment()->axis, normalize(Vec3(1, 2, 0)))), 1, 1e-6);
  // A scene without one: none, and an edit of it is refused.
  test::TempDir dir3;
  Fixture plain(dir3);
  Session p(plain.scene);
  EXPECT_FALSE(p.has_environment());
  expect_error([&] { p.set_environment({{"intensity", 2}}); }, {"environment", "the scene has no environment"});
  EXPECT_FALSE(p.dirty());
}

TEST(SessionEnvironment, EveryEditUndoesToTheBitAndMarksDirty) {
  test::TempDir dir;
  EnvFixture f(dir);
  const std::vector<std::pair<std::string, json>> edits = {
      {"off", {{"enabled", false}}},
      {"intensity", {{"intensity", 0.7}}},
      {"exposure", {{"exposure", -1.5}}},
      {"tint", {{"tint", {1, 0.8, 0.6}}}},
      {"rotation", {{"rotation", 75.5}}},
      {"rotation about an axis", {{"rotation", {{"axis", {1, 1, 0}}, {"angle", 20}}}}},
      {"several", {{"intensity", 2}, {"exposure", 0.5}, {"tint", {0.5, 0.5, 1}}, {"rotation", -10}}},
  };
  for (const auto& [what, values] : edits) {
    SCOPED_TRACE(what);
    Session s(f.scene);
    s.select(1);
    const SessionEnvironment before = *s.environment();
    const std::vector<Light> lights = rig(s);
    s.set_environment(values);
    const SessionEnvironment after = *s.environment();
    EXPECT_NE(after, before);
    EXPECT_TRUE(s.dirty());
    ASSERT_TRUE(s.can_undo());
    EXPECT_FALSE(s.undo_label().empty());
    EXPECT_TRUE(bit_equal(rig(s), lights));  // the lights stay
    EXPECT_TRUE(s.undo());
    EXPECT_TRUE(bit_equal(*s.environment(), before));
    EXPECT_FALSE(s.dirty());
    EXPECT_EQ(s.selection(), std::set<size_t>{1});
    EXPECT_TRUE(s.redo());
    EXPECT_TRUE(bit_equal(*s.environment(), after));
    EXPECT_TRUE(s.dirty());
  }
  Session s(f.scene);
  // Only what is given changes.
  s.set_environment({{"exposure", 2}});
  EXPECT_EQ(s.environment()->intensity, 1.5f);
  EXPECT_EQ(s.environment()->angle, 30.0f);
  EXPECT_EQ(s.undo_label(), "Set environment exposure");
  // A value set to what it is: no undo step.
  const uint64_t r = s.revision();
  s.set_environment({{"exposure", 2}});
  EXPECT_EQ(s.revision(), r);
  s.undo();
  EXPECT_FALSE(s.can_undo());
  // A drag of the rotation is one gesture, one undo step; the axis it turns about stays bit for bit.
  s.set_environment({{"rotation", {{"axis", {0.3, 1, 0.2}}, {"angle", 5}}}});
  const SessionEnvironment tilted = *s.environment();
  s.begin_gesture("Turn environment");
  for (int k = 1; k <= 30; ++k) {
    const Vec3 a = s.environment()->axis;
    s.set_environment({{"rotation", {{"axis", {a.x, a.y, a.z}}, {"angle", 5 + 2 * k}}}});
  }
  s.end_gesture();
  EXPECT_EQ(bits(s.environment()->axis.x), bits(tilted.axis.x));
  EXPECT_EQ(bits(s.environment()->axis.y), bits(tilted.axis.y));
  EXPECT_EQ(bits(s.environment()->axis.z), bits(tilted.axis.z));
  EXPECT_EQ(s.environment()->angle, 65.0f);
  EXPECT_TRUE(s.undo());
  EXPECT_TRUE(bit_equal(*s.environment(), tilted));
  // A snapshot keeps the look; restoring it is an edit.
  s.snapshot("warm");
  s.set_environment({{"tint", {0.2, 0.2, 0.2}}});
  s.restore_snapshot("warm");
  EXPECT_TRUE(bit_equal(*s.environment(), tilted));
}

TEST(SessionEnvironment, BadValuesNameTheKeyAndChangeNothing) {
  test::TempDir dir;
  EnvFixture f(dir);
  Session s(f.scene);
  const SessionEnvironment before = *s.environment();
  expect_error([&] { s.set_environment({{"intensity", -1}}); }, {"environment.intensity", "negative"});
  expect_error([&] { s.set_environment({{"intensity", std::nan("")}}); }, {"environment.intensity", "finite"});
  expect_error([&] { s.set_environment({{"exposure", INFINITY}}); }, {"environment.exposure", "finite"});
  expect_error([&] { s.set_environment({{"exposure", 200}}); }, {"environment.exposure", "largest supported"});
  expect_error([&] { s.set_environment({{"tint", {1, -0.1, 1}}}); }, {"environment.tint", "negative"});
  expect_error([&] { s.set_environment({{"tint", {1, 1}}}); }, {"environment.tint", "3 numbers"});
  expect_error([&] { s.set_environment({{"enabled", 1}}); }, {"environment.enabled", "true or false"});
  expect_error([&] { s.set_environment({{"rotation", "north"}}); }, {"environment.rotation", "degrees about +Y"});
  expect_error([&] { s.set_environment({{"rotation", {{"axis", {0, 0, 0}}, {"angle", 3}}}}); },
               {"environment.rotation.axis", "zero"});
  expect_error([&] { s.set_environment({{"rotation", {{"angle", 3}}}}); }, {"environment.rotation.axis", "missing"});
  expect_error([&] { s.set_environment({{"gamma", 2}}); }, {"environment.gamma", "unknown key"});
  // All or nothing: a good value beside a bad one is not taken.
  expect_error([&] { s.set_environment({{"intensity", 3}, {"tint", {1, -1, 1}}}); }, {"environment.tint"});
  EXPECT_TRUE(bit_equal(*s.environment(), before));
  EXPECT_FALSE(s.can_undo());
  EXPECT_FALSE(s.dirty());
}

TEST(SessionEnvironment, SaveSceneWritesTheLook) {
  test::TempDir dir;
  EnvFixture f(dir);
  Session s(f.scene);
  // Only the keys that changed are written; the others (the map's file) as written.
  s.set_environment({{"exposure", -0.5}});
  const std::filesystem::path out = dir / "saved.json";
  s.save_scene(out);
  EXPECT_FALSE(s.dirty());
  json saved = read_json(out);
  EXPECT_EQ(saved["environment"], json({{"file", "sky.exr"}, {"intensity", 1.5}, {"rotation", 30}, {"exposure", -0.5}}));
  // Every parameter; the scene read back has the session's look.
  s.set_environment({{"enabled", false}, {"intensity", 0.8}, {"tint", {1, 0.9, 0.7}}, {"rotation", 123.25}});
  EXPECT_TRUE(s.dirty());
  s.save_scene(out);
  EXPECT_FALSE(s.dirty());
  Scene back = load_scene(out);
  ASSERT_TRUE(back.environment);
  EXPECT_FALSE(back.environment->enabled);
  EXPECT_EQ(back.environment->intensity, 0.8f);
  EXPECT_EQ(back.environment->exposure, -0.5f);
  EXPECT_EQ(back.environment->tint.y, 0.9f);
  expect_look(scene_look(back), *s.environment());
  EXPECT_EQ(read_json(out)["environment"]["rotation"], 123.25);
  // Opened again, the session has the same look to the bit (the formats' own numbers).
  Session again(back);
  EXPECT_TRUE(bit_equal(*again.environment(), *s.environment()));
  // About another axis: the scene format's axis form; elsewhere: the map's path rebased.
  s.set_environment({{"enabled", true}, {"rotation", {{"axis", {1, 0, 0}}, {"angle", 20}}}});
  std::filesystem::create_directories(dir / "sub");
  s.save_scene(dir / "sub" / "tilted.json");
  saved = read_json(dir / "sub" / "tilted.json");
  EXPECT_EQ(saved["environment"]["file"], "../sky.exr");
  EXPECT_EQ(saved["environment"]["rotation"], json({{"axis", {1, 0, 0}}, {"angle", 20}}));
  EXPECT_EQ(saved["environment"]["enabled"], true);
  back = load_scene(dir / "sub" / "tilted.json");
  expect_look(scene_look(back), *s.environment());
  // Undo back to the look the file holds: clean again.
  s.undo();
  EXPECT_TRUE(s.dirty());
  s.redo();
  EXPECT_FALSE(s.dirty());
  // A scene without an environment gets none.
  test::TempDir dir2;
  Fixture plain(dir2);
  Session p(plain.scene);
  p.set(0, "intensity", 3);
  p.save_scene(dir2 / "saved.json");
  EXPECT_FALSE(read_json(dir2 / "saved.json").contains("environment"));
}

// A shot over the environment scene that keys its intensity and turns it about +Y.
const char* kEnvShot = R"({
  "scene": "s.json",
  "frames": { "start": 1, "end": 24 },
  "output": "out/s.####.exr",
  "environment": {
    "intensity": { "keys": [ { "frame": 1, "value": 1 }, { "frame": 24, "value": 3 } ] },
    "rotation": { "axis": [0, 1, 0], "angle": { "keys": [ { "frame": 1, "value": 0 }, { "frame": 24, "value": 92 } ] } }
  },
  "lights": [ { "name": "fill", "intensity": 0.5 } ]
})";

TEST(SessionEnvironment, AShotSessionHasTheShotsLookAtItsFrame) {
  test::TempDir dir;
  EnvFixture f(dir);
  Shot shot = load_shot(dir.write("s.shot.json", kEnvShot));
  bind_shot(shot, f.scene);
  Session s(shot, f.scene, 12);
  ASSERT_TRUE(s.has_environment());
  expect_look(*shot.environment_at(f.scene, 12), *s.environment());
  EXPECT_EQ(s.environment()->angle, 44.0f);
  s.set_environment({{"exposure", 1}});
  s.set_frame(24);  // the shot's look there: the edit is dropped
  expect_look(*shot.environment_at(f.scene, 24), *s.environment());
  EXPECT_FALSE(s.dirty());
  s.undo();  // and comes back
  EXPECT_EQ(s.frame(), 12);
  EXPECT_EQ(s.environment()->exposure, 1.0f);
  EXPECT_TRUE(s.dirty());
}

TEST(SessionEnvironment, SaveShotKeyframeKeysTheLook) {
  test::TempDir dir;
  EnvFixture f(dir);
  const std::string shot_path = dir.write("s.shot.json", kEnvShot);
  Shot shot = load_shot(shot_path);
  bind_shot(shot, f.scene);
  Session s(shot, f.scene, 12);
  const EnvironmentLook at1 = *shot.environment_at(f.scene, 1), at24 = *shot.environment_at(f.scene, 24);
  s.set_environment({{"intensity", 5}, {"exposure", 1}, {"tint", {1, 0.5, 0.25}}, {"enabled", false},
                     {"rotation", {{"axis", {0, 1, 0}}, {"angle", 10}}}});
  const std::filesystem::path out = dir / "keyed.shot.json";
  s.save_shot_keyframe(out, 12);
  EXPECT_FALSE(s.dirty());
  Shot saved = load_shot(out);
  bind_shot(saved, f.scene);
  expect_look(*saved.environment_at(f.scene, 12), *s.environment());
  // The animated parameters' other keys stay; the others are one key that holds.
  EXPECT_EQ(saved.environment_at(f.scene, 1)->intensity, at1.intensity);
  EXPECT_EQ(saved.environment_at(f.scene, 24)->intensity, at24.intensity);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(saved.environment_at(f.scene, 24)->rotation.m[i][k], at24.rotation.m[i][k]);
  const json j = read_json(out)["environment"];
  ASSERT_EQ(j["intensity"]["keys"].size(), 3u);
  EXPECT_EQ(j["intensity"]["keys"][1], json({{"frame", 12}, {"value", 5}}));
  EXPECT_EQ(j["exposure"], json({{"keys", {{{"frame", 12}, {"value", 1}}}}}));
  EXPECT_EQ(j["tint"]["keys"][0]["value"], json({1, 0.5, 0.25}));
  EXPECT_EQ(j["enabled"]["keys"][0]["value"], false);
  EXPECT_EQ(j["rotation"]["axis"], json({0, 1, 0}));
  ASSERT_EQ(j["rotation"]["angle"]["keys"].size(), 3u);
  EXPECT_EQ(j["rotation"]["angle"]["keys"][1], json({{"frame", 12}, {"value", 10}}));
  // The session goes on with the saved shot: its look at 12 is what the file holds.
  s.set_frame(1);
  s.set_frame(12);
  EXPECT_FALSE(s.dirty());
  expect_look(*saved.environment_at(f.scene, 12), *s.environment());
  // The shot turns about +Y at every frame: a keyframe cannot change the axis.
  s.set_environment({{"rotation", {{"axis", {1, 0, 0}}, {"angle", 10}}}});
  expect_error([&] { s.save_shot_keyframe(out, 12); }, {"keyed.shot.json", "environment.rotation.axis", "cannot change the axis"});
  EXPECT_TRUE(s.dirty());
  // A shot that keys no environment: one made, a rotation about the session's axis.
  test::TempDir dir2;
  EnvFixture g(dir2);
  Shot plain = load_shot(dir2.write("p.shot.json", kShot));
  bind_shot(plain, g.scene);
  Session p(plain, g.scene, 6);
  p.set_environment({{"rotation", {{"axis", {0, 0, 1}}, {"angle", 15}}}, {"intensity", 2.5}});
  p.save_shot_keyframe(dir2 / "p.shot.json", 6);
  Shot back = load_shot(dir2 / "p.shot.json");
  bind_shot(back, g.scene);
  expect_look(*back.environment_at(g.scene, 6), *p.environment());
  expect_look(*back.environment_at(g.scene, 24), *p.environment());  // one key holds at every frame
  const json pj = read_json(dir2 / "p.shot.json")["environment"];
  EXPECT_EQ(pj["rotation"]["axis"], json({0, 0, 1}));
  EXPECT_EQ(pj["intensity"]["keys"][0], json({{"frame", 6}, {"value", 2.5}}));
  // A scene session has no shot to key.
  Session scene_session(g.scene);
  scene_session.set_environment({{"intensity", 2}});
  expect_error([&] { scene_session.save_shot_keyframe(dir2 / "x.json", 1); }, {"no shot"});
}

TEST(SessionEnvironment, ReplayedEnvironmentEventsAreSessionEdits) {
  test::TempDir dir;
  EnvFixture f(dir);
  Session s(f.scene);
  const SessionEnvironment before = *s.environment();
  const std::string path = dir.write("events.json", R"({ "events": [
    { "environment": { "intensity": 2, "rotation": { "axis": [1, 0, 0], "angle": 30 } } },
    { "environment": { "mode": "irradiance" } },
    { "environment": { "exposure": -1, "file": "other.exr" } },
    { "undo": true },
    { "save": "out.json" }
  ] })");
  const std::vector<Event> ev = load_events(path);
  ASSERT_EQ(ev.size(), 5u);
  EXPECT_TRUE(apply_model_event(s, ev[0]));
  EXPECT_EQ(s.environment()->intensity, 2.0f);
  EXPECT_EQ(s.environment()->angle, 30.0f);
  EXPECT_TRUE(s.dirty());
  EXPECT_FALSE(apply_model_event(s, ev[1]));  // the window's: nothing of the session's
  EXPECT_EQ(s.undo_label(), "Set environment");
  EXPECT_FALSE(apply_model_event(s, ev[2]));  // the exposure is the session's, the map the window's
  EXPECT_EQ(s.environment()->exposure, -1.0f);
  EXPECT_TRUE(apply_model_event(s, ev[3]));
  EXPECT_EQ(s.environment()->exposure, 0.0f);
  EXPECT_TRUE(apply_model_event(s, ev[4]));
  EXPECT_FALSE(s.dirty());
  const Scene saved = load_scene(dir / "out.json");
  expect_look(scene_look(saved), *s.environment());
  EXPECT_NE(*s.environment(), before);
  // Bad events: one line naming the file, event and key, before anything runs.
  auto bad = [&](const std::string& event, std::initializer_list<std::string> fragments) {
    const std::string p = dir.write("bad.json", R"({ "events": [ { "select": "key" }, )" + event + " ] }");
    expect_error([&] { load_events(p); }, fragments);
  };
  bad(R"({ "environment": { "rotation": { "axis": [0, 0, 0], "angle": 5 } } })",
      {"bad.json", "events[1].environment.rotation.axis", "zero"});
  bad(R"({ "environment": { "rotation": { "angle": 5 } } })", {"events[1].environment.rotation.axis", "missing"});
  bad(R"({ "environment": { "rotation": { "axis": [0, 1, 0], "angle": 5, "up": 1 } } })",
      {"events[1].environment.rotation.up", "unknown key"});
  bad(R"({ "environment": { "rotation": "west" } })", {"events[1].environment.rotation", "degrees about +Y"});
  bad(R"({ "environment": { "tint": [1, "x", 1] } })", {"events[1].environment.tint[1]", "finite number"});
  bad(R"({ "environment": { "exposure": 1e999 } })", {"bad.json"});  // (not a finite number: malformed)
  // The session refuses what the file's shape allows (the radiance limit), naming the event.
  const std::string p = dir.write("big.json", R"({ "events": [ { "environment": { "exposure": 300 } } ] })");
  expect_error([&] { apply_model_event(s, load_events(p)[0]); }, {"big.json: events[0].environment", "largest supported"});
  // A scene without an environment.
  test::TempDir dir2;
  Fixture plain(dir2);
  Session q(plain.scene);
  expect_error([&] { apply_model_event(q, ev[0]); }, {"events[0].environment", "the scene has no environment"});
}

}  // namespace
}  // namespace relight::ui
