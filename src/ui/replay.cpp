// Replayed sessions: the events file (replay.h) and the events that edit the model.
#include "ui/replay.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "core/error.h"
#include "ui/aov.h"

namespace relight::ui {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct KindName {
  Event::Kind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {Event::Kind::Select, "select"}, {Event::Kind::Set, "set"},       {Event::Kind::Click, "click"},
    {Event::Kind::Drag, "drag"},     {Event::Kind::Wheel, "wheel"},   {Event::Kind::Key, "key"},
    {Event::Kind::Snapshot, "snapshot"}, {Event::Kind::Screenshot, "screenshot"}, {Event::Kind::Save, "save"},
    {Event::Kind::Wait, "wait"},     {Event::Kind::Mode, "mode"},     {Event::Kind::Add, "add"},
    {Event::Kind::Solo, "solo"},     {Event::Kind::Mute, "mute"},     {Event::Kind::Undo, "undo"},
    {Event::Kind::Redo, "redo"},     {Event::Kind::Frame, "frame"},   {Event::Kind::Look, "look"},
    {Event::Kind::Environment, "environment"},
};

std::string kind_list() {
  std::string out;
  for (const KindName& k : kKinds) out += (out.empty() ? "" : ", ") + std::string(k.name);
  return out;
}

// The light keys a "set" takes (the scene format's, as Session::set).
const std::vector<std::string>& set_keys() {
  static const std::vector<std::string> keys = {"name", "position", "direction", "target", "size", "up", "color",
                                                "temperature", "intensity", "exposure", "coneAngle", "softness",
                                                "enabled", "shadows"};
  return keys;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool finite_number(const json& v) {
  if (!v.is_number()) return false;
  const double d = v.get<double>();
  return std::isfinite(d) && std::fabs(d) <= 3.4e38;
}

class Reader {
 public:
  Reader(std::string file, fs::path dir) : file_(std::move(file)), dir_(std::move(dir)) {}
  [[noreturn]] void bad(const std::string& key, const std::string& msg) const { fail(file_, key, msg); }

  std::string string(const json& v, const std::string& key) const {
    if (!v.is_string()) bad(key, "must be a string");
    std::string s = v.get<std::string>();
    if (s.empty()) bad(key, "must not be empty");
    return s;
  }
  float number(const json& v, const std::string& key) const {
    if (!finite_number(v)) bad(key, "must be a finite number");
    return static_cast<float>(v.get<double>());
  }
  int integer(const json& v, const std::string& key, int lo) const {
    const std::string what = lo > INT32_MIN ? "must be an integer >= " + std::to_string(lo) : "must be an integer";
    if (!v.is_number_integer()) bad(key, what);
    const int64_t i = v.get<int64_t>();
    if (i < lo || i > INT32_MAX) bad(key, lo > INT32_MIN ? what : "integer out of range");
    return static_cast<int>(i);
  }
  Vec2 point(const json& v, const std::string& key) const {
    if (!v.is_array() || v.size() != 2) bad(key, "must be [x, y] (pixels of the frame)");
    return {number(v[0], key + "[0]"), number(v[1], key + "[1]")};
  }
  std::string path(const json& v, const std::string& key) const {
    fs::path p = string(v, key);
    return (p.is_absolute() ? p : dir_ / p).lexically_normal().string();
  }

 private:
  std::string file_;
  fs::path dir_;
};

// A "set" value: each key's shape (a number, [x, y, z], [w, h], true/false, a string).
void check_set(const Reader& r, const json& v, const std::string& key) {
  if (!v.is_object() || v.empty()) r.bad(key, "must be an object of light parameters {KEY: VALUE, ...}");
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string& k = it.key();
    const std::string at = key + "." + k;
    const json& x = *it;
    if (std::find(set_keys().begin(), set_keys().end(), k) == set_keys().end())
      r.bad(at, "unknown key (a light's keys: " + join(set_keys()) + ")");
    if (k == "name") {
      r.string(x, at);
    } else if (k == "position" || k == "direction" || k == "target" || k == "up" || k == "color") {
      if (!x.is_array() || x.size() != 3) r.bad(at, "must be an array of 3 numbers");
      for (size_t c = 0; c < 3; ++c) r.number(x[c], at + "[" + std::to_string(c) + "]");
    } else if (k == "size") {
      if (!x.is_array() || x.size() != 2) r.bad(at, "must be [width, height]");
      for (size_t c = 0; c < 2; ++c) r.number(x[c], at + "[" + std::to_string(c) + "]");
    } else if (k == "enabled" || k == "shadows") {
      if (!x.is_boolean()) r.bad(at, "must be true or false");
    } else {
      r.number(x, at);
    }
  }
}

Light::Type light_type(const Reader& r, const json& v, const std::string& key) {
  const std::string t = r.string(v, key);
  if (t == "point") return Light::Type::Point;
  if (t == "spot") return Light::Type::Spot;
  if (t == "directional") return Light::Type::Directional;
  if (t == "rect") return Light::Type::Rect;
  r.bad(key, "unknown light type '" + t + "' (expected point, spot, directional or rect)");
}

}  // namespace

