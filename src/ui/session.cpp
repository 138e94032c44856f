// The interactive session's model: edits, undo, snapshots, saving (session.h).
#include "ui/session.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <numeric>

#include "core/color.h"
#include "core/error.h"
#include "core/fileio.h"
#include "scene/builder.h"
#include "scene/light_json.h"

namespace relight::ui {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ojson = nlohmann::ordered_json;  // files keep their keys' order

constexpr size_t kMaxUndo = 1000;

bool eq(const Vec3& a, const Vec3& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

bool same(const Light& a, const Light& b) {
  return a.name == b.name && a.type == b.type && eq(a.position, b.position) && eq(a.direction, b.direction) &&
         eq(a.color, b.color) && a.intensity == b.intensity && a.exposure == b.exposure &&
         a.cone_angle == b.cone_angle && a.softness == b.softness && eq(a.rect_u, b.rect_u) &&
         eq(a.rect_v, b.rect_v) && a.enabled == b.enabled && a.shadows == b.shadows;
}

bool same(const SessionLight& a, const SessionLight& b) {
  return same(a.light, b.light) && a.solo == b.solo && a.mute == b.mute && a.id == b.id &&
         a.size.x == b.size.x && a.size.y == b.size.y &&
         a.target.has_value() == b.target.has_value() && (!a.target || eq(*a.target, *b.target)) &&
         a.temperature == b.temperature;
}

bool same_rig(const std::vector<SessionLight>& a, const std::vector<SessionLight>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}

bool close_vec(const Vec3& a, const Vec3& b, float tol) {
  return max_abs(a - b) <= tol * std::max({1.0f, max_abs(a), max_abs(b)});
}

json exact_vec(const Vec3& v) {
  return json::array({static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)});
}
ojson vec_oj(const Vec3& v) { return ojson::array({json_float(v.x), json_float(v.y), json_float(v.z)}); }

// The keys of a light in the scene format, in the order files get them.
const std::vector<std::string>& all_keys() {
  static const std::vector<std::string> keys = {"name", "type", "position", "direction", "target", "size", "up",
                                                "color", "temperature", "intensity", "exposure", "coneAngle",
                                                "softness", "enabled", "shadows"};
  return keys;
}

// Whether the session's set() takes `k` for a light of type `t`.
bool takes(Light::Type t, const std::string& k) {
  if (k == "name" || k == "color" || k == "temperature" || k == "intensity" || k == "exposure" || k == "enabled" ||
      k == "shadows" || k == "position")
    return true;
  if (k == "direction" || k == "target") return t != Light::Type::Point;
  if (k == "coneAngle" || k == "softness") return t == Light::Type::Spot;
  if (k == "size" || k == "up") return t == Light::Type::Rect;
  return false;
}

std::string keys_of(Light::Type t) {
  std::string out;
  for (const std::string& k : all_keys())
    if (k != "type" && takes(t, k)) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// A 3-vector as the scene loader reads one (the same messages).
Vec3 vec3_value(const json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) fail("", where, "must be an array of 3 numbers");
  Vec3 r;
  for (int c = 0; c < 3; ++c) {
    const std::string at = where + "[" + std::to_string(c) + "]";
    if (!v[static_cast<size_t>(c)].is_number()) fail("", at, "must be a number");
    const double d = v[static_cast<size_t>(c)].get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3.4e38) fail("", at, "must be a finite number");
    r[c] = static_cast<float>(d);
  }
  return r;
}

// Reads `v` as a 3-vector when it is one (no error otherwise: the loader says why).
std::optional<Vec3> try_vec3(const json& v) {
  try {
    return vec3_value(v, "");
  } catch (const Error&) {
    return std::nullopt;
  }
}

bool target_ok(const SessionLight& e) {
  return e.target && e.light.type != Light::Type::Directional && e.light.type != Light::Type::Point &&
         eq(normalize(*e.target - e.light.position), e.light.direction);
}
bool temperature_ok(const SessionLight& e) {
  return e.temperature && eq(blackbody_rgb(*e.temperature), e.light.color);
}

// A light's full entry in the scene format, with its target and temperature where the artist
// gave them.
ojson size_oj(const SessionLight& e) { return ojson::array({json_float(e.size.x), json_float(e.size.y)}); }

ojson entry_json(const SessionLight& e) {
  json j = light_to_json(e.light);
  if (e.light.type == Light::Type::Rect) j["size"] = {json_float(e.size.x), json_float(e.size.y)};
  if (target_ok(e)) {
    j.erase("direction");
    j["target"] = json::array({json_float(e.target->x), json_float(e.target->y), json_float(e.target->z)});
  }
  if (temperature_ok(e)) {
    j.erase("color");
    j["temperature"] = json_float(*e.temperature);
  }
  ojson o = ojson::object();
  for (const std::string& k : all_keys())
    if (j.contains(k)) o[k] = ojson::parse(j[k].dump());
  return o;
}

// `original` (a scene file's entry that reads as `was`) with the parameters in which `e`
// differs from `was` rewritten, the rest as written.
ojson merged_entry(const ojson& original, const Light& was, const SessionLight& e) {
  ojson m = original;
  const Light& l = e.light;
  const Light::Type t = l.type;
  if (l.name != was.name) m["name"] = l.name;
  const bool moved = t != Light::Type::Directional && !eq(l.position, was.position);
  if (moved) m["position"] = vec_oj(l.position);
  const bool rect_changed = t == Light::Type::Rect && (!eq(l.rect_u, was.rect_u) || !eq(l.rect_v, was.rect_v));
  if (t != Light::Type::Point && (!eq(l.direction, was.direction) || (moved && m.contains("target")) || rect_changed)) {
    m.erase("target");
    m.erase("direction");
    if (target_ok(e)) m["target"] = vec_oj(*e.target);
    else m["direction"] = vec_oj(l.direction);
  }
  if (rect_changed) {
    m["size"] = size_oj(e);
    m["up"] = vec_oj(normalize(l.rect_v));
  }
  if (!eq(l.color, was.color)) {
    m.erase("color");
    m.erase("temperature");
    if (temperature_ok(e)) m["temperature"] = json_float(*e.temperature);
    else m["color"] = vec_oj(l.color);
  }
  if (l.intensity != was.intensity) m["intensity"] = json_float(l.intensity);
  if (l.exposure != was.exposure) m["exposure"] = json_float(l.exposure);
  if (t == Light::Type::Spot) {
    if (l.cone_angle != was.cone_angle) m["coneAngle"] = ojson::parse(light_to_json(l)["coneAngle"].dump());
    if (l.softness != was.softness) m["softness"] = json_float(l.softness);
  }
  if (l.enabled != was.enabled) m["enabled"] = l.enabled;
  if (l.shadows != was.shadows) m["shadows"] = l.shadows;
  return m;
}

ojson read_ojson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) fail(path.string(), "", "cannot open file");
  try {
    return ojson::parse(in);
  } catch (const ojson::exception& e) {
    fail(path.string(), "", std::string("malformed JSON: ") + e.what());
  }
}

void write_text(const fs::path& tmp, const fs::path& path, const std::string& text) {
  std::ofstream out(tmp, std::ios::binary);
  out << text;
  out.close();
  if (!out) fail(path.string(), "", "write failed (disk full?)");
}

fs::path folder(const fs::path& file) {
  fs::path d = file.parent_path();
  return fs::weakly_canonical(fs::absolute(d.empty() ? fs::path(".") : d));
}

// `p`, relative to `from`, made relative to `to` (absolute paths stay).
std::string rebase(const std::string& p, const fs::path& from, const fs::path& to) {
  fs::path q(p);
  if (q.is_absolute()) return p;
  fs::path abs = fs::weakly_canonical(from / q);
  fs::path rel = abs.lexically_relative(to);
  return rel.empty() ? abs.generic_string() : rel.generic_string();
}

void rebase_key(ojson& o, const std::string& k, const fs::path& from, const fs::path& to) {
  if (o.is_object() && o.contains(k) && o[k].is_string()) o[k] = rebase(o[k].get<std::string>(), from, to);
}

