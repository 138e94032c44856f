// Shot files and keyframe interpolation. Format documented in scenes/README.md.
#include "scene/shot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

#include "core/color.h"
#include "scene/builder.h"
#include "scene/json_reader.h"

namespace relight {

namespace {

constexpr float kDeg = kPi / 180.0f;
using detail::JsonObject;

std::string frame_text(double f) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", f);
  return buf;
}

// Which JSON values a parameter takes.
enum class Kind { Number, Vector, Boolean };

Vec3 parse_value(const JsonObject& o, const nlohmann::json& v, Kind kind, const std::string& where) {
  switch (kind) {
    case Kind::Number:
      return Vec3(o.as_number(v, where), 0, 0);
    case Kind::Vector:
      return o.as_vec3(v, where);
    case Kind::Boolean:
      if (!v.is_boolean()) fail(o.file(), where, "must be true or false");
      return Vec3(v.get<bool>() ? 1.0f : 0.0f, 0, 0);
  }
  return {};
}

Interpolation parse_interpolation(const std::string& s, const std::string& file, const std::string& where) {
  if (s == "linear") return Interpolation::Linear;
  if (s == "smooth") return Interpolation::Smooth;
  if (s == "step") return Interpolation::Step;
  fail(file, where, "unknown interpolation '" + s + "' (expected linear, smooth or step)");
}

// A constant value, or {"keys": [{"frame"|"time": t, "value": v}, ...], "interpolation": "..."}.
Curve parse_curve(JsonObject& parent, const std::string& k, Kind kind, Interpolation dflt,
                  double first_frame, double rate) {
  Curve c;
  c.dims = kind == Kind::Vector ? 3 : 1;
  c.interpolation = dflt;
  const nlohmann::json& v = parent.raw(k);
  std::string where = parent.key(k);
  if (!v.is_object()) {
    c.frames = {first_frame};
    c.values = {parse_value(parent, v, kind, where)};
    return c;
  }
  JsonObject o(v, parent.file(), where);
  if (o.has("interpolation"))
    c.interpolation = parse_interpolation(o.string("interpolation"), o.file(), o.key("interpolation"));
  if (kind == Kind::Boolean && c.interpolation != Interpolation::Step)
    fail(o.file(), o.key("interpolation"), "an on/off parameter can only use step interpolation");
  const auto& keys = o.array("keys");
  if (keys.empty()) fail(o.file(), o.key("keys"), "needs at least one key");
  for (size_t i = 0; i < keys.size(); ++i) {
    JsonObject key(keys[i], o.file(), o.key("keys") + "[" + std::to_string(i) + "]");
    if (key.has("frame") == key.has("time"))
      fail(o.file(), key.key("frame"), "each key needs exactly one of frame or time");
    double f = key.has("frame") ? key.number("frame") : first_frame + key.number("time") * rate;
    if (!c.frames.empty() && !(f > c.frames.back()))
      fail(o.file(), key.key(key.has("frame") ? "frame" : "time"),
           "keys must be in strictly increasing order (frame " + frame_text(f) + " after " +
               frame_text(c.frames.back()) + ")");
    c.frames.push_back(f);
    c.values.push_back(parse_value(key, key.raw("value"), kind, key.key("value")));
    key.finish();
  }
  o.finish();
  return c;
}

// "environment": { "file", "intensity", "exposure", "tint", "rotation", "enabled" }, each of the
// last five a constant or keys; "rotation" is degrees about +Y (a number or keys) or
// {"axis": [x, y, z], "angle": degrees or keys}.
ShotEnvironment parse_environment(JsonObject& root, const std::filesystem::path& dir, double first, double rate) {
  JsonObject e = root.object("environment");
  ShotEnvironment env;
  if (e.has("file")) {
    const std::string f = e.string("file");
    if (f.empty()) fail(e.file(), e.key("file"), "must not be empty");
    env.file = (dir / f).lexically_normal();
  }
  auto curve = [&](JsonObject& o, const char* k, Kind kind, Interpolation dflt) -> std::optional<Curve> {
    if (!o.has(k)) return std::nullopt;
    return parse_curve(o, k, kind, dflt, first, rate);
  };
  env.intensity = curve(e, "intensity", Kind::Number, Interpolation::Linear);
  env.exposure = curve(e, "exposure", Kind::Number, Interpolation::Linear);
  env.tint = curve(e, "tint", Kind::Vector, Interpolation::Linear);
  env.enabled = curve(e, "enabled", Kind::Boolean, Interpolation::Step);
  if (e.has("rotation")) {
    const nlohmann::json& r = e.raw("rotation");
    const bool axis_form = r.is_object() && r.contains("axis");
    if (!r.is_number() && !(r.is_object() && (axis_form || r.contains("keys"))))
      fail(e.file(), e.key("rotation"),
           R"(must be degrees about +Y (a number or {"keys": [...]}) or {"axis": [x, y, z], "angle": degrees or {"keys": [...]}})");
    if (axis_form) {
      JsonObject ro(r, e.file(), e.key("rotation"));
      const Vec3 axis = ro.vec3("axis");
      if (!(max_abs(axis) > 0)) fail(e.file(), ro.key("axis"), "must not be the zero vector");
      env.axis = normalize(axis);
      env.angle = curve(ro, "angle", Kind::Number, Interpolation::Linear);
      if (!env.angle) fail(e.file(), ro.key("angle"), "missing required key");
      ro.finish();
    } else {
      env.angle = curve(e, "rotation", Kind::Number, Interpolation::Linear);
    }
  }
  e.finish();
  return env;
}

}  // namespace

