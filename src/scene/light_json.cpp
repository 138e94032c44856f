// Lights in the JSON scene format (scenes/README.md). Moved here from load_json.cpp so that the
// interactive session reads, validates and writes lights exactly as scenes do.
#include "scene/light_json.h"

#include <charconv>
#include <cmath>
#include <cstdlib>

#include "core/color.h"
#include "scene/builder.h"
#include "scene/json_reader.h"

namespace relight {

namespace {

constexpr float kDeg = kPi / 180.0f;
using detail::JsonObject;

void parse_color(JsonObject& o, Light& l) {
  if (o.has("color") && o.has("temperature"))
    fail(o.file(), o.key("temperature"), "give either color or temperature, not both");
  if (o.has("temperature")) {
    float k = o.number("temperature");
    if (k < 1000 || k > 40000) fail(o.file(), o.key("temperature"), "must be in [1000, 40000] K");
    l.color = blackbody_rgb(k);
  } else {
    l.color = o.vec3("color", Vec3(1));
  }
}

Light parse_light(JsonObject o) {
  Light l;
  std::string type = o.string("type");
  l.name = o.string("name", "");
  l.intensity = o.number("intensity");
  l.exposure = o.number("exposure", 0);
  l.enabled = o.boolean("enabled", true);
  l.shadows = o.boolean("shadows", true);
  parse_color(o, l);
  if (type == "point") {
    l.type = Light::Type::Point;
    l.position = o.vec3("position");
  } else if (type == "spot") {
    l.type = Light::Type::Spot;
    l.position = o.vec3("position");
    l.direction = detail::parse_aim(o, l.position, true, {});
    l.cone_angle = o.number("coneAngle", 45) * kDeg;
    l.softness = o.number("softness", 0);
  } else if (type == "directional") {
    l.type = Light::Type::Directional;
    l.direction = detail::parse_aim(o, Vec3(0), true, {});
  } else if (type == "rect") {
    l.type = Light::Type::Rect;
    l.position = o.vec3("position");
    l.direction = detail::parse_aim(o, l.position, true, {});
    const auto& sz = o.array("size");
    if (sz.size() != 2) fail(o.file(), o.key("size"), "must be [width, height]");
    float w = o.as_number(sz[0], o.key("size[0]")), h = o.as_number(sz[1], o.key("size[1]"));
    if (w <= 0 || h <= 0) fail(o.file(), o.key("size"), "must be positive");
    Vec3 up = o.vec3("up", std::fabs(l.direction.y) > 0.99f ? Vec3(0, 0, 1) : Vec3(0, 1, 0));
    Vec3 u = normalize(cross(up, l.direction));
    if (length2(u) == 0) fail(o.file(), o.key("up"), "must not be parallel to the direction");
    Vec3 v = cross(l.direction, u);
    l.rect_u = u * w;
    l.rect_v = v * h;
  } else {
    fail(o.file(), o.key("type"),
         "unknown light type '" + type + "' (expected point, spot, directional or rect)");
  }
  o.finish();
  return l;
}

nlohmann::json vec_json(const Vec3& v) { return {json_float(v.x), json_float(v.y), json_float(v.z)}; }

// Degrees that read back (x kDeg in float, as parse_light does) as exactly `radians` where
// one of the floats next to the nearest does; else the nearest.
double degrees_json(float radians) {
  const float nearest = static_cast<float>(static_cast<double>(radians) * 180.0 / 3.14159265358979323846);
  float lo = nearest, hi = nearest;
  for (int step = 0; step < 4; ++step) {
    if (lo * kDeg == radians) return json_float(lo);
    if (hi * kDeg == radians) return json_float(hi);
    lo = std::nextafter(lo, -INFINITY);
    hi = std::nextafter(hi, INFINITY);
  }
  return json_float(nearest);
}

}  // namespace

double json_float(float f) {
  char buf[48];
  auto r = std::to_chars(buf, buf + sizeof buf - 1, f);
  *r.ptr = 0;
  return std::strtod(buf, nullptr);
}

const char* light_type_name(Light::Type t) {
  switch (t) {
    case Light::Type::Point: return "point";
    case Light::Type::Spot: return "spot";
    case Light::Type::Directional: return "directional";
    case Light::Type::Rect: return "rect";
  }
  return "point";
}

namespace detail {

// Aim: "direction" or "target" (exclusive).
Vec3 parse_aim(JsonObject& o, const Vec3& from, bool required, Vec3 dflt) {
  if (o.has("direction") && o.has("target"))
    fail(o.file(), o.key("target"), "give either direction or target, not both");
  Vec3 d = dflt;
  std::string k = "direction";
  if (o.has("target")) {
    d = o.vec3("target") - from;
    k = "target";
  } else if (o.has("direction")) {
    d = o.vec3("direction");
  } else if (required) {
    fail(o.file(), o.key("direction"), "missing required key (or give target)");
  }
  if (length2(d) == 0) fail(o.file(), o.key(k), "gives a zero-length direction");
  return normalize(d);
}

}  // namespace detail

Light light_from_json(const nlohmann::json& j, const std::string& file, const std::string& key) {
  Light l = parse_light(JsonObject(j, file, key));
  detail::check_light(l, file, key);
  return l;
}

nlohmann::json light_to_json(const Light& l) {
  nlohmann::json j = nlohmann::json::object();
  j["type"] = light_type_name(l.type);
  j["name"] = l.name;
  if (l.type != Light::Type::Directional) j["position"] = vec_json(l.position);
  if (l.type != Light::Type::Point) j["direction"] = vec_json(l.direction);
  j["color"] = vec_json(l.color);
  j["intensity"] = json_float(l.intensity);
  j["exposure"] = json_float(l.exposure);
  if (l.type == Light::Type::Spot) {
    j["coneAngle"] = degrees_json(l.cone_angle);
    j["softness"] = json_float(l.softness);
  }
  if (l.type == Light::Type::Rect) {
    j["size"] = {json_float(length(l.rect_u)), json_float(length(l.rect_v))};
    j["up"] = vec_json(normalize(l.rect_v));
  }
  j["enabled"] = l.enabled;
  j["shadows"] = l.shadows;
  return j;
}

}  // namespace relight