// An Error's message with the temporary's name replaced by the file's.
[[noreturn]] void rethrow_named(const Error& e, const fs::path& tmp, const fs::path& path) {
  std::string msg = e.what();
  const std::string t = tmp.string(), p = path.string();
  for (size_t at = msg.find(t); at != std::string::npos; at = msg.find(t, at + p.size()))
    msg.replace(at, t.size(), p);
  throw Error(msg);
}

// Adds a key {frame, value} to parameter `k` of a shot entry, replacing one at that frame; a
// constant or a parameter not given becomes a curve of that one key.
void put_key(ojson& entry, const std::string& k, ojson value, int frame, double first, double rate) {
  ojson key = ojson::object();
  key["frame"] = frame;
  key["value"] = std::move(value);
  if (!entry.contains(k) || !entry[k].is_object()) {
    entry[k] = ojson::object();
    entry[k]["keys"] = ojson::array({key});
    return;
  }
  ojson& keys = entry[k]["keys"];
  for (size_t i = 0; i < keys.size(); ++i) {
    const ojson& kj = keys[i];
    const double f = kj.contains("frame") ? kj["frame"].get<double>() : first + kj["time"].get<double>() * rate;
    if (std::fabs(f - frame) < 1e-9) {
      keys[i]["value"] = key["value"];
      return;
    }
    if (f > frame) {
      keys.insert(keys.begin() + static_cast<std::ptrdiff_t>(i), key);
      return;
    }
  }
  keys.push_back(key);
}

// A shot entry's "temperature" rewritten as the "color" it gives (so a colour can be keyed).
void temperature_to_color(ojson& entry) {
  auto rgb = [](const ojson& k) { return vec_oj(blackbody_rgb(std::clamp(k.get<float>(), 1000.0f, 40000.0f))); };
  ojson t = entry["temperature"];
  if (t.is_object()) {
    for (auto& key : t["keys"]) key["value"] = rgb(key["value"]);
  } else {
    t = rgb(t);
  }
  entry.erase("temperature");
  entry["color"] = t;
}

std::string frame_range(const Shot& s) {
  return "the shot's frames are " + std::to_string(s.first) + " to " + std::to_string(s.last);
}

// The scene light (index) each of Shot::lights_at's lights is; -1 for the shot's own lights.
std::vector<int> lights_at_scene_indices(const Shot& shot, size_t scene_lights) {
  std::vector<bool> overridden(scene_lights, false);
  for (const RigLight& r : shot.rig)
    if (r.scene_index >= 0) overridden[static_cast<size_t>(r.scene_index)] = true;
  std::vector<int> out;
  for (size_t i = 0; i < scene_lights; ++i)
    if (overridden[i] || shot.keep_scene_lights) out.push_back(static_cast<int>(i));
  for (const RigLight& r : shot.rig)
    if (r.scene_index < 0) out.push_back(-1);
  return out;
}

// The lights a frame renders (Session::effective_lights).
std::vector<Light> effective(const std::vector<SessionLight>& rig) {
  bool any_solo = false;
  for (const SessionLight& e : rig) any_solo = any_solo || e.solo;
  std::vector<Light> out;
  out.reserve(rig.size());
  for (const SessionLight& e : rig) {
    Light l = e.light;
    l.enabled = l.enabled && !e.mute && (!any_solo || e.solo);
    out.push_back(l);
  }
  return out;
}

constexpr float kDeg = kPi / 180.0f;

bool is_y(const Vec3& a) { return a.x == 0 && a.y == 1 && a.z == 0; }

// An environment's look as the session holds it: the rotation as an axis and an angle in degrees
// (the formats' own form). The plain "rotation" (no orientation) is about +Y; any other is read
// back off the rotation matrix (Shepperd's quaternion), the angle in [0, 180].
SessionEnvironment env_of(const Environment& env) {
  SessionEnvironment e;
  e.enabled = env.enabled;
  e.intensity = env.intensity;
  e.exposure = env.exposure;
  e.tint = env.tint;
  bool identity = true;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) identity = identity && env.orientation.m[i][k] == (i == k ? 1.0f : 0.0f);
  if (identity) {
    // The degrees the file gave (DEG with DEG * kDeg == rotation; of those within a few ulps
    // the shortest written), so the look turns exactly as the scene's.
    const float a0 = static_cast<float>(double(env.rotation) * 180 / M_PI);
    e.angle = a0;
    size_t best = SIZE_MAX;
    float down = a0, up = a0;
    for (int k = 0; k <= 4; ++k, down = std::nextafter(down, -INFINITY), up = std::nextafter(up, INFINITY))
      for (float a : {down, up}) {
        if (a * kDeg != env.rotation) continue;
        char buf[48];
        const size_t n = static_cast<size_t>(std::to_chars(buf, buf + sizeof buf, a).ptr - buf);
        if (n < best) best = n, e.angle = a;
      }
    return e;
  }
  const Mat3 r = env.rotation_matrix();
  auto m = [&](int i, int k) { return double(r.m[i][k]); };
  double w, x, y, z;
  const double tr = m(0, 0) + m(1, 1) + m(2, 2);
  if (tr > 0) {
    const double q = std::sqrt(tr + 1) * 2;
    w = q / 4, x = (m(2, 1) - m(1, 2)) / q, y = (m(0, 2) - m(2, 0)) / q, z = (m(1, 0) - m(0, 1)) / q;
  } else if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) {
    const double q = std::sqrt(1 + m(0, 0) - m(1, 1) - m(2, 2)) * 2;
    w = (m(2, 1) - m(1, 2)) / q, x = q / 4, y = (m(0, 1) + m(1, 0)) / q, z = (m(0, 2) + m(2, 0)) / q;
  } else if (m(1, 1) > m(2, 2)) {
    const double q = std::sqrt(1 + m(1, 1) - m(0, 0) - m(2, 2)) * 2;
    w = (m(0, 2) - m(2, 0)) / q, x = (m(0, 1) + m(1, 0)) / q, y = q / 4, z = (m(1, 2) + m(2, 1)) / q;
  } else {
    const double q = std::sqrt(1 + m(2, 2) - m(0, 0) - m(1, 1)) * 2;
    w = (m(1, 0) - m(0, 1)) / q, x = (m(0, 2) + m(2, 0)) / q, y = (m(1, 2) + m(2, 1)) / q, z = q / 4;
  }
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  const double s = std::sqrt(x * x + y * y + z * z);
  if (!(s > 1e-12)) return e;  // (no turn at all)
  // R = rot(a, theta) = rot(-a, -theta): the environment turns by -angle about axis = -a.
  e.axis = Vec3(static_cast<float>(-x / s), static_cast<float>(-y / s), static_cast<float>(-z / s));
  e.angle = static_cast<float>(2 * std::atan2(s, w) * 180 / M_PI);
  return e;
}

bool same_env(const std::optional<SessionEnvironment>& a, const std::optional<SessionEnvironment>& b) {
  return a.has_value() == b.has_value() && (!a || *a == *b);
}

// The rotation in the formats' form: degrees about +Y, or {"axis": [x, y, z], "angle": DEG}.
ojson rotation_oj(const SessionEnvironment& e) {
  if (is_y(e.axis)) return json_float(e.angle);
  ojson r = ojson::object();
  r["axis"] = vec_oj(e.axis);
  r["angle"] = json_float(e.angle);
  return r;
}

// intensity x 2^exposure x tint within what frames can hold (as the scene and shot loaders check).
void check_env_scale(const SessionEnvironment& e, const std::string& file, const std::string& key) {
  const double scale = double(e.intensity) * std::exp2(double(e.exposure)) * double(max_component(e.tint));
  if (!(scale <= detail::kMaxLightRadiance)) {
    char v[32], limit[32];
    std::snprintf(v, sizeof v, "%g", scale);
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(detail::kMaxLightRadiance));
    fail(file, key, std::string("intensity x 2^exposure x tint is ") + v + ", over the largest supported, " + limit);
  }
}