Vec3 Curve::evaluate(double f) const {
  size_t n = frames.size();
  if (n == 1 || f <= frames.front()) return values.front();
  if (f >= frames.back()) return values.back();
  size_t i = static_cast<size_t>(std::upper_bound(frames.begin(), frames.end(), f) - frames.begin()) - 1;
  double t0 = frames[i], t1 = frames[i + 1], h = t1 - t0;
  float s = static_cast<float>((f - t0) / h);
  const Vec3 &p0 = values[i], &p1 = values[i + 1];
  switch (interpolation) {
    case Interpolation::Step:
      return p0;
    case Interpolation::Linear:
      return p0 + (p1 - p0) * s;
    case Interpolation::Smooth: {
      // Cubic Hermite; interior tangents are Catmull-Rom's (p[i+1] - p[i-1]) / (t[i+1] - t[i-1]),
      // the first and last keys have zero tangents (ease in and out).
      auto tangent = [&](size_t j) {
        if (j == 0 || j + 1 == n) return Vec3(0);
        return (values[j + 1] - values[j - 1]) * static_cast<float>(1.0 / (frames[j + 1] - frames[j - 1]));
      };
      Vec3 m0 = tangent(i) * static_cast<float>(h), m1 = tangent(i + 1) * static_cast<float>(h);
      float s2 = s * s, s3 = s2 * s;
      return p0 * (2 * s3 - 3 * s2 + 1) + m0 * (s3 - 2 * s2 + s) + p1 * (-2 * s3 + 3 * s2) +
             m1 * (s3 - s2);
    }
  }
  return p0;
}

Light RigLight::at(double f) const {
  Light l = base;
  if (position) l.position = position->evaluate(f);
  bool aimed = false;
  if (target) {
    l.direction = normalize(target->evaluate(f) - l.position);  // 0 where they coincide
    aimed = true;
  } else if (direction) {
    l.direction = normalize(direction->evaluate(f));
    aimed = true;
  }
  if (color) l.color = color->evaluate(f);
  if (temperature) l.color = blackbody_rgb(std::clamp(temperature->evaluate(f).x, 1000.0f, 40000.0f));
  if (intensity) l.intensity = intensity->evaluate(f).x;
  if (exposure) l.exposure = exposure->evaluate(f).x;
  if (cone_angle) l.cone_angle = cone_angle->evaluate(f).x * kDeg;
  if (softness) l.softness = softness->evaluate(f).x;
  if (enabled) l.enabled = enabled->evaluate(f).x > 0.5f;
  if (l.type == Light::Type::Rect && aimed && length2(l.direction) > 0) {
    Vec3 u = cross(rect_up, l.direction);
    if (length2(u) < 1e-12f) u = cross(std::fabs(l.direction.y) > 0.99f ? Vec3(0, 0, 1) : Vec3(0, 1, 0), l.direction);
    u = normalize(u);
    l.rect_u = u * rect_w;
    l.rect_v = cross(l.direction, u) * rect_h;
  }
  return l;
}

