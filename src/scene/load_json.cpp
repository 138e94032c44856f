// JSON scene files. Format documented in scenes/README.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "core/color.h"
#include "scene/builder.h"
#include "scene/json_reader.h"
#include "scene/light_json.h"
#include "scene/shapes.h"

namespace relight::detail {

namespace {

constexpr float kDeg = kPi / 180.0f;

Mat4 parse_transform(JsonObject& o) {
  if (o.has("matrix")) {
    const auto& a = o.array("matrix");
    if (a.size() != 16) fail(o.file(), o.key("matrix"), "must have 16 numbers (row-major 4x4)");
    Mat4 m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        m.m[c][r] = o.as_number(a[r * 4 + c], o.key("matrix") + "[" + std::to_string(r * 4 + c) + "]");
    // An affine transform: a bottom row other than 0 0 0 1 (projective, or a stray scale) would
    // be ignored.
    for (int c = 0; c < 4; ++c)
      if (!(std::fabs(m.m[c][3] - (c == 3 ? 1.0f : 0.0f)) <= 1e-6f))
        fail(o.file(), o.key("matrix"), "the bottom row must be 0 0 0 1 (an affine transform)");
    if (o.has("translate") || o.has("rotate") || o.has("scale"))
      fail(o.file(), o.key("matrix"), "give either matrix or translate/rotate/scale, not both");
    return m;
  }
  Vec3 t = o.vec3("translate", Vec3(0));
  Vec3 r = o.vec3("rotate", Vec3(0));
  Vec3 s(1);
  if (o.has("scale")) {
    const auto& v = o.raw("scale");
    s = v.is_number() ? Vec3(o.as_number(v, o.key("scale"))) : o.as_vec3(v, o.key("scale"));
    if (s.x == 0 || s.y == 0 || s.z == 0) fail(o.file(), o.key("scale"), "must not be zero");
  }
  return Mat4::translate(t) * Mat4::rotate_euler_deg(r) * Mat4::scale(s);
}

Material parse_material(JsonObject o, const std::string& name, SceneBuilder& builder,
                        const std::filesystem::path& dir) {
  Material m;
  m.name = name;
  m.base_color = o.vec3("baseColor", m.base_color);
  m.metallic = o.number("metallic", m.metallic);
  m.roughness = o.number("roughness", m.roughness);
  m.specular = o.number("specular", m.specular);
  if (o.has("baseColorTexture"))
    m.base_color_texture =
        builder.add_texture(load_texture_file((dir / o.string("baseColorTexture")).string()));
  auto unit = [&](float v, const char* k) {
    if (v < 0 || v > 1) fail(o.file(), o.key(k), "must be in [0, 1]");
  };
  unit(m.metallic, "metallic");
  unit(m.roughness, "roughness");
  unit(m.specular, "specular");
  if (m.base_color.x < 0 || m.base_color.y < 0 || m.base_color.z < 0 || m.base_color.x > 1 ||
      m.base_color.y > 1 || m.base_color.z > 1)
    fail(o.file(), o.key("baseColor"), "components must be in [0, 1]");
  o.finish();
  return m;
}

}  // namespace

Environment environment_from_json(const nlohmann::json& j, const std::string& path, const std::filesystem::path& dir,
                                  bool read_map) {
  JsonObject e(j, path, "environment");
  Environment env;
  env.source = (dir / e.string("file")).string();
  if (read_map) env.image = load_environment_map(env.source);
  env.intensity = e.number("intensity", 1);
  if (env.intensity < 0) fail(path, e.key("intensity"), "must not be negative");
  env.exposure = e.number("exposure", 0);
  env.tint = e.vec3("tint", Vec3(1));
  if (env.tint.x < 0 || env.tint.y < 0 || env.tint.z < 0) fail(path, e.key("tint"), "must not be negative");
  env.enabled = e.boolean("enabled", true);
  const double scale = double(env.intensity) * std::exp2(double(env.exposure)) * double(max_component(env.tint));
  if (!(scale <= kMaxLightRadiance)) {
    char v[32], limit[32];
    std::snprintf(v, sizeof v, "%g", scale);
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(kMaxLightRadiance));
    fail(path, e.key(e.has("exposure") ? "exposure" : "intensity"),
         std::string("intensity x 2^exposure x tint is ") + v + ", over the largest supported, " + limit);
  }
  // And times the map's largest texel (finite alone, 1e30 x 1e18 is not a float).
  float largest = 0;
  for (float v : env.image.data) largest = std::max(largest, v);
  if (!(scale * double(largest) <= kMaxLightRadiance)) {
    char v[32], limit[32];
    std::snprintf(v, sizeof v, "%g", scale * double(largest));
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(kMaxLightRadiance));
    fail(path, e.key(e.has("exposure") ? "exposure" : "intensity"),
         std::string("the map's largest texel x intensity x 2^exposure x tint is ") + v +
             ", over the largest supported, " + limit);
  }
  if (e.has("rotation") && e.raw("rotation").is_object()) {
    // The general form: the map is read at the direction turned by `angle` degrees about
    // `axis` (as "rotation": DEG does about +Y), i.e. the environment turns by -angle.
    JsonObject r = e.object("rotation");
    const Vec3 axis = r.vec3("axis");
    if (!(max_abs(axis) > 0)) fail(path, r.key("axis"), "must not be the zero vector");
    const float angle = r.number("angle");
    r.finish();
    env.orientation = Mat3::rotate_axis_angle(normalize(axis), -angle * kDeg);
  } else if (e.has("rotation")) {
    if (!e.raw("rotation").is_number())
      fail(path, e.key("rotation"), R"(must be a number (degrees about +Y) or {"axis": [x, y, z], "angle": degrees})");
    env.rotation = e.number("rotation") * kDeg;
  }
  e.finish();
  return env;
}