// Two looks the same up to float round-off (a saved one read back against the session's).
bool same_look(const EnvironmentLook& a, const EnvironmentLook& b, float tol = 2e-6f) {
  auto close = [&](float x, float y) { return std::fabs(x - y) <= tol * std::max({1.0f, std::fabs(x), std::fabs(y)}); };
  if (a.enabled != b.enabled || !close(a.intensity, b.intensity) || !close(a.exposure, b.exposure) ||
      !close_vec(a.tint, b.tint, tol))
    return false;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      if (std::fabs(a.rotation.m[i][k] - b.rotation.m[i][k]) > 1e-5f) return false;
  return true;
}

EnvironmentLook look_of(const Environment& env) {
  EnvironmentLook l;
  l.enabled = env.enabled, l.intensity = env.intensity, l.exposure = env.exposure, l.tint = env.tint;
  l.rotation = env.rotation_matrix();
  return l;
}

}  // namespace

Mat3 SessionEnvironment::rotation() const { return Mat3::rotate_axis_angle(axis, -angle * kDeg); }

EnvironmentLook SessionEnvironment::look() const {
  EnvironmentLook l;
  l.enabled = enabled, l.intensity = intensity, l.exposure = exposure, l.tint = tint;
  l.rotation = rotation();
  return l;
}

bool operator==(const SessionEnvironment& a, const SessionEnvironment& b) {
  return a.enabled == b.enabled && a.intensity == b.intensity && a.exposure == b.exposure && eq(a.tint, b.tint) &&
         eq(a.axis, b.axis) && a.angle == b.angle;
}

bool same_light(const Light& a, const Light& b, float tol) {
  auto close = [&](float x, float y) {
    return std::fabs(x - y) <= tol * std::max({1.0f, std::fabs(x), std::fabs(y)});
  };
  if (a.name != b.name || a.type != b.type || a.enabled != b.enabled || a.shadows != b.shadows) return false;
  if (!close(a.intensity, b.intensity) || !close(a.exposure, b.exposure) || !close_vec(a.color, b.color, tol))
    return false;
  if (a.type != Light::Type::Directional && !close_vec(a.position, b.position, tol)) return false;
  if (a.type != Light::Type::Point && !close_vec(a.direction, b.direction, tol)) return false;
  if (a.type == Light::Type::Spot && (!close(a.cone_angle, b.cone_angle) || !close(a.softness, b.softness)))
    return false;
  if (a.type == Light::Type::Rect && (!close_vec(a.rect_u, b.rect_u, tol) || !close_vec(a.rect_v, b.rect_v, tol)))
    return false;
  return true;
}

// ---- Opening --------------------------------------------------------------------------------

// The scene file (its JSON, when it is one, is what save_scene rewrites), lights and bounds.
void Session::take_scene(const fs::path& path, const Scene& scene) {
  scene_path_ = path;
  std::string ext = scene_path_.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  if (ext == ".json") scene_json_ = scene_path_;
  scene_lights_ = scene.lights;
  if (scene.environment) scene_env_ = env_of(*scene.environment);
  bounds_min_ = scene.bounds_min;
  bounds_max_ = scene.bounds_max;
}

Session::Session(const Scene& scene) {
  take_scene(scene.source, scene);
  std::vector<int> indices(scene.lights.size());
  std::iota(indices.begin(), indices.end(), 0);
  state_.env = scene_env_;
  open(scene.lights, indices);
}

Session::Session(const Shot& shot, const Scene& scene, int frame) {
  take_scene(shot.scene.empty() ? fs::path(scene.source) : shot.scene, scene);
  shot_scene_.source = scene.source;
  shot_scene_.lights = scene.lights;
  if (scene.environment) {  // (what Shot::environment_at reads: the look, not the map)
    shot_scene_.environment = *scene.environment;
    shot_scene_.environment->image = Image();
  }
  shot_ = shot;
  bind_shot(*shot_, shot_scene_);
  if (frame < shot.first || frame > shot.last)
    fail(shot.source, "frame",
         "frame " + std::to_string(frame) + " is outside the shot (" + frame_range(shot) + ")");
  state_.frame = frame;
  state_.env = shot_environment_at(*shot_, frame);
  base_ = shot_->lights_at(shot_scene_, frame);
  base_scene_index_ = lights_at_scene_indices(*shot_, scene_lights_.size());
  open(base_, base_scene_index_);
  for (const SessionLight& e : state_.lights) base_ids_.push_back(e.id);
}

void Session::open(const std::vector<Light>& lights, const std::vector<int>& scene_indices) {
  // Unique, non-empty names: the first light of a name keeps it; the others (and unnamed ones)
  // get one of their own.
  std::set<std::string> taken;
  for (const Light& l : lights)
    if (!l.name.empty()) taken.insert(l.name);
  std::set<std::string> used;
  for (size_t b = 0; b < lights.size(); ++b) {
    SessionLight e;
    e.light = lights[b];
    std::string& n = e.light.name;
    if (n.empty() || used.count(n)) {
      const std::string stem = n.empty() ? std::string(light_type_name(e.light.type)) : n;
      for (int k = n.empty() ? 1 : 2;; ++k) {
        std::string c = stem + "_" + std::to_string(k);
        if (!taken.count(c)) {
          n = c;
          break;
        }
      }
      taken.insert(n);
    }
    used.insert(n);
    e.size = Vec2{length(e.light.rect_u), length(e.light.rect_v)};
    e.id = next_id_++;
    origins_[e.id] = Origin{scene_indices[b], shot_ ? static_cast<int>(b) : -1, n};
    state_.lights.push_back(e);
  }
  state_.revision = next_revision_++;
  clean_ = {state_.revision};
}

// ---- The rig --------------------------------------------------------------------------------

const SessionLight& Session::at(size_t i) const {
  if (i >= state_.lights.size())
    fail("", "lights[" + std::to_string(i) + "]",
         "no light at index " + std::to_string(i) + " (the rig has " + std::to_string(state_.lights.size()) + ")");
  return state_.lights[i];
}

const Light& Session::light(size_t i) const { return at(i).light; }

std::string Session::who(size_t i) const { return "lights '" + at(i).light.name + "'"; }

std::optional<size_t> Session::find(const std::string& name) const {
  for (size_t i = 0; i < state_.lights.size(); ++i)
    if (state_.lights[i].light.name == name) return i;
  return std::nullopt;
}

size_t Session::index_of(const std::string& name) const {
  if (auto i = find(name)) return *i;
  std::string names;
  for (const SessionLight& e : state_.lights) names += (names.empty() ? "" : ", ") + e.light.name;
  fail("", "lights '" + name + "'", "no light has this name (the rig: " + (names.empty() ? "none" : names) + ")");
}

std::vector<Light> Session::effective_lights() const { return effective(state_.lights); }

bool Session::lit(size_t i) const {
  at(i);
  return effective_lights()[i].enabled;
}

// ---- Selection ------------------------------------------------------------------------------

void Session::select(size_t i, bool extend) {
  at(i);
  if (!extend) state_.selection.clear();
  state_.selection.insert(i);
  state_.primary = i;
  ++changes_;
}

void Session::select(const std::string& name, bool extend) { select(index_of(name), extend); }

void Session::deselect(size_t i) {
  at(i);
  state_.selection.erase(i);
  if (state_.primary == i)
    state_.primary = state_.selection.empty() ? std::nullopt : std::optional<size_t>(*state_.selection.rbegin());
  ++changes_;
}

void Session::select_all() {
  for (size_t i = 0; i < state_.lights.size(); ++i) state_.selection.insert(i);
  if (!state_.primary && !state_.lights.empty()) state_.primary = 0;
  ++changes_;
}

void Session::clear_selection() {
  state_.selection.clear();
  state_.primary.reset();
  ++changes_;
}

// ---- Edits ----------------------------------------------------------------------------------

template <class F>
void Session::edit(const std::string& label, F&& fn) {
  State next = state_;
  fn(next);
  commit(label, std::move(next));
}