std::vector<Light> Shot::lights_at(const Scene& base, int frame) const {
  std::vector<Light> out;
  std::vector<const RigLight*> overrides(base.lights.size(), nullptr);
  for (const RigLight& r : rig)
    if (r.scene_index >= 0) overrides[static_cast<size_t>(r.scene_index)] = &r;
  auto check = [&](const Light& l, const RigLight* r, size_t i) {
    const std::string key = r ? "lights '" + r->name + "'" : "scene light " + std::to_string(i);
    const std::string when = " at frame " + std::to_string(frame);
    if (r && r->target && length2(l.direction) == 0)
      fail(source, key + ".target" + when, "coincides with the light's position");
    if (r && r->temperature) {
      float k = r->temperature->evaluate(frame).x;
      if (k < 1000 || k > 40000) fail(source, key + ".temperature" + when, "must be in [1000, 40000] K");
    }
    detail::check_light(l, source, key, when);
  };
  for (size_t i = 0; i < base.lights.size(); ++i) {
    if (overrides[i]) {
      Light l = overrides[i]->at(frame);
      check(l, overrides[i], i);
      out.push_back(l);
    } else if (keep_scene_lights) {
      out.push_back(base.lights[i]);
    }
  }
  for (const RigLight& r : rig)
    if (r.scene_index < 0) {
      Light l = r.at(frame);
      check(l, &r, 0);
      out.push_back(l);
    }
  return out;
}

std::optional<EnvironmentLook> Shot::environment_at(const Scene& base, int frame) const {
  if (!base.environment) return std::nullopt;
  const Environment& scene_env = *base.environment;
  EnvironmentLook look;
  look.enabled = scene_env.enabled;
  look.intensity = scene_env.intensity;
  look.exposure = scene_env.exposure;
  look.tint = scene_env.tint;
  look.rotation = scene_env.rotation_matrix();
  if (!environment) return look;
  const ShotEnvironment& e = *environment;
  const std::string when = " at frame " + std::to_string(frame);
  if (e.intensity) look.intensity = e.intensity->evaluate(frame).x;
  if (e.exposure) look.exposure = e.exposure->evaluate(frame).x;
  if (e.tint) look.tint = e.tint->evaluate(frame);
  if (e.enabled) look.enabled = e.enabled->evaluate(frame).x > 0.5f;
  // As the scene's "rotation": the map is read at the direction turned by the angle, so the
  // environment turns by -angle (Environment::rotation_matrix()).
  if (e.angle) look.rotation = Mat3::rotate_axis_angle(e.axis, -e.angle->evaluate(frame).x * kDeg);
  if (look.intensity < 0) fail(source, "environment.intensity" + when, "must not be negative");
  if (look.tint.x < 0 || look.tint.y < 0 || look.tint.z < 0)
    fail(source, "environment.tint" + when, "must not be negative");
  const double scale = double(look.intensity) * std::exp2(double(look.exposure)) * double(max_component(look.tint));
  if (!(scale <= detail::kMaxLightRadiance)) {
    char v[32], limit[32];
    std::snprintf(v, sizeof v, "%g", scale);
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(detail::kMaxLightRadiance));
    fail(source, "environment.intensity" + when,
         std::string("intensity x 2^exposure x tint is ") + v + ", over the largest supported, " + limit);
  }
  return look;
}

bool is_shot_file(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  if (ext != ".json") return false;
  if (!std::ifstream(path)) return false;  // (the scene loader says why)
  const nlohmann::json j = detail::read_json_file(path.string());
  return j.is_object() && j.contains("scene");
}

void check_frame_pattern(const std::string& pattern, const std::string& file, const std::string& key) {
  size_t a = pattern.find('#');
  if (a == std::string::npos)
    fail(file, key, "'" + pattern + "' has no '#' run for the frame number (e.g. shot.####.exr)");
  size_t b = pattern.find_first_not_of('#', a);
  if (b != std::string::npos && pattern.find('#', b) != std::string::npos)
    fail(file, key, "'" + pattern + "' has more than one '#' run");
}

std::string expand_frame_pattern(const std::string& pattern, int frame) {
  size_t a = pattern.find('#');
  if (a == std::string::npos) return pattern;
  size_t b = pattern.find_first_not_of('#', a);
  if (b == std::string::npos) b = pattern.size();
  std::string digits = std::to_string(frame < 0 ? -static_cast<long>(frame) : frame);
  if (digits.size() < b - a) digits.insert(0, b - a - digits.size(), '0');
  if (frame < 0) digits.insert(0, "-");
  return pattern.substr(0, a) + digits + pattern.substr(b);
}