Image load_environment_map(const std::string& path) {
  bool integer_pixels = false;
  Image map = read_exr(path, &integer_pixels);
  // An 8- or 16-bit map (a PNG or JPEG panorama) holds sRGB-encoded display values, not
  // radiance: decoded to linear (as base-colour textures are), with a warning that it has no
  // range above 1 (a sun or a window is clipped there).
  if (integer_pixels) {
    const int colour = std::min(map.nc(), 3);
    for (size_t i = 0; i < map.data.size(); ++i)
      if (static_cast<int>(i % static_cast<size_t>(map.nc())) < colour) map.data[i] = srgb_to_linear(map.data[i]);
    std::fprintf(stderr,
                 "warning: %s: integer pixels (not an HDR map): decoded from sRGB; nothing in it is brighter than 1\n",
                 path.c_str());
  }
  // Its R, G and B channels (by name; else its first three), whatever else the file holds
  // (a render's AOVs: normals are negative).
  if (map.channel("R") >= 0 && map.channel("G") >= 0 && map.channel("B") >= 0)
    map = select_channels(map, {"R", "G", "B"});
  else if (map.nc() >= 3)
    map = select_channels(map, {map.channels[0], map.channels[1], map.channels[2]});
  else
    fail(path, "", "environment map needs RGB channels");
  // Negative texels: resampled HDR maps ring slightly below zero around bright sources (every
  // map of Debian's blender-data has a few hundred to a few thousand, down to -0.004 beside
  // values of 30000); those are clamped to 0 with a warning. A value further below zero (more
  // than 0.01 and 1e-3 of the map's largest) is not radiance: an error, as NaN and infinity are.
  float largest = 0;
  for (float v : map.data)
    if (std::isfinite(v)) largest = std::max(largest, v);
  const float allowed = std::max(0.01f, 1e-3f * largest);
  size_t clamped = 0;
  float lowest = 0;
  for (size_t i = 0; i < map.data.size(); ++i) {
    float& v = map.data[i];
    if (!std::isfinite(v) || v < -allowed) {
      const size_t p = i / 3;
      fail(path, "", "environment map has a " + std::string(std::isfinite(v) ? "negative" : "non-finite") +
                         " value at (" + std::to_string(p % static_cast<size_t>(map.width)) + ", " +
                         std::to_string(p / static_cast<size_t>(map.width)) + ")");
    }
    if (v < 0) lowest = std::min(lowest, v), ++clamped, v = 0;
  }
  if (clamped)
    std::fprintf(stderr, "warning: %s: %zu slightly negative values (down to %g; the map's largest is %g) clamped to 0\n",
                 path.c_str(), clamped, lowest, largest);
  return map;
}