void Session::commit(const std::string& label, State next) {
  if (same_rig(next.lights, state_.lights) && next.frame == state_.frame && same_env(next.env, state_.env)) {
    // Nothing to undo (a value set to what it was); the selection may still have moved.
    if (next.selection != state_.selection || next.primary != state_.primary) {
      state_.selection = std::move(next.selection);
      state_.primary = next.primary;
      ++changes_;
    }
    return;
  }
  next.revision = next_revision_++;
  redo_.clear();
  if (gesture_depth_ == 0) {
    undo_.push_back(Step{label, state_, next});
    if (undo_.size() > kMaxUndo) undo_.erase(undo_.begin());
  }
  state_ = std::move(next);
  ++changes_;
}

size_t Session::add(Light::Type type) {
  std::set<std::string> taken;
  for (const SessionLight& e : state_.lights) taken.insert(e.light.name);
  const std::string stem = light_type_name(type);
  std::string name;
  for (int k = 1;; ++k)
    if (!taken.count(name = stem + "_" + std::to_string(k))) break;
  // At the centre of the bounds, shining down, about 1 W/m^2 half the scene's size away.
  const Vec3 centre = (bounds_min_ + bounds_max_) * 0.5f;
  float size = length(bounds_max_ - bounds_min_);
  if (!(size > 0) || !std::isfinite(size)) size = 1;
  json j = {{"type", stem}, {"name", name}};
  if (type != Light::Type::Directional) j["position"] = exact_vec(centre);
  if (type != Light::Type::Point) j["direction"] = {0, -1, 0};
  switch (type) {
    case Light::Type::Point: j["intensity"] = json_float(0.25f * size * size); break;
    case Light::Type::Spot:
      j["intensity"] = json_float(0.25f * size * size);
      j["coneAngle"] = 30;
      j["softness"] = 0.2;
      break;
    case Light::Type::Directional: j["intensity"] = 1; break;
    case Light::Type::Rect:
      j["intensity"] = 6.25;  // L A / d^2 = 1 W/m^2 for a rect a fifth of the size, half of it away
      j["size"] = {json_float(size / 5), json_float(size / 5)};
      break;
  }
  SessionLight e;
  e.light = light_from_json(j, "", "lights '" + name + "'");
  if (type == Light::Type::Directional) e.light.position = centre;  // where its gizmo is drawn
  if (type == Light::Type::Rect) e.size = Vec2{size / 5, size / 5};
  e.id = next_id_++;
  size_t index = state_.lights.size();
  edit("Add " + name, [&](State& s) {
    s.lights.push_back(e);
    s.selection = {index};
    s.primary = index;
  });
  return index;
}

std::vector<size_t> Session::duplicate(std::set<size_t> which) {
  if (which.empty()) return {};
  for (size_t i : which) at(i);
  std::set<std::string> taken;
  for (const SessionLight& e : state_.lights) taken.insert(e.light.name);
  std::vector<SessionLight> copies;
  for (size_t i : which) {
    SessionLight c = state_.lights[i];
    const std::string stem = c.light.name + "_copy";
    std::string n = stem;
    for (int k = 2; taken.count(n); ++k) n = stem + std::to_string(k);
    taken.insert(n);
    c.light.name = n;
    c.id = next_id_++;
    copies.push_back(c);
  }
  const size_t insert_at = *which.rbegin() + 1;
  std::vector<size_t> out;
  for (size_t k = 0; k < copies.size(); ++k) out.push_back(insert_at + k);
  const std::string label = copies.size() == 1 ? "Duplicate " + state_.lights[*which.begin()].light.name
                                               : "Duplicate " + std::to_string(copies.size()) + " lights";
  edit(label, [&](State& s) {
    s.lights.insert(s.lights.begin() + static_cast<std::ptrdiff_t>(insert_at), copies.begin(), copies.end());
    s.selection = std::set<size_t>(out.begin(), out.end());
    s.primary = out.back();
  });
  return out;
}

void Session::remove(std::set<size_t> which) {
  if (which.empty()) return;
  for (size_t i : which) at(i);
  const std::string label = which.size() == 1 ? "Delete " + state_.lights[*which.begin()].light.name
                                              : "Delete " + std::to_string(which.size()) + " lights";
  edit(label, [&](State& s) {
    for (auto it = which.rbegin(); it != which.rend(); ++it)
      s.lights.erase(s.lights.begin() + static_cast<std::ptrdiff_t>(*it));
    s.selection.clear();
    s.primary.reset();
  });
}

void Session::rename(size_t i, const std::string& name) {
  const std::string old = at(i).light.name;
  edit("Rename " + old + " to " + name, [&](State& s) { apply_set(s, i, json{{"name", name}}); });
}

void Session::apply_set(State& s, size_t i, const json& values) const {
  SessionLight& e = s.lights[i];
  Light& l = e.light;
  const Light::Type t = l.type;
  const std::string w = "lights '" + l.name + "'";
  if (!values.is_object() || values.empty()) fail("", w, "set needs an object of {key: value, ...}");
  const std::string kind = light_type_name(t);
  for (auto it = values.begin(); it != values.end(); ++it) {
    const std::string& k = it.key();
    if (k == "type") fail("", w + ".type", "a light's type cannot change (add a light of the other type)");
    if (std::find(all_keys().begin(), all_keys().end(), k) == all_keys().end())
      fail("", w + "." + k, "unknown key (a " + kind + " light's keys: " + keys_of(t) + ")");
    if (!takes(t, k)) fail("", w + "." + k, "a " + kind + " light has no " + k + " (its keys: " + keys_of(t) + ")");
  }
  auto has = [&](const char* k) { return values.contains(k); };
  if (has("direction") && has("target")) fail("", w + ".target", "give either direction or target, not both");
  if (has("color") && has("temperature")) fail("", w + ".temperature", "give either color or temperature, not both");
  const bool directional = t == Light::Type::Directional;
  const bool aims = has("direction") || has("target");

  // The light in the scene format with the new values, read back as the scene loader reads a
  // light: its validation and messages. Only the parameters given are then taken from it.
  json j = light_to_json(l);
  if (t == Light::Type::Rect) j["size"] = {json_float(e.size.x), json_float(e.size.y)};
  for (auto it = values.begin(); it != values.end(); ++it) {
    const std::string& k = it.key();
    if (directional && (k == "position" || k == "target")) continue;  // the gizmo's point: not in the format
    if (k == "target") j.erase("direction");
    if (k == "temperature") j.erase("color");
    j[k] = *it;
  }
  if (t == Light::Type::Rect && aims && !has("up")) {
    // The rect keeps its up (its v edge) unless it is aimed along it: then up turns with it.
    const Vec3 v = normalize(l.rect_v);
    std::optional<Vec3> d;
    if (has("direction")) d = try_vec3(values["direction"]);
    else if (auto p = try_vec3(values["target"]))
      d = *p - (has("position") ? try_vec3(values["position"]).value_or(l.position) : l.position);
    if (d && length2(*d) > 0) {
      const float c = dot(v, normalize(*d));
      if (std::fabs(c) > 0.999f) j["up"] = exact_vec(l.direction * (c > 0 ? -1.0f : 1.0f));
    }
  }
  const Light p = light_from_json(j, "", w);

  if (has("name")) {
    const std::string& n = p.name;
    if (n.empty()) fail("", w + ".name", "must not be empty");
    for (size_t k = 0; k < s.lights.size(); ++k)
      if (k != i && s.lights[k].light.name == n) fail("", w + ".name", "'" + n + "' is the name of another light");
    l.name = n;
  }
  if (has("position")) {
    l.position = directional ? vec3_value(values["position"], w + ".position") : p.position;
    if (!has("target")) e.target.reset();
  }
  if (has("direction")) {
    l.direction = p.direction;
    e.target.reset();
  }
  if (has("target")) {
    const Vec3 target = vec3_value(values["target"], w + ".target");
    if (directional) {
      const Vec3 d = target - l.position;
      if (length2(d) == 0) fail("", w + ".target", "gives a zero-length direction");
      l.direction = normalize(d);
    } else {
      l.direction = p.direction;
    }
    e.target = target;
  }
  if (t == Light::Type::Rect) {
    if (aims || has("up")) {
      l.rect_u = p.rect_u;
      l.rect_v = p.rect_v;
    } else if (has("size")) {  // resized in place
      l.rect_u = normalize(l.rect_u) * static_cast<float>(values["size"][0].get<double>());
      l.rect_v = normalize(l.rect_v) * static_cast<float>(values["size"][1].get<double>());
    }
    if (has("size")) {
      e.size.x = static_cast<float>(values["size"][0].get<double>());
      e.size.y = static_cast<float>(values["size"][1].get<double>());
    }
  }
  if (has("color")) {
    l.color = p.color;
    e.temperature.reset();
  }
  if (has("temperature")) {
    l.color = p.color;
    e.temperature = static_cast<float>(values["temperature"].get<double>());
  }
  if (has("intensity")) l.intensity = p.intensity;
  if (has("exposure")) l.exposure = p.exposure;
  if (has("coneAngle")) l.cone_angle = p.cone_angle;
  if (has("softness")) l.softness = p.softness;
  if (has("enabled")) l.enabled = p.enabled;
  if (has("shadows")) l.shadows = p.shadows;
  // The light as a whole (an exposure that takes it past the largest radiance, ...).
  light_from_json(light_to_json(l), "", "lights '" + l.name + "'");
}