std::vector<int> parse_frame_list(const std::string& text, const std::string& key) {
  std::vector<int> out;
  std::set<int> seen;
  auto bad = [&](const std::string& item, const std::string& why) {
    fail("", key, "'" + item + "' in '" + text + "' " + why + " (expected e.g. 1-48, 1-48x2, 1,5,9)");
  };
  auto number = [&](const std::string& s, const std::string& item) -> int {
    size_t used = 0;
    long v = 0;
    try {
      v = std::stol(s, &used);
    } catch (const std::exception&) {
      bad(item, "is not a frame number or range");
    }
    if (used != s.size() || s.empty() || v < -100000000 || v > 100000000) bad(item, "is not a frame number or range");
    return static_cast<int>(v);
  };
  if (text.empty()) fail("", key, "is empty (expected e.g. 1-48, 1-48x2, 1,5,9)");
  size_t start = 0;
  while (true) {
    size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) bad(item, "has an empty item");
    // A range is A-B (A may be negative: the separator is the first '-' after position 0).
    size_t dash = item.find('-', 1);
    int a, b, step = 1;
    if (dash == std::string::npos) {
      a = b = number(item, item);
    } else {
      size_t x = item.find('x', dash);
      a = number(item.substr(0, dash), item);
      b = number(item.substr(dash + 1, x == std::string::npos ? std::string::npos : x - dash - 1), item);
      if (x != std::string::npos) {
        step = number(item.substr(x + 1), item);
        if (step < 1) bad(item, "has a step below 1");
      }
      if (b < a) bad(item, "ends before it starts");
    }
    // (Counted before it is expanded: a typo's range of 1e8 frames would take minutes.)
    if (static_cast<long>(out.size()) + (static_cast<long>(b) - a) / step + 1 > kMaxShotFrames)
      bad(item, "takes the list past the " + std::to_string(kMaxShotFrames) + " frames a shot may have");
    for (long f = a; f <= b; f += step)
      if (seen.insert(static_cast<int>(f)).second) out.push_back(static_cast<int>(f));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

std::vector<std::string> aov_channels(const std::vector<std::string>& aovs, const std::string& file,
                                      const std::string& key) {
  std::vector<std::string> out;
  for (const std::string& a : aovs) {
    if (a == "beauty") {
      out.insert(out.end(), {"R", "G", "B", "A"});
    } else if (a == "direct" || a == "indirect" || a == "albedo" || a == "env") {
      out.insert(out.end(), {a + ".R", a + ".G", a + ".B"});
    } else if (a == "N") {
      out.insert(out.end(), {"N.X", "N.Y", "N.Z"});
    } else if (a == "Z") {
      out.push_back("Z");
    } else {
      fail(file, key, "unknown AOV '" + a + "' (expected beauty, direct, indirect, env, albedo, N, Z)");
    }
  }
  return out;
}

Shot load_shot(const std::filesystem::path& path_in) {
  const std::string path = path_in.string();
  const nlohmann::json j = detail::read_json_file(path);
  const std::filesystem::path dir = path_in.parent_path();
  auto resolve = [&](const std::string& p) { return (dir / p).lexically_normal(); };
  Shot s;
  s.source = path;
  JsonObject root(j, path, "");
  s.scene = resolve(root.string("scene"));
  if (root.has("transfer")) s.transfer = resolve(root.string("transfer"));
  {
    JsonObject f = root.object("frames");
    s.first = f.integer("start");
    s.last = f.integer("end");
    if (s.last < s.first) fail(path, f.key("end"), "must not be before frames.start");
    if (static_cast<long>(s.last) - s.first + 1 > kMaxShotFrames)
      fail(path, f.key("end"), "frames " + std::to_string(s.first) + " to " + std::to_string(s.last) + " are " +
                                   std::to_string(static_cast<long>(s.last) - s.first + 1) + " frames, more than the " +
                                   std::to_string(kMaxShotFrames) + " a shot may have");
    f.finish();
  }
  s.rate = root.number("rate", 24);
  if (!(s.rate > 0)) fail(path, "rate", "must be positive (frames per second)");
  s.output = resolve(root.string("output")).string();
  check_frame_pattern(s.output, path, "output");
  if (std::filesystem::path(s.output).extension() != ".exr") fail(path, "output", "must name .exr files");
  if (root.has("png")) {
    const auto& p = root.raw("png");
    if (p.is_boolean()) {
      s.png_beside = p.get<bool>();
    } else {
      s.png = resolve(root.string("png")).string();
      check_frame_pattern(s.png, path, "png");
      if (std::filesystem::path(s.png).extension() != ".png") fail(path, "png", "must name .png files");
    }
  }
  if (root.has("aovs")) {
    const auto& a = root.array("aovs");
    if (a.empty()) fail(path, "aovs", "must name at least one AOV");
    for (size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) fail(path, "aovs[" + std::to_string(i) + "]", "must be a string");
      s.aovs.push_back(a[i].get<std::string>());
    }
    aov_channels(s.aovs, path, "aovs");  // validates the names
    if (std::set<std::string>(s.aovs.begin(), s.aovs.end()).size() != s.aovs.size())
      fail(path, "aovs", "names an AOV twice");
  } else {
    s.aovs = {"beauty", "direct", "indirect", "albedo", "N", "Z"};
  }
  if (root.has("display")) {
    JsonObject d = root.object("display");
    DisplayOptions o;
    if (d.has("config")) o.config = resolve(d.string("config")).string();
    o.display = d.string("display", "");
    o.view = d.string("view", "");
    d.finish();
    s.display = o;
  }
  if (root.has("exposure")) s.exposure = parse_curve(root, "exposure", Kind::Number, Interpolation::Linear, s.first, s.rate);
  if (root.has("shadingRate")) s.shading_rate = parse_shading_rate(root.string("shadingRate"), path, "shadingRate");
  if (root.has("shadowMapSize"))
    s.shadow_map_size = check_shadow_map_size(root.integer("shadowMapSize"), path, "shadowMapSize");
  if (root.has("environment")) s.environment = parse_environment(root, dir, s.first, s.rate);
  s.keep_scene_lights = root.boolean("sceneLights", true);
  if (root.has("lights")) {
    const auto& lights = root.array("lights");
    std::set<std::string> names;
    for (size_t i = 0; i < lights.size(); ++i) {
      JsonObject o(lights[i], path, "lights[" + std::to_string(i) + "]");
      RigLight r;
      r.name = o.string("name");
      if (r.name.empty()) fail(path, o.key("name"), "must not be empty");
      if (!names.insert(r.name).second) fail(path, o.key("name"), "names light '" + r.name + "' twice");
      if (o.has("type")) {
        std::string t = o.string("type");
        if (t == "point") r.base.type = Light::Type::Point;
        else if (t == "spot") r.base.type = Light::Type::Spot;
        else if (t == "directional") r.base.type = Light::Type::Directional;
        else if (t == "rect") r.base.type = Light::Type::Rect;
        else fail(path, o.key("type"), "unknown light type '" + t + "' (expected point, spot, directional or rect)");
      }
      r.base.name = r.name;
      auto curve = [&](const char* k, Kind kind, Interpolation dflt) -> std::optional<Curve> {
        if (!o.has(k)) return std::nullopt;
        return parse_curve(o, k, kind, dflt, s.first, s.rate);
      };
      r.position = curve("position", Kind::Vector, Interpolation::Smooth);
      if (o.has("direction") && o.has("target")) fail(path, o.key("target"), "give either direction or target, not both");
      r.direction = curve("direction", Kind::Vector, Interpolation::Linear);
      r.target = curve("target", Kind::Vector, Interpolation::Smooth);
      if (o.has("color") && o.has("temperature")) fail(path, o.key("temperature"), "give either color or temperature, not both");
      r.color = curve("color", Kind::Vector, Interpolation::Linear);
      r.temperature = curve("temperature", Kind::Number, Interpolation::Linear);
      r.intensity = curve("intensity", Kind::Number, Interpolation::Linear);
      r.exposure = curve("exposure", Kind::Number, Interpolation::Linear);
      r.cone_angle = curve("coneAngle", Kind::Number, Interpolation::Linear);
      r.softness = curve("softness", Kind::Number, Interpolation::Linear);
      r.enabled = curve("enabled", Kind::Boolean, Interpolation::Step);
      r.base.shadows = o.boolean("shadows", true);
      bool has_size = o.has("size");
      float w = 0, h = 0;
      if (has_size) {
        const auto& sz = o.array("size");
        if (sz.size() != 2) fail(path, o.key("size"), "must be [width, height]");
        w = o.as_number(sz[0], o.key("size[0]"));
        h = o.as_number(sz[1], o.key("size[1]"));
        if (w <= 0 || h <= 0) fail(path, o.key("size"), "must be positive");
      }
      r.rect_w = w;
      r.rect_h = h;
      r.size_given = has_size;
      r.up_given = o.has("up");
      r.rect_up = o.vec3("up", Vec3(0, 1, 0));
      if (r.up_given && length2(r.rect_up) == 0) fail(path, o.key("up"), "must not be zero");
      r.typed = o.has("type");
      o.finish();
      s.rig.push_back(std::move(r));
    }
  }
  root.finish();
  return s;
}

