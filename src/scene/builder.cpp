#include "scene/builder.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>

#include "core/color.h"
#include "core/image.h"
#include "core/error.h"

namespace relight::detail {

uint32_t SceneBuilder::add_material(Material m) {
  scene_.materials.push_back(std::move(m));
  return static_cast<uint32_t>(scene_.materials.size() - 1);
}

int SceneBuilder::add_texture(Texture t) {
  scene_.textures.push_back(std::move(t));
  return static_cast<int>(scene_.textures.size() - 1);
}

void SceneBuilder::add_mesh(const MeshData& mesh, const Mat4& to_world, const std::string& where) {
  const size_t nv = mesh.positions.size();
  if (mesh.indices.size() % 3 != 0) fail(where, "indices", "count is not a multiple of 3");
  for (uint32_t i : mesh.indices)
    if (i >= nv) fail(where, "indices", "index " + std::to_string(i) + " out of range");
  for (const Vec3& p : mesh.positions)
    if (!is_finite(p)) fail(where, "positions", "non-finite vertex position");
  for (const Vec2& uv : mesh.uvs)
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) fail(where, "uvs", "non-finite texture coordinate");
  const bool has_n = mesh.normals.size() == nv;
  const bool has_uv = mesh.uvs.size() == nv;
  const Mat4 nm = to_world.normal_matrix();
  const bool flip = to_world.det3() < 0;  // mirroring transforms reverse the winding
  auto push_vertex = [&](uint32_t i, const Vec3& flat_n) {
    scene_.positions.push_back(to_world.point(mesh.positions[i]));
    Vec3 n = has_n ? normalize(nm.vector(mesh.normals[i])) : flat_n;
    if (!is_finite(n) || length2(n) == 0) n = flat_n;
    scene_.normals.push_back(n);
    scene_.uvs.push_back(has_uv ? mesh.uvs[i] : Vec2{});
    return static_cast<uint32_t>(scene_.positions.size() - 1);
  };
  const size_t base = scene_.positions.size();
  if (has_n) {
    for (uint32_t i = 0; i < nv; ++i) push_vertex(i, Vec3(0, 0, 1));
  }
  for (size_t t = 0; t < mesh.indices.size() / 3; ++t) {
    uint32_t m = mesh.triangle_materials.empty() ? mesh.material : mesh.triangle_materials[t];
    uint32_t a = mesh.indices[3 * t], b = mesh.indices[3 * t + 1], c = mesh.indices[3 * t + 2];
    if (flip) std::swap(b, c);
    Triangle tri{};
    tri.material = m;
    if (has_n) {
      tri.v[0] = static_cast<uint32_t>(base + a);
      tri.v[1] = static_cast<uint32_t>(base + b);
      tri.v[2] = static_cast<uint32_t>(base + c);
    } else {
      Vec3 pa = to_world.point(mesh.positions[a]), pb = to_world.point(mesh.positions[b]),
           pc = to_world.point(mesh.positions[c]);
      Vec3 fn = normalize(cross(pb - pa, pc - pa));
      tri.v[0] = push_vertex(a, fn);
      tri.v[1] = push_vertex(b, fn);
      tri.v[2] = push_vertex(c, fn);
    }
    scene_.triangles.push_back(tri);
  }
}

Scene SceneBuilder::finish() {
  Scene& s = scene_;
  // Degenerate triangles (zero or non-finite area, relative to their edge lengths) cannot be
  // hit reliably and have no normal: drop them. The test is scale-free (edges divided by the
  // largest edge component first), so a triangle 1e10 across or 1e-20 across is not taken for
  // a degenerate one because its squared area over- or underflows a float.
  std::vector<Triangle> kept;
  kept.reserve(s.triangles.size());
  for (const Triangle& t : s.triangles) {
    Vec3 a = s.positions[t.v[0]], b = s.positions[t.v[1]], c = s.positions[t.v[2]];
    Vec3 e0 = b - a, e1 = c - a, e2 = c - b;
    const float scale = std::max(max_abs(e0), max_abs(e1));
    if (!(scale > 0) || !std::isfinite(scale)) continue;
    e0 = e0 / scale, e1 = e1 / scale, e2 = e2 / scale;
    float cr = length(cross(e0, e1));
    float longest = std::max(length2(e0), std::max(length2(e1), length2(e2)));
    if (!(std::isfinite(cr) && cr > 1e-7f * longest && cr > 0)) continue;
    kept.push_back(t);
  }
  s.dropped_triangles = s.triangles.size() - kept.size();
  s.triangles = std::move(kept);
  if (s.dropped_triangles > 0)
    std::fprintf(stderr, "warning: %s: dropped %zu degenerate triangle(s)\n", s.source.c_str(),
                 s.dropped_triangles);
  if (s.triangles.empty()) fail(s.source, "geometry", "scene has no geometry (no valid triangles)");
  for (const Triangle& t : s.triangles)
    if (t.material >= s.materials.size()) fail(s.source, "materials", "material index out of range");
  s.bounds_min = Vec3(INFINITY);
  s.bounds_max = Vec3(-INFINITY);
  s.total_area = 0;
  for (size_t t = 0; t < s.triangles.size(); ++t) {
    for (uint32_t v : s.triangles[t].v) {
      s.bounds_min = vmin(s.bounds_min, s.positions[v]);
      s.bounds_max = vmax(s.bounds_max, s.positions[v]);
    }
    s.total_area += s.triangle_area(t);
  }
  auto beyond = [](const Vec3& p) { return max_abs(p) > kMaxCoordinate; };
  char limit[32];
  std::snprintf(limit, sizeof limit, "%g", static_cast<double>(kMaxCoordinate));
  if (beyond(s.bounds_min) || beyond(s.bounds_max))
    fail(s.source, "geometry", std::string("reaches beyond ") + limit + " from the origin (a unit mistake?)");
  if (beyond(s.camera.position))
    fail(s.source, "camera.position", std::string("is beyond ") + limit + " from the origin (a unit mistake?)");
  return std::move(scene_);
}