void Session::set(size_t i, const std::string& key, const nlohmann::json& value) {
  const std::string name = at(i).light.name;
  edit("Set " + key + " of " + name, [&](State& s) { apply_set(s, i, json{{key, value}}); });
}

void Session::set(size_t i, const nlohmann::json& values) {
  const std::string name = at(i).light.name;
  std::string label = "Set " + name;
  if (values.is_object() && values.size() == 1) label = "Set " + values.begin().key() + " of " + name;
  edit(label, [&](State& s) { apply_set(s, i, values); });
}

void Session::set_enabled(size_t i, bool on) {
  const std::string name = at(i).light.name;
  edit((on ? "Enable " : "Disable ") + name, [&](State& s) { s.lights[i].light.enabled = on; });
}

void Session::set_solo(size_t i, bool on) {
  const std::string name = at(i).light.name;
  edit((on ? "Solo " : "Unsolo ") + name, [&](State& s) { s.lights[i].solo = on; });
}

void Session::set_mute(size_t i, bool on) {
  const std::string name = at(i).light.name;
  edit((on ? "Mute " : "Unmute ") + name, [&](State& s) { s.lights[i].mute = on; });
}

// Sets `flag` (solo or mute) on all of `which`, or clears it when all of them have it.
void Session::toggle(const std::set<size_t>& which, bool SessionLight::*flag, const char* on, const char* off) {
  if (which.empty()) return;
  bool all = true;
  for (size_t i : which) all = all && at(i).*flag;
  const std::string what = which.size() == 1 ? at(*which.begin()).light.name : std::to_string(which.size()) + " lights";
  edit(std::string(all ? off : on) + " " + what, [&](State& s) {
    for (size_t i : which) s.lights[i].*flag = !all;
  });
}

void Session::toggle_solo(const std::set<size_t>& which) { toggle(which, &SessionLight::solo, "Solo", "Unsolo"); }
void Session::toggle_mute(const std::set<size_t>& which) { toggle(which, &SessionLight::mute, "Mute", "Unmute"); }

void Session::dim(const std::set<size_t>& which, float factor) {
  if (!(factor >= 0) || !std::isfinite(factor)) fail("", "dim", "the factor must be a finite number >= 0");
  if (which.empty()) return;
  for (size_t i : which) at(i);
  const std::string what = which.size() == 1 ? at(*which.begin()).light.name : std::to_string(which.size()) + " lights";
  edit("Dim " + what, [&](State& s) {
    for (size_t i : which) {
      Light& l = s.lights[i].light;
      l.intensity *= factor;
      light_from_json(light_to_json(l), "", "lights '" + l.name + "'");
    }
  });
}

void Session::move(size_t i, const Vec3& position) {
  const std::string name = at(i).light.name;
  edit("Move " + name, [&](State& s) { apply_set(s, i, json{{"position", exact_vec(position)}}); });
}

void Session::aim(size_t i, const Vec3& target) {
  const std::string name = at(i).light.name;
  edit("Aim " + name, [&](State& s) { apply_set(s, i, json{{"target", exact_vec(target)}}); });
}

void Session::place(size_t i, const Vec3& point, const Vec3& normal, float distance) {
  const std::string w = who(i);
  if (!(distance > 0) || !std::isfinite(distance))
    fail("", w + ".position", "place needs a distance > 0 off the surface");
  const Vec3 n = normalize(normal);
  if (length2(n) == 0) fail("", w + ".position", "place needs a non-zero surface normal");
  json values = {{"position", exact_vec(point + n * distance)}};
  if (at(i).light.type != Light::Type::Point) values["target"] = exact_vec(point);
  edit("Place " + at(i).light.name, [&](State& s) { apply_set(s, i, values); });
}

void Session::set_environment(const nlohmann::json& values) {
  if (!state_.env) fail("", "environment", "the scene has no environment (give it one in the scene file)");
  if (!values.is_object() || values.empty())
    fail("", "environment", "set needs an object of {key: value, ...} (enabled, intensity, exposure, tint, rotation)");
  SessionEnvironment e = *state_.env;
  auto number = [&](const json& v, const std::string& where) {
    if (!v.is_number()) fail("", where, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3.4e38) fail("", where, "must be a finite number");
    return static_cast<float>(d);
  };
  for (auto it = values.begin(); it != values.end(); ++it) {
    const std::string& k = it.key();
    const std::string w = "environment." + k;
    const json& v = *it;
    if (k == "enabled") {
      if (!v.is_boolean()) fail("", w, "must be true or false");
      e.enabled = v.get<bool>();
    } else if (k == "intensity") {
      e.intensity = number(v, w);
      if (e.intensity < 0) fail("", w, "must not be negative");
    } else if (k == "exposure") {
      e.exposure = number(v, w);
    } else if (k == "tint") {
      e.tint = vec3_value(v, w);
      if (e.tint.x < 0 || e.tint.y < 0 || e.tint.z < 0) fail("", w, "must not be negative");
    } else if (k == "rotation") {
      if (v.is_number()) {
        e.axis = Vec3(0, 1, 0);
        e.angle = number(v, w);
      } else if (v.is_object()) {
        for (auto r = v.begin(); r != v.end(); ++r)
          if (r.key() != "axis" && r.key() != "angle") fail("", w + "." + r.key(), "unknown key (a rotation has axis and angle)");
        if (!v.contains("axis")) fail("", w + ".axis", "missing required key");
        if (!v.contains("angle")) fail("", w + ".angle", "missing required key");
        const Vec3 a = vec3_value(v["axis"], w + ".axis");
        if (!(max_abs(a) > 0)) fail("", w + ".axis", "must not be the zero vector");
        const Vec3 unit = normalize(a);
        if (!close_vec(unit, e.axis, 1e-6f)) e.axis = unit;
        e.angle = number(v["angle"], w + ".angle");
      } else {
        fail("", w, R"(must be degrees about +Y or {"axis": [x, y, z], "angle": degrees})");
      }
    } else {
      fail("", w, "unknown key (the environment's keys: enabled, intensity, exposure, tint, rotation)");
    }
  }
  check_env_scale(e, "", values.contains("exposure") ? "environment.exposure" : "environment.intensity");
  const std::string k = values.size() == 1 ? values.begin().key() : "";
  const std::string label = k == "enabled"    ? (e.enabled ? "Environment on" : "Environment off")
                            : k == "rotation" ? "Turn environment"
                            : k.empty()       ? "Set environment"
                                              : "Set environment " + k;
  edit(label, [&](State& s) { s.env = e; });
}