void bind_shot(Shot& shot, const Scene& scene) {
  const std::string& path = shot.source;
  for (size_t i = 0; i < shot.rig.size(); ++i) {
    RigLight& r = shot.rig[i];
    std::string key = "lights[" + std::to_string(i) + "]";
    int found = -1;
    for (size_t k = 0; k < scene.lights.size(); ++k)
      if (scene.lights[k].name == r.name) found = static_cast<int>(k);
    if (found >= 0) {  // overrides a scene light: its static parameters are the base
      const Light& sl = scene.lights[static_cast<size_t>(found)];
      if (r.typed && r.base.type != sl.type)
        fail(path, key + ".type", "differs from the type of scene light '" + r.name + "'");
      bool shadows = r.base.shadows;
      r.base = sl;
      r.base.shadows = shadows && sl.shadows;
      r.scene_index = found;
      if (sl.type == Light::Type::Rect) {
        if (!r.size_given) {
          r.rect_w = length(sl.rect_u);
          r.rect_h = length(sl.rect_v);
        } else {  // resized in place, keeping the scene light's orientation
          r.base.rect_u = normalize(sl.rect_u) * r.rect_w;
          r.base.rect_v = normalize(sl.rect_v) * r.rect_h;
        }
        if (!r.up_given) r.rect_up = normalize(sl.rect_v);
      } else if (r.size_given) {
        fail(path, key + ".size", "only rect lights have a size");
      }
      continue;
    }
    if (!r.typed)
      fail(path, key + ".name",
           "no scene light is named '" + r.name + "'; a new light needs a type (point, spot, directional, rect)");
    Light::Type t = r.base.type;
    r.scene_index = -1;
    if (!r.intensity) fail(path, key + ".intensity", "missing required key");
    if (t != Light::Type::Directional && !r.position) fail(path, key + ".position", "missing required key");
    if (t != Light::Type::Point && !r.direction && !r.target)
      fail(path, key + ".direction", "missing required key (or give target)");
    if (t == Light::Type::Rect && !r.size_given) fail(path, key + ".size", "missing required key");
    if (t != Light::Type::Rect && r.size_given) fail(path, key + ".size", "only rect lights have a size");
  }
  if (shot.environment) {
    if (!scene.environment)
      fail(path, "environment", "the scene " + scene.source + " has no environment to key (give it one there)");
    if (!shot.environment->file.empty())
      shot.environment->map = detail::load_environment_map(shot.environment->file.string());
  }
  // The map's largest texel times each frame's intensity x 2^exposure x tint must stay in
  // float (environment_at checks the factor alone).
  float largest = 0;
  if (scene.environment)
    for (float v : (shot.environment && !shot.environment->map.data.empty() ? shot.environment->map
                                                                              : scene.environment->image).data)
      largest = std::max(largest, v);
  for (int f = shot.first; f <= shot.last; ++f) {
    shot.lights_at(scene, f);
    // As render --exposure: 2^500 is not a float.
    if (!(std::fabs(shot.exposure_at(f)) <= 64))
      fail(path, "exposure at frame " + std::to_string(f), "must be in [-64, 64] stops (as render --exposure)");
    const std::optional<EnvironmentLook> look = shot.environment_at(scene, f);
    if (look) {
      const double scale = double(look->intensity) * std::exp2(double(look->exposure)) *
                           double(max_component(look->tint)) * double(largest);
      if (!(scale <= detail::kMaxLightRadiance)) {
        char v[32], limit[32];
        std::snprintf(v, sizeof v, "%g", scale);
        std::snprintf(limit, sizeof limit, "%g", static_cast<double>(detail::kMaxLightRadiance));
        fail(path, "environment.intensity at frame " + std::to_string(f),
             std::string("the map's largest texel x intensity x 2^exposure x tint is ") + v +
                 ", over the largest supported, " + limit);
      }
    }
  }
}

}  // namespace relight