Texture load_texture_file(const std::string& path) {
  // Straight (unassociated) colour: a base colour is not darkened where its alpha is below 1.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) fail(path, "", "cannot read texture: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  check_image_fits(path, spec.width, spec.height, spec.nchannels);
  std::vector<float> px(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
    fail(path, "", "cannot read texture: " + in->geterror());
  bool srgb = spec.format.basesize() == 1;
  Texture t;
  t.source = path;
  t.width = spec.width;
  t.height = spec.height;
  t.texels.resize(static_cast<size_t>(spec.width) * spec.height);
  // Grey, grey + alpha, RGB or RGBA: alpha (channel 1 of 2, 3 of 4) is not used (surfaces are
  // opaque), with one warning when it is not all 1.
  const bool grey = spec.nchannels < 3;
  const int alpha = spec.nchannels == 2 ? 1 : spec.nchannels == 4 ? 3 : -1;
  bool translucent = false;
  for (size_t i = 0; i < t.texels.size(); ++i) {
    const float* p = &px[i * spec.nchannels];
    Vec3 c = grey ? Vec3(p[0]) : Vec3(p[0], p[1], p[2]);
    if (alpha >= 0 && p[alpha] < 1) translucent = true;
    if (srgb) c = Vec3(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z));
    if (!is_finite(c) || c.x < 0 || c.y < 0 || c.z < 0)
      fail(path, "", "texture has a negative or non-finite texel at (" + std::to_string(i % spec.width) + ", " +
                         std::to_string(i / spec.width) + ")");
    t.texels[i] = c;
  }
  if (translucent)
    std::fprintf(stderr, "warning: %s: the texture's alpha channel is ignored (surfaces are opaque)\n", path.c_str());
  return t;
}

void check_light(const Light& l, const std::string& file, const std::string& key, const std::string& when) {
  auto at = [&](const char* what) { return key + "." + what + when; };
  auto finite = [&](const Vec3& v, const char* what) {
    if (!is_finite(v)) fail(file, at(what), "must be finite");
  };
  finite(l.position, "position");
  finite(l.direction, "direction");
  finite(l.color, "color");
  if (!std::isfinite(l.intensity)) fail(file, at("intensity"), "must be finite");
  if (l.intensity < 0) fail(file, at("intensity"), "must not be negative");
  if (!std::isfinite(l.exposure)) fail(file, at("exposure"), "must be finite");
  if (l.color.x < 0 || l.color.y < 0 || l.color.z < 0)
    fail(file, at("color"), "must not be negative");
  const Vec3 radiance = l.scaled();
  if (!is_finite(radiance) || max_component(radiance) > kMaxLightRadiance) {
    char v[32], limit[32];
    std::snprintf(v, sizeof v, "%g", static_cast<double>(l.intensity) * std::exp2(static_cast<double>(l.exposure)) *
                                         static_cast<double>(max_component(l.color)));
    std::snprintf(limit, sizeof limit, "%g", static_cast<double>(kMaxLightRadiance));
    fail(file, at("intensity"),
         std::string("intensity x 2^exposure x color is ") + v + ", over the largest supported, " + limit +
             " (frames are computed in float; in the scene's units no light comes near it)");
  }
  if (l.type != Light::Type::Point && length2(l.direction) < 0.5f)
    fail(file, at("direction"), "must be a non-zero vector");
  if (l.type == Light::Type::Spot) {
    if (!(l.cone_angle > 0 && l.cone_angle <= kPi / 2 + 1e-6f))
      fail(file, at("coneAngle"), "must be in (0, 90] degrees");
    if (!(l.softness >= 0 && l.softness <= 1)) fail(file, at("softness"), "must be in [0, 1]");
  }
  if (l.type == Light::Type::Rect && !(length(cross(l.rect_u, l.rect_v)) > 0))
    fail(file, at("size"), "rect light must have a non-zero area");
  // Rect lights are sampled by area: a side of 1e8 lit a point 2 units away with ~1e-7 of its
  // light (the samples land far off), 1e15 overflowed the area to black.
  constexpr float kMaxRectSide = 1e6f;
  if (l.type == Light::Type::Rect && !(std::max(length(l.rect_u), length(l.rect_v)) <= kMaxRectSide)) {
    char v[32];
    std::snprintf(v, sizeof v, "%g", static_cast<double>(std::max(length(l.rect_u), length(l.rect_v))));
    fail(file, at("size"), std::string("rect light side ") + v + " is over the largest supported, 1e+06 (a unit mistake?)");
  }
}

void warn_unmodelled(const std::string& file, const std::map<std::string, int>& features) {
  if (features.empty()) return;
  std::string list;
  for (const auto& [what, n] : features)
    list += (list.empty() ? "" : ", ") + what + " in " + std::to_string(n) + (n == 1 ? " material" : " materials");
  std::fprintf(stderr, "warning: %s: material features ignored (not modelled by relight): %s\n", file.c_str(),
               list.c_str());
}

}  // namespace relight::detail