std::optional<SessionEnvironment> Session::shot_environment_at(const Shot& shot, int frame) const {
  if (!shot_scene_.environment) return std::nullopt;
  const std::optional<EnvironmentLook> look = shot.environment_at(shot_scene_, frame);
  SessionEnvironment e = env_of(*shot_scene_.environment);
  e.enabled = look->enabled, e.intensity = look->intensity, e.exposure = look->exposure, e.tint = look->tint;
  if (shot.environment && shot.environment->angle) {  // (it replaces the scene's rotation)
    e.axis = shot.environment->axis;
    e.angle = shot.environment->angle->evaluate(frame).x;
  }
  return e;
}

void Session::restore_snapshot(const std::string& name) {
  auto it = snapshots_.find(name);
  if (it == snapshots_.end()) fail("", "snapshot '" + name + "'", "no snapshot has this name");
  const State snap = it->second;
  edit("Restore " + name, [&](State& s) {
    s.lights = snap.lights;
    s.env = snap.env;
    s.frame = snap.frame;
    s.selection.clear();
    s.primary.reset();
  });
}

void Session::set_frame(int frame) {
  if (!shot_) fail("", "frame", "a scene session has no frames (open a shot)");
  if (frame < shot_->first || frame > shot_->last)
    fail(shot_->source, "frame",
         "frame " + std::to_string(frame) + " is outside the shot (" + frame_range(*shot_) + ")");
  if (frame == state_.frame) return;
  const std::vector<Light> lights = shot_->lights_at(shot_scene_, frame);
  const std::optional<SessionEnvironment> look = shot_environment_at(*shot_, frame);
  edit("Frame " + std::to_string(frame), [&](State& s) {
    std::vector<SessionLight> rig;
    for (size_t b = 0; b < lights.size(); ++b) {
      SessionLight e;
      e.id = base_ids_[b];
      e.light = lights[b];
      if (const Origin* o = origin(e.id)) e.light.name = o->name;
      for (const SessionLight& old : s.lights)
        if (old.id == e.id) e.solo = old.solo, e.mute = old.mute;
      rig.push_back(e);
    }
    std::set<std::string> selected;
    for (size_t i : s.selection) selected.insert(s.lights[i].light.name);
    const std::string primary = s.primary ? s.lights[*s.primary].light.name : std::string();
    s.selection.clear();
    s.primary.reset();
    for (size_t i = 0; i < rig.size(); ++i) {
      if (selected.count(rig[i].light.name)) s.selection.insert(i);
      if (!primary.empty() && rig[i].light.name == primary) s.primary = i;
    }
    s.lights = std::move(rig);
    s.env = look;
    s.frame = frame;
  });
  clean_.insert(state_.revision);  // the shot's own lights and look at the frame: nothing to save
}

const Session::Origin* Session::origin(uint64_t id) const {
  auto it = origins_.find(id);
  return it == origins_.end() ? nullptr : &it->second;
}

// ---- Gestures and undo ----------------------------------------------------------------------

void Session::begin_gesture(const std::string& label) {
  if (gesture_depth_++ > 0) return;
  gesture_label_ = label;
  gesture_before_ = state_;
}

void Session::end_gesture() {
  if (gesture_depth_ == 0) return;
  if (--gesture_depth_ > 0) return;
  if (same_rig(state_.lights, gesture_before_.lights) && state_.frame == gesture_before_.frame &&
      same_env(state_.env, gesture_before_.env)) {
    state_.revision = gesture_before_.revision;  // moved and put back: nothing to undo
    return;
  }
  undo_.push_back(Step{gesture_label_, gesture_before_, state_});
  if (undo_.size() > kMaxUndo) undo_.erase(undo_.begin());
}

void Session::cancel_gesture() {
  if (gesture_depth_ == 0) return;
  gesture_depth_ = 0;
  state_ = gesture_before_;
  ++changes_;
}

// Undo and redo: the last step of `from` moves to `to`, the rig as the step had it before
// (undo) or after (redo). An open gesture ends first.
bool Session::step(std::vector<Step>& from, std::vector<Step>& to, bool before) {
  if (gesture_depth_ > 0) {
    gesture_depth_ = 1;
    end_gesture();
  }
  if (from.empty()) return false;
  Step step = std::move(from.back());
  from.pop_back();
  state_ = before ? step.before : step.after;
  to.push_back(std::move(step));
  ++changes_;
  return true;
}

bool Session::undo() { return step(undo_, redo_, true); }
bool Session::redo() { return step(redo_, undo_, false); }

std::string Session::undo_label() const { return undo_.empty() ? std::string() : undo_.back().label; }
std::string Session::redo_label() const { return redo_.empty() ? std::string() : redo_.back().label; }

// ---- Snapshots ------------------------------------------------------------------------------

void Session::snapshot(const std::string& name) {
  if (name.empty()) fail("", "snapshot", "a snapshot needs a name");
  if (!snapshots_.count(name)) snapshot_order_.push_back(name);
  snapshots_[name] = state_;
}

std::vector<std::string> Session::snapshot_names() const { return snapshot_order_; }

std::vector<Light> Session::snapshot_lights(const std::string& name) const {
  auto it = snapshots_.find(name);
  if (it == snapshots_.end()) fail("", "snapshot '" + name + "'", "no snapshot has this name");
  return effective(it->second.lights);
}

void Session::remove_snapshot(const std::string& name) {
  snapshots_.erase(name);
  snapshot_order_.erase(std::remove(snapshot_order_.begin(), snapshot_order_.end(), name), snapshot_order_.end());
}

// ---- Saving ---------------------------------------------------------------------------------