const char* event_kind_name(Event::Kind k) {
  for (const KindName& n : kKinds)
    if (n.kind == k) return n.name;
  return "?";
}

std::string Event::where() const {
  return (file.empty() ? std::string() : file + ": ") + "events[" + std::to_string(index) + "]";
}

std::string normalize_key(const std::string& key, const std::string& where) {
  std::string s;
  for (char c : key) s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  bool ctrl = false, shift = false, alt = false;
  std::string rest = s;
  while (true) {
    const size_t plus = rest.find('+');
    if (plus == std::string::npos || plus == 0) break;
    const std::string mod = rest.substr(0, plus);
    if (mod == "ctrl" || mod == "control") ctrl = true;
    else if (mod == "shift") shift = true;
    else if (mod == "alt") alt = true;
    else fail("", where, "unknown modifier '" + mod + "' in '" + key + "' (expected ctrl, shift, alt)");
    rest = rest.substr(plus + 1);
  }
  static const std::set<std::string> named = {"escape", "delete", "backspace", "enter", "tab", "space",
                                              "left", "right", "up", "down", "home", "end", "pageup",
                                              "pagedown", "plus", "minus"};
  bool ok = named.count(rest) > 0;
  if (rest.size() == 1 && std::isalnum(static_cast<unsigned char>(rest[0]))) ok = true;
  if (rest.size() >= 2 && rest.size() <= 3 && rest[0] == 'f') {
    const std::string n = rest.substr(1);
    if (std::all_of(n.begin(), n.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
      const int f = std::stoi(n);
      ok = f >= 1 && f <= 12;
    }
  }
  if (!ok)
    fail("", where,
         "unknown key '" + key + "' (expected a-z, 0-9, f1-f12, escape, delete, backspace, enter, tab, space, "
         "arrows, home, end, pageup, pagedown, plus, minus; with ctrl+, shift+, alt+)");
  return std::string(ctrl ? "ctrl+" : "") + (shift ? "shift+" : "") + (alt ? "alt+" : "") + rest;
}

std::vector<Event> parse_events(const json& root, const std::string& file) {
  const Reader r(file, fs::path(file).parent_path());
  if (!root.is_object()) r.bad("(top level)", "must be an object with \"events\": [...]");
  for (auto it = root.begin(); it != root.end(); ++it)
    if (it.key() != "events") r.bad(it.key(), "unknown key (an events file has only \"events\")");
  if (!root.contains("events")) r.bad("events", "missing required key");
  const json& list = root["events"];
  if (!list.is_array()) r.bad("events", "must be an array of events");
  std::vector<Event> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = "events[" + std::to_string(i) + "]";
    const json& ev = list[i];
    if (!ev.is_object() || ev.size() != 1)
      r.bad(at, "an event is an object of one key (one of " + kind_list() + ")");
    const std::string k = ev.begin().key();
    const json& v = ev.begin().value();
    const std::string key = at + "." + k;
    Event e;
    e.file = file;
    e.index = i;
    bool known = false;
    for (const KindName& n : kKinds)
      if (k == n.name) e.kind = n.kind, known = true;
    if (!known) r.bad(key, "unknown event (expected " + kind_list() + ")");
    switch (e.kind) {
      case Event::Kind::Select:
      case Event::Kind::Solo:
      case Event::Kind::Mute:
      case Event::Kind::Snapshot:
        e.name = r.string(v, key);
        break;
      case Event::Kind::Set:
        check_set(r, v, key);
        e.values = v;
        break;
      case Event::Kind::Click:
        e.at = r.point(v, key);
        break;
      case Event::Kind::Drag: {
        if (!v.is_object()) r.bad(key, "must be {\"from\": [x, y], \"to\": [x, y], \"frames\": N}");
        for (auto it = v.begin(); it != v.end(); ++it)
          if (it.key() != "from" && it.key() != "to" && it.key() != "frames")
            r.bad(key + "." + it.key(), "unknown key (a drag has from, to and frames)");
        for (const char* f : {"from", "to", "frames"})
          if (!v.contains(f)) r.bad(key + "." + f, "missing required key");
        e.at = r.point(v["from"], key + ".from");
        e.to = r.point(v["to"], key + ".to");
        e.count = r.integer(v["frames"], key + ".frames", 1);
        break;
      }
      case Event::Kind::Wheel:
        e.delta = r.number(v, key);
        break;
      case Event::Kind::Key:
        e.name = normalize_key(r.string(v, key), (file.empty() ? std::string() : file + ": ") + key);
        break;
      case Event::Kind::Screenshot:
      case Event::Kind::Save:
        e.name = r.path(v, key);
        break;
      case Event::Kind::Wait:
        e.count = r.integer(v, key, 0);
        break;
      case Event::Kind::Mode: {
        const std::string m = r.string(v, key);
        if (m == "place") e.mode = Event::Mode::Place;
        else if (m == "aim") e.mode = Event::Mode::Aim;
        else if (m == "move") e.mode = Event::Mode::Move;
        else r.bad(key, "unknown mode '" + m + "' (expected place, aim or move)");
        break;
      }
      case Event::Kind::Add:
        e.light_type = light_type(r, v, key);
        break;
      case Event::Kind::Undo:
      case Event::Kind::Redo:
        if (!v.is_boolean() || !v.get<bool>()) r.bad(key, "must be true");
        break;
      case Event::Kind::Frame:
        e.count = r.integer(v, key, INT32_MIN);
        break;
      case Event::Kind::Look:
        // How the viewport shows the frame (the View panel): the AOV, the exposure, Raw.
        if (!v.is_object() || v.empty()) r.bad(key, "must be {\"aov\": NAME, \"exposure\": STOPS, \"raw\": BOOL} (any of them)");
        for (auto it = v.begin(); it != v.end(); ++it) {
          const std::string where = key + "." + it.key();
          if (it.key() == "aov") {
            try {
              parse_aov(r.string(it.value(), where));
            } catch (const Error& err) {
              r.bad(where, err.what());
            }
          } else if (it.key() == "exposure") {
            r.number(it.value(), where);
          } else if (it.key() == "raw") {
            if (!it.value().is_boolean()) r.bad(where, "must be true or false");
          } else {
            r.bad(where, "unknown key (a look has aov, exposure and raw)");
          }
        }
        e.values = v;
        break;
      case Event::Kind::Environment:
        // The environment panel: on/off, PRT or the irradiance preview, intensity, exposure
        // (stops), tint, rotation (degrees about +Y), another map.
        if (!v.is_object() || v.empty())
          r.bad(key, "must be an object of enabled, mode, intensity, exposure, tint, rotation, file (any of them)");
        e.values = json::object();
        for (auto it = v.begin(); it != v.end(); ++it) {
          const std::string where = key + "." + it.key();
          if (it.key() == "enabled") {
            if (!it.value().is_boolean()) r.bad(where, "must be true or false");
          } else if (it.key() == "mode") {
            const std::string m = r.string(it.value(), where);
            if (m != "prt" && m != "irradiance") r.bad(where, "'" + m + "' is not prt or irradiance");
          } else if (it.key() == "intensity") {
            if (r.number(it.value(), where) < 0) r.bad(where, "must be >= 0");
          } else if (it.key() == "exposure") {
            r.number(it.value(), where);
          } else if (it.key() == "rotation") {
            // Degrees about +Y, or the scene format's {"axis": [x, y, z], "angle": DEG}.
            const json& rot = it.value();
            if (rot.is_object()) {
              for (auto f = rot.begin(); f != rot.end(); ++f)
                if (f.key() != "axis" && f.key() != "angle")
                  r.bad(where + "." + f.key(), "unknown key (a rotation has axis and angle)");
              for (const char* f : {"axis", "angle"})
                if (!rot.contains(f)) r.bad(where + "." + f, "missing required key");
              const json& axis = rot["axis"];
              if (!axis.is_array() || axis.size() != 3) r.bad(where + ".axis", "must be an array of 3 numbers");
              bool zero = true;
              for (size_t c = 0; c < 3; ++c)
                zero = r.number(axis[c], where + ".axis[" + std::to_string(c) + "]") == 0 && zero;
              if (zero) r.bad(where + ".axis", "must not be the zero vector");
              r.number(rot["angle"], where + ".angle");
            } else if (rot.is_number()) {
              r.number(rot, where);
            } else {
              r.bad(where, R"(must be degrees about +Y or {"axis": [x, y, z], "angle": degrees})");
            }
          } else if (it.key() == "tint") {
            if (!it.value().is_array() || it.value().size() != 3) r.bad(where, "must be [r, g, b]");
            for (size_t c = 0; c < 3; ++c)
              if (r.number(it.value()[c], where + "[" + std::to_string(c) + "]") < 0) r.bad(where, "must be >= 0");
          } else if (it.key() == "file") {
            e.values["file"] = r.path(it.value(), where);
            continue;
          } else {
            r.bad(where, "unknown key (an environment event has enabled, mode, intensity, exposure, tint, rotation, file)");
          }
          e.values[it.key()] = it.value();
        }
        break;
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<Event> load_events(const fs::path& path) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) fail(file, "", "cannot open file");
  json root;
  try {
    root = json::parse(in);
  } catch (const json::exception& e) {
    fail(file, "", std::string("malformed JSON: ") + e.what());
  }
  return parse_events(root, file);
}

bool apply_shortcut(Session& s, const std::string& key) {
  if (key == "ctrl+z") {
    s.undo();
  } else if (key == "ctrl+shift+z" || key == "ctrl+y") {
    s.redo();
  } else if (key == "delete" || key == "backspace") {
    s.remove(s.selection());
  } else if (key == "ctrl+d") {
    s.duplicate(s.selection());
  } else if (key == "m") {
    s.toggle_mute(s.selection());
  } else if (key == "s") {
    s.toggle_solo(s.selection());
  } else if (key == "ctrl+a") {
    s.select_all();
  } else if (key == "escape") {
    if (s.in_gesture()) s.cancel_gesture();
    else s.clear_selection();
  } else {
    return false;
  }
  return true;
}

bool apply_model_event(Session& s, const Event& e) {
  try {
    switch (e.kind) {
      case Event::Kind::Select:
        s.select(e.name);
        return true;
      case Event::Kind::Set:
        if (!s.primary()) fail("", "set", "no light is selected (select one first)");
        s.set(*s.primary(), e.values);
        return true;
      case Event::Kind::Snapshot:
        s.snapshot(e.name);
        return false;  // the window stores the frame
      case Event::Kind::Save:
        if (s.from_shot()) s.save_shot_keyframe(e.name, s.frame());
        else s.save_scene(e.name);
        return true;
      case Event::Kind::Add:
        s.add(e.light_type);
        return true;
      case Event::Kind::Solo:
        s.toggle_solo({s.index_of(e.name)});
        return true;
      case Event::Kind::Mute:
        s.toggle_mute({s.index_of(e.name)});
        return true;
      case Event::Kind::Undo:
        s.undo();
        return true;
      case Event::Kind::Redo:
        s.redo();
        return true;
      case Event::Kind::Frame:
        s.set_frame(e.count);
        return true;
      case Event::Kind::Key:
        return apply_shortcut(s, e.name);
      case Event::Kind::Environment: {
        // The look is the session's (one undo step, saved); the mode and another map are the
        // window's.
        json look = json::object();
        for (auto it = e.values.begin(); it != e.values.end(); ++it)
          if (it.key() != "mode" && it.key() != "file") look[it.key()] = *it;
        if (!look.empty()) s.set_environment(look);
        return !e.values.contains("mode") && !e.values.contains("file");
      }
      case Event::Kind::Click:
      case Event::Kind::Drag:
      case Event::Kind::Wheel:
      case Event::Kind::Screenshot:
      case Event::Kind::Wait:
      case Event::Kind::Mode:
      case Event::Kind::Look:
        return false;
    }
  } catch (const Error& err) {
    throw Error(e.where() + "." + event_kind_name(e.kind) + ": " + err.what());
  }
  return false;
}

}  // namespace relight::ui