Scene load_json_scene(const std::string& path) {
  const nlohmann::json j = read_json_file(path);
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  SceneBuilder builder(path);
  Scene& scene = builder.scene();
  JsonObject root(j, path, "");

  // Camera.
  {
    JsonObject c = root.object("camera");
    float fov = c.number("fov");
    if (!(fov > 0 && fov < 180)) fail(path, c.key("fov"), "must be in (0, 180) degrees");
    scene.camera.yfov = fov * kDeg;
    Vec3 up;
    if (c.has("matrix")) {
      const auto& a = c.array("matrix");
      if (a.size() != 16) fail(path, c.key("matrix"), "must have 16 numbers (row-major 4x4)");
      float m[16];
      for (int i = 0; i < 16; ++i) m[i] = c.as_number(a[i], c.key("matrix"));
      // Camera-to-world, row-major; columns are the camera's x, y, z axes and position.
      scene.camera.position = Vec3(m[3], m[7], m[11]);
      // Exporters write a scaled matrix_world: the axes' lengths are not the camera's.
      Vec3 z(m[2], m[6], m[10]), y(m[1], m[5], m[9]);
      if (!(max_abs(z) > 0) || !(max_abs(y) > 0))
        fail(path, c.key("matrix"), "its y and z columns (the camera's up and back axes) must not be zero");
      z = normalize(z / max_abs(z));
      y = normalize(y / max_abs(y));
      scene.camera.forward = -z;
      up = y;
      if (c.has("position") || c.has("target") || c.has("direction") || c.has("up"))
        fail(path, c.key("matrix"), "give either matrix or position/target/up, not both");
    } else {
      scene.camera.position = c.vec3("position");
      scene.camera.forward = parse_aim(c, scene.camera.position, true, {});
      up = c.vec3("up", Vec3(0, 1, 0));
    }
    scene.camera.right = normalize(cross(scene.camera.forward, up));
    if (!(length2(scene.camera.right) > 0.5f))
      fail(path, c.key(c.has("matrix") ? "matrix" : "up"),
           c.has("matrix") ? "its y and z columns (up and back) must not be parallel"
                           : "must not be parallel to the view direction");
    scene.camera.up = cross(scene.camera.right, scene.camera.forward);
    c.finish();
  }
  // Film.
  {
    JsonObject f = root.object("film");
    scene.film.width = f.integer("width");
    scene.film.height = f.integer("height");
    scene.film.spp = f.integer("spp", 16);
    if (scene.film.width <= 0 || scene.film.height <= 0)
      fail(path, "film", "film size must be positive (got " + std::to_string(scene.film.width) +
                             "x" + std::to_string(scene.film.height) + ")");
    if (scene.film.spp <= 0) fail(path, f.key("spp"), "must be positive");
    f.finish();
  }
  // Materials: name -> index.
  std::map<std::string, uint32_t> materials;
  if (root.has("materials")) {
    JsonObject mo = root.object("materials");
    const auto& mj = root.raw("materials");
    for (auto it = mj.begin(); it != mj.end(); ++it) {
      materials[it.key()] =
          builder.add_material(parse_material(mo.object(it.key()), it.key(), builder, dir));
    }
    mo.finish();
  }
  uint32_t default_material = UINT32_MAX;
  auto material_ref = [&](JsonObject& o, const std::string& k) -> uint32_t {
    if (!o.has(k)) {
      if (default_material == UINT32_MAX) {
        Material m;
        m.name = "default";
        default_material = builder.add_material(m);
      }
      return default_material;
    }
    std::string name = o.string(k);
    auto it = materials.find(name);
    if (it == materials.end()) fail(path, o.key(k), "no material named '" + name + "'");
    return it->second;
  };
  // Geometry.
  const auto& geo = root.array("geometry");
  if (geo.empty()) fail(path, "geometry", "scene has no geometry (empty list)");
  for (size_t i = 0; i < geo.size(); ++i) {
    JsonObject g(geo[i], path, "geometry[" + std::to_string(i) + "]");
    Mat4 xf = Mat4::identity();
    if (g.has("transform")) {
      JsonObject t = g.object("transform");
      xf = parse_transform(t);
      t.finish();
    }
    if (g.has("file") == g.has("shape"))
      fail(path, g.key("file"), "each geometry entry needs exactly one of file or shape");
    if (g.has("file")) {
      GeometryOptions opt;
      opt.to_world = xf;
      if (g.has("material")) opt.override_material = static_cast<int>(material_ref(g, "material"));
      if (g.has("materials")) {
        JsonObject mm = g.object("materials");
        const auto& mj = g.raw("materials");
        for (auto it = mj.begin(); it != mj.end(); ++it)
          opt.material_map.emplace_back(it.key(), material_ref(mm, it.key()));
        mm.finish();
      }
      std::filesystem::path file = dir / g.string("file");
      std::string ext = file.extension().string();
      for (auto& ch : ext) ch = static_cast<char>(std::tolower(ch));
      if (ext == ".obj")
        load_obj(file.string(), builder, opt);
      else if (ext == ".gltf" || ext == ".glb")
        load_gltf(file.string(), builder, opt, false);
      else
        fail(path, g.key("file"), "unknown geometry format '" + ext + "' (expected .obj, .gltf, .glb)");
    } else {
      MeshData mesh = make_shape(g);
      mesh.material = material_ref(g, "material");
      builder.add_mesh(mesh, xf, path + ": " + g.key("shape"));
    }
    g.finish();
  }
  // Lights.
  if (root.has("lights")) {
    const auto& lights = root.array("lights");
    for (size_t i = 0; i < lights.size(); ++i) {
      std::string key = "lights[" + std::to_string(i) + "]";
      scene.lights.push_back(light_from_json(lights[i], path, key));
      // Shots key lights by name: two of one name would bind only one.
      const std::string& name = scene.lights.back().name;
      for (size_t k = 0; k + 1 < scene.lights.size(); ++k)
        if (!name.empty() && scene.lights[k].name == name)
          fail(path, key + ".name", "'" + name + "' is also lights[" + std::to_string(k) + "]'s name");
    }
  }
  if (root.has("environment")) scene.environment = environment_from_json(root.raw("environment"), path, dir, true);
  root.finish();
  return builder.finish();
}

}  // namespace relight::detail