void Session::save_scene(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::string ext = path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  if (ext != ".json") fail(file, "", "a saved scene or rig is a .json file");
  std::error_code ec;
  if (fs::exists(path, ec) && fs::exists(scene_path_, ec) && fs::equivalent(path, scene_path_, ec) &&
      (shot_ || scene_json_.empty()))
    fail(file, "", shot_ ? "is the shot's scene: save the shot's look with a keyframe, or the scene as another file"
                         : "is the scene itself");

  if (scene_json_.empty()) {
    // A glTF scene: a rig file, a one-frame shot over it with the whole rig.
    const fs::path to = folder(path);
    ojson root = ojson::object();
    const fs::path scene_abs = fs::weakly_canonical(fs::absolute(scene_path_));
    const fs::path rel = scene_abs.lexically_relative(to);
    root["scene"] = rel.empty() ? scene_abs.generic_string() : rel.generic_string();
    root["frames"] = ojson{{"start", 1}, {"end", 1}};
    std::string stem = path.filename().string();
    stem = stem.substr(0, stem.find('.'));
    root["output"] = stem + ".####.exr";
    root["sceneLights"] = false;
    root["lights"] = ojson::array();
    for (const SessionLight& e : state_.lights) root["lights"].push_back(entry_json(e));
    atomic_write(path, [&](const fs::path& tmp) {
      write_text(tmp, path, root.dump(2) + "\n");
      try {
        Scene only;  // (lights_at and bind_shot read only the scene's lights)
        only.lights = scene_lights_;
        Shot s = load_shot(tmp);
        bind_shot(s, only);
        const std::vector<Light> got = s.lights_at(only, 1);
        if (got.size() != state_.lights.size())
          fail(file, "lights", "the rig file does not read back as the rig (please report)");
        for (const SessionLight& e : state_.lights) {
          auto g = std::find_if(got.begin(), got.end(), [&](const Light& x) { return x.name == e.light.name; });
          if (g == got.end() || !same_light(*g, e.light))
            fail(file, "lights '" + e.light.name + "'", "does not read back as the session has it (please report)");
        }
      } catch (const Error& e) {
        rethrow_named(e, tmp, path);
      }
    });
    clean_ = {state_.revision};
    return;
  }

  ojson root = read_ojson(scene_json_);
  if (!root.is_object()) fail(scene_json_.string(), "(top level)", "must be an object");
  const ojson none = ojson::array();
  const ojson& original = root.contains("lights") && root["lights"].is_array() ? root["lights"] : none;
  ojson entries = ojson::array();
  for (size_t k = 0; k < state_.lights.size(); ++k) {
    const SessionLight& e = state_.lights[k];
    const std::string key = "lights[" + std::to_string(k) + "]";
    const Origin* o = origin(e.id);
    const int si = o ? o->scene_index : -1;
    ojson entry;
    bool ok = false;
    if (si >= 0 && static_cast<size_t>(si) < original.size() && static_cast<size_t>(si) < scene_lights_.size()) {
      entry = merged_entry(original[static_cast<size_t>(si)], scene_lights_[static_cast<size_t>(si)], e);
      try {
        ok = same_light(light_from_json(json::parse(entry.dump()), file, key), e.light);
      } catch (const Error&) {
        ok = false;
      }
    }
    if (!ok) {
      entry = entry_json(e);
      if (!same_light(light_from_json(json::parse(entry.dump()), file, key), e.light))
        fail(file, key, "light '" + e.light.name + "' does not read back as the session has it (please report)");
    }
    entries.push_back(std::move(entry));
  }
  root["lights"] = std::move(entries);
  if (state_.env) {
    // The environment's look: the keys that changed, its other keys as written.
    if (!root.contains("environment") || !root["environment"].is_object())
      fail(scene_json_.string(), "environment", "is not an object any more (the session opened it with one)");
    ojson& en = root["environment"];
    const SessionEnvironment& e = *state_.env;
    const SessionEnvironment was = scene_env_.value_or(SessionEnvironment{});
    if (e.intensity != was.intensity) en["intensity"] = json_float(e.intensity);
    if (e.exposure != was.exposure) en["exposure"] = json_float(e.exposure);
    if (!eq(e.tint, was.tint)) en["tint"] = vec_oj(e.tint);
    if (e.enabled != was.enabled) en["enabled"] = e.enabled;
    if (!eq(e.axis, was.axis) || e.angle != was.angle) en["rotation"] = rotation_oj(e);
    const Environment got = detail::environment_from_json(json::parse(en.dump()), file, folder(path), false);
    if (!same_look(look_of(got), e.look()))
      fail(file, "environment", "does not read back as the session has it (please report)");
  }
  const fs::path from = folder(scene_json_), to = folder(path);
  if (from != to) {
    if (root.contains("geometry") && root["geometry"].is_array())
      for (auto& g : root["geometry"]) rebase_key(g, "file", from, to);
    if (root.contains("materials") && root["materials"].is_object())
      for (auto& [name, m] : root["materials"].items()) rebase_key(m, "baseColorTexture", from, to);
    if (root.contains("environment")) rebase_key(root["environment"], "file", from, to);
  }
  atomic_write(path, [&](const fs::path& tmp) { write_text(tmp, path, root.dump(2) + "\n"); });
  clean_ = {state_.revision};
  if (!shot_) {  // the session goes on from the saved file
    scene_path_ = scene_json_ = path;
    scene_env_ = state_.env;
    scene_lights_.clear();
    origins_.clear();
    for (size_t k = 0; k < state_.lights.size(); ++k) {
      scene_lights_.push_back(state_.lights[k].light);
      origins_[state_.lights[k].id] = Origin{static_cast<int>(k), -1, state_.lights[k].light.name};
    }
  }
}

