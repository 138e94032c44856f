#pragma once
// Strict JSON access: every read names its key path; an object whose keys were not all read
// is an error ("unknown key"); numbers must be finite. Mirrors pbrt-v4 / Mitsuba's
// "unused parameter is an error".
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/math.h"

namespace relight::detail {

// A JSON file's contents; fails naming the file when it cannot be opened or is not JSON (a syntax
// error, a number too large for a double), or when an object has a key twice (nlohmann keeps the
// last one silently: `"intensity": 5, "intensity": 5000`). A UTF-8 BOM is skipped by nlohmann.
inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "", "cannot open file");
  // The open objects and arrays: an object's keys so far, an array's child count.
  struct Level {
    bool array = false;
    std::set<std::string> keys;
    std::string key;
    size_t count = 0;
  };
  std::vector<Level> levels;
  auto key_path = [&](const std::string& last) {
    std::string k;
    for (size_t i = 0; i + 1 < levels.size(); ++i)
      k += levels[i].array ? "[" + std::to_string(levels[i].count - 1) + "]" : (k.empty() ? "" : ".") + levels[i].key;
    return k + (k.empty() ? "" : ".") + last;
  };
  using Event = nlohmann::json::parse_event_t;
  auto callback = [&](int, Event event, nlohmann::json& parsed) {
    if ((event == Event::object_start || event == Event::array_start || event == Event::value) && !levels.empty() &&
        levels.back().array)
      ++levels.back().count;
    if (event == Event::object_start || event == Event::array_start) levels.push_back({event == Event::array_start, {}, {}, 0});
    if ((event == Event::object_end || event == Event::array_end) && !levels.empty()) levels.pop_back();
    if (event == Event::key && !levels.empty()) {
      Level& l = levels.back();
      l.key = parsed.get<std::string>();
      if (!l.keys.insert(l.key).second) fail(path, key_path(l.key), "duplicate key (give each key once)");
    }
    return true;
  };
  try {
    return nlohmann::json::parse(in, callback);
  } catch (const nlohmann::json::exception& e) {
    fail(path, "", std::string("malformed JSON: ") + e.what());
  }
}

class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string file, std::string path)
      : j_(j), file_(std::move(file)), path_(std::move(path)) {
    if (!j_.is_object()) fail(file_, path_.empty() ? "(top level)" : path_, "must be an object");
  }
  ~JsonObject() noexcept(false) {
    if (!checked_ && std::uncaught_exceptions() == 0) finish();
  }
  JsonObject(const JsonObject&) = delete;

  bool has(const std::string& key) const { return j_.contains(key); }
  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  const std::string& file() const { return file_; }
  const nlohmann::json& raw(const std::string& k) {
    used_.insert(k);
    if (!j_.contains(k)) fail(file_, key(k), "missing required key");
    return j_.at(k);
  }

  float number(const std::string& k) { return as_number(raw(k), key(k)); }
  float number(const std::string& k, float dflt) { return has(k) ? number(k) : dflt; }
  int integer(const std::string& k) {
    const auto& v = raw(k);
    if (!v.is_number_integer()) fail(file_, key(k), "must be an integer");
    auto i = v.get<int64_t>();
    if (i < INT32_MIN || i > INT32_MAX) fail(file_, key(k), "integer out of range");
    return static_cast<int>(i);
  }
  int integer(const std::string& k, int dflt) { return has(k) ? integer(k) : dflt; }
  bool boolean(const std::string& k, bool dflt) {
    if (!has(k)) return dflt;
    const auto& v = raw(k);
    if (!v.is_boolean()) fail(file_, key(k), "must be true or false");
    return v.get<bool>();
  }
  std::string string(const std::string& k) {
    const auto& v = raw(k);
    if (!v.is_string()) fail(file_, key(k), "must be a string");
    return v.get<std::string>();
  }
  std::string string(const std::string& k, const std::string& dflt) {
    return has(k) ? string(k) : dflt;
  }
  Vec3 vec3(const std::string& k) { return as_vec3(raw(k), key(k)); }
  Vec3 vec3(const std::string& k, Vec3 dflt) { return has(k) ? vec3(k) : dflt; }
  JsonObject object(const std::string& k) { return JsonObject(raw(k), file_, key(k)); }
  const nlohmann::json& array(const std::string& k) {
    const auto& v = raw(k);
    if (!v.is_array()) fail(file_, key(k), "must be an array");
    return v;
  }

  float as_number(const nlohmann::json& v, const std::string& where) const {
    if (!v.is_number()) fail(file_, where, "must be a number");
    double d = v.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3.4e38) fail(file_, where, "must be a finite number");
    return static_cast<float>(d);
  }
  Vec3 as_vec3(const nlohmann::json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 3) fail(file_, where, "must be an array of 3 numbers");
    return Vec3(as_number(v[0], where + "[0]"), as_number(v[1], where + "[1]"),
                as_number(v[2], where + "[2]"));
  }

  // Every key must have been read; call at the end of parsing an object.
  void finish() {
    checked_ = true;
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key())) fail(file_, key(it.key()), "unknown key");
  }

 private:
  const nlohmann::json& j_;
  std::string file_, path_;
  std::set<std::string> used_;
  bool checked_ = false;
};

}  // namespace relight::detail