void Session::save_shot_keyframe(const std::filesystem::path& path, int frame) {
  const std::string file = path.string();
  if (!shot_) fail(file, "", "a scene session has no shot to key (save_scene writes the scene)");
  const Shot& shot = *shot_;
  if (frame < shot.first || frame > shot.last)
    fail(file, "frame", "frame " + std::to_string(frame) + " is outside the shot (" + frame_range(shot) + ")");
  ojson root = read_ojson(shot.source);
  if (!root.is_object()) fail(shot.source, "(top level)", "must be an object");
  if (!root.contains("lights")) root["lights"] = ojson::array();
  ojson& entries = root["lights"];
  auto entry_index = [&](const std::string& n) -> std::optional<size_t> {
    for (size_t k = 0; k < entries.size(); ++k)
      if (entries[k].is_object() && entries[k].contains("name") && entries[k]["name"] == n) return k;
    return std::nullopt;
  };
  auto entry_for = [&](const std::string& n) -> ojson& {
    if (auto k = entry_index(n)) return entries[*k];
    entries.push_back(ojson{{"name", n}});
    return entries.back();
  };
  auto rig_of = [&](const std::string& n) -> const RigLight* {
    for (const RigLight& r : shot.rig)
      if (r.name == n) return &r;
    return nullptr;
  };
  // The shot at `frame` as it is: what the keys change.
  const std::vector<Light> was = shot.lights_at(shot_scene_, frame);
  auto keyable_name = [&](const Light& b, const std::string& w) {
    size_t n = 0;
    for (const Light& x : was) n += x.name == b.name;
    if (b.name.empty() || n != 1)
      fail(file, w, b.name.empty() ? "has no name in the scene: name it there to key it in a shot"
                                   : "shares its name '" + b.name + "' with another scene light: a shot cannot key it");
  };

  std::set<uint64_t> in_rig;
  std::vector<std::pair<size_t, int>> expect;  // (rig light, its index in the shot's lights at `frame`)
  int added = 0;
  for (size_t k = 0; k < state_.lights.size(); ++k) {
    const SessionLight& e = state_.lights[k];
    const Light& l = e.light;
    const Light::Type t = l.type;
    const std::string w = "lights '" + l.name + "'";
    in_rig.insert(e.id);
    const Origin* o = origin(e.id);
    const int b = o ? o->base_index : -1;
    if (b < 0) {  // added in the session
      for (const Light& sl : scene_lights_)
        if (sl.name == l.name) fail(file, w, "is the name of a scene light: rename the new light");
      if (entry_index(l.name)) fail(file, w, "is the name of a light of the shot: rename the new light");
      entries.push_back(entry_json(e));
      expect.emplace_back(k, static_cast<int>(was.size()) + added++);
      continue;
    }
    expect.emplace_back(k, b);
    const Light& B = was[static_cast<size_t>(b)];
    const int si = base_scene_index_[static_cast<size_t>(b)];
    const bool renamed = l.name != o->name;
    const bool moved = t != Light::Type::Directional && !eq(l.position, B.position);
    const RigLight* r = rig_of(B.name);
    const bool rect = t == Light::Type::Rect;
    const bool turned = rect && (!close_vec(normalize(l.rect_u), normalize(B.rect_u), 1e-6f) ||
                                 !close_vec(normalize(l.rect_v), normalize(B.rect_v), 1e-6f));
    const auto rel_diff = [](float a, float c) { return std::fabs(a - c) > 1e-6f * std::max({1.0f, a, c}); };
    const bool resized =
        rect && (rel_diff(length(l.rect_u), length(B.rect_u)) || rel_diff(length(l.rect_v), length(B.rect_v)));
    const bool aimed = t != Light::Type::Point && (!eq(l.direction, B.direction) || (moved && r && r->target) || turned);
    const bool coloured = !eq(l.color, B.color);
    const bool spot = t == Light::Type::Spot;
    const bool changed = renamed || moved || aimed || coloured || resized || l.intensity != B.intensity ||
                         l.exposure != B.exposure || l.enabled != B.enabled || l.shadows != B.shadows ||
                         (spot && (l.cone_angle != B.cone_angle || l.softness != B.softness));
    if (!changed) continue;
    if (renamed && si >= 0)
      fail(file, w + ".name",
           "was renamed from '" + o->name + "': a shot cannot rename a scene light (save the scene, or add a light)");
    keyable_name(B, w);
    const auto scene_named = [&](const std::string& n) {
      return std::any_of(scene_lights_.begin(), scene_lights_.end(), [&](const Light& x) { return x.name == n; });
    };
    if (renamed && (entry_index(l.name) || scene_named(l.name)))
      fail(file, w + ".name", "is the name of another light of the shot or scene");
    ojson& en = entry_for(B.name);
    if (renamed) en["name"] = l.name;
    auto key = [&](const std::string& param, ojson v) {
      put_key(en, param, std::move(v), frame, shot.first, shot.rate);
    };
    if (moved) key("position", vec_oj(l.position));
    if (aimed) {
      if (t != Light::Type::Directional && (en.contains("target") || (!en.contains("direction") && target_ok(e)))) {
        Vec3 target;
        if (target_ok(e)) {
          target = *e.target;
        } else {  // as far along the new direction as the target was
          float dist = r && r->target ? length(r->target->evaluate(frame) - B.position) : 1.0f;
          if (!(dist > 0) || !std::isfinite(dist)) dist = 1;
          target = l.position + l.direction * dist;
        }
        key("target", vec_oj(target));
      } else {
        en.erase("target");  // (a directional light's target is not a point it is aimed at from its gizmo)
        key("direction", vec_oj(l.direction));
      }
    }
    if (coloured) {
      if (en.contains("temperature") && !temperature_ok(e)) temperature_to_color(en);
      if (temperature_ok(e) && !en.contains("color")) key("temperature", json_float(*e.temperature));
      else key("color", vec_oj(l.color));
    }
    if (l.intensity != B.intensity) key("intensity", json_float(l.intensity));
    if (l.exposure != B.exposure) key("exposure", json_float(l.exposure));
    if (spot && l.cone_angle != B.cone_angle) key("coneAngle", ojson::parse(light_to_json(l)["coneAngle"].dump()));
    if (spot && l.softness != B.softness) key("softness", json_float(l.softness));
    if (l.enabled != B.enabled) key("enabled", l.enabled);
    if (l.shadows != B.shadows) {
      if (si >= 0 && l.shadows && !scene_lights_[static_cast<size_t>(si)].shadows)
        fail(file, w + ".shadows", "the scene light has shadows off: a shot can only turn them off (save the scene)");
      en["shadows"] = l.shadows;
    }
    if (resized) en["size"] = size_oj(e);
    if (rect && aimed) {
      // The shot rebuilds an aimed rect's edges from its up: give the session's where that
      // would turn it.
      Vec3 up = r ? r->rect_up : normalize(scene_lights_[static_cast<size_t>(std::max(si, 0))].rect_v);
      Vec3 u = cross(up, l.direction);
      if (length2(u) < 1e-12f)
        u = cross(std::fabs(l.direction.y) > 0.99f ? Vec3(0, 0, 1) : Vec3(0, 1, 0), l.direction);
      const Vec3 v = cross(l.direction, normalize(u));
      if (!close_vec(v, normalize(l.rect_v), 1e-6f)) en["up"] = vec_oj(normalize(l.rect_v));
    }
  }
  // Lights removed in the session: off at the frame.
  for (size_t b = 0; b < was.size(); ++b) {
    if (in_rig.count(base_ids_[b]) || !was[b].enabled) continue;
    keyable_name(was[b], "lights '" + was[b].name + "'");
    put_key(entry_for(was[b].name), "enabled", false, frame, shot.first, shot.rate);
  }
  // The environment's look: a key at the frame for each parameter the shot gives otherwise there.
  if (state_.env) {
    const SessionEnvironment& e = *state_.env;
    const SessionEnvironment at = *shot_environment_at(shot, frame);
    if (e != at) {
      if (!root.contains("environment")) root["environment"] = ojson::object();
      ojson& en = root["environment"];
      if (!en.is_object()) fail(shot.source, "environment", "must be an object");
      auto key = [&](ojson& o, const std::string& param, ojson v) {
        put_key(o, param, std::move(v), frame, shot.first, shot.rate);
      };
      if (e.intensity != at.intensity) key(en, "intensity", json_float(e.intensity));
      if (e.exposure != at.exposure) key(en, "exposure", json_float(e.exposure));
      if (!eq(e.tint, at.tint)) key(en, "tint", vec_oj(e.tint));
      if (e.enabled != at.enabled) key(en, "enabled", e.enabled);
      if (!eq(e.axis, at.axis) || e.angle != at.angle) {
        const bool keyed = shot.environment && shot.environment->angle;
        if (keyed && !close_vec(e.axis, shot.environment->axis, 1e-6f)) {
          const Vec3& a = shot.environment->axis;
          char axis[96];
          std::snprintf(axis, sizeof axis, "[%g, %g, %g]", double(a.x), double(a.y), double(a.z));
          fail(file, "environment.rotation.axis",
               std::string("the shot turns its environment about ") + axis +
                   " at every frame: a keyframe cannot change the axis (turn it about that axis, or edit the shot's "
                   "rotation)");
        }
        if (keyed && en["rotation"].is_object() && en["rotation"].contains("axis")) {
          key(en["rotation"], "angle", json_float(e.angle));
        } else if (keyed || is_y(e.axis)) {
          key(en, "rotation", json_float(e.angle));
        } else {  // (the scene's rotation until now: one about the session's axis)
          en["rotation"] = ojson::object();
          en["rotation"]["axis"] = vec_oj(e.axis);
          key(en["rotation"], "angle", json_float(e.angle));
        }
      }
    }
  }
  const fs::path from = folder(shot.source), to = folder(path);
  if (from != to) {
    for (const char* k : {"scene", "transfer", "output", "png"}) rebase_key(root, k, from, to);
    if (root.contains("display")) rebase_key(root["display"], "config", from, to);
    if (root.contains("environment")) rebase_key(root["environment"], "file", from, to);
  }

  std::optional<Shot> saved;
  atomic_write(path, [&](const fs::path& tmp) {
    write_text(tmp, path, root.dump(2) + "\n");
    try {
      Shot s = load_shot(tmp);
      bind_shot(s, shot_scene_);
      const std::vector<Light> got = s.lights_at(shot_scene_, frame);
      if (got.size() != was.size() + static_cast<size_t>(added))
        fail(file, "lights", "the saved shot does not give the session's lights (please report)");
      std::vector<bool> seen(got.size(), false);
      for (const auto& [k, g] : expect) {
        const SessionLight& e = state_.lights[k];
        Light x = got[static_cast<size_t>(g)];
        seen[static_cast<size_t>(g)] = true;
        if (const Origin* o = origin(e.id); o && x.name != e.light.name && e.light.name == o->name) x.name = o->name;
        if (!same_light(x, e.light))
          fail(file, "lights '" + e.light.name + "'",
               "the saved shot gives another light at frame " + std::to_string(frame) +
                   " than the session (please report)");
      }
      for (size_t g = 0; g < got.size(); ++g)
        if (!seen[g] && got[g].enabled)
          fail(file, "lights '" + got[g].name + "'", "a light removed in the session is still on (please report)");
      if (state_.env) {
        const std::optional<EnvironmentLook> look = s.environment_at(shot_scene_, frame);
        if (!look || !same_look(*look, state_.env->look()))
          fail(file, "environment",
               "the saved shot gives another environment look at frame " + std::to_string(frame) +
                   " than the session (please report)");
      }
      s.source = file;
      saved = std::move(s);
    } catch (const Error& e) {
      rethrow_named(e, tmp, path);
    }
  });
  shot_ = std::move(saved);
  rebuild_shot_base();
  clean_ = {state_.revision};
}

void Session::rebuild_shot_base() {
  const std::vector<int> old_scene_index = base_scene_index_;
  const std::vector<uint64_t> old_ids = base_ids_;
  base_ = shot_->lights_at(shot_scene_, state_.frame);
  base_scene_index_ = lights_at_scene_indices(*shot_, scene_lights_.size());
  base_ids_.assign(base_.size(), 0);
  origins_.clear();
  for (size_t b = 0; b < base_.size(); ++b) {
    const int si = base_scene_index_[b];
    uint64_t id = 0;
    if (si >= 0) {  // a scene light: the same as before
      for (size_t ob = 0; ob < old_scene_index.size(); ++ob)
        if (old_scene_index[ob] == si) id = old_ids[ob];
    } else {  // the shot's own: by name
      for (const SessionLight& e : state_.lights)
        if (e.light.name == base_[b].name) id = e.id;
    }
    if (id == 0) id = next_id_++;
    std::string name = base_[b].name;
    for (const SessionLight& e : state_.lights)
      if (e.id == id) name = e.light.name;
    base_ids_[b] = id;
    origins_[id] = Origin{si, static_cast<int>(b), name};
  }
}

}  // namespace relight::ui
