#include "scene/shapes.h"

namespace relight::detail {

MeshData make_sphere(const Vec3& center, float radius, int segments, bool inward) {
  MeshData m;
  const int rings = segments / 2;
  for (int r = 0; r <= rings; ++r) {
    float theta = kPi * r / rings;
    for (int s = 0; s <= segments; ++s) {
      float phi = 2 * kPi * s / segments;
      Vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
      m.positions.push_back(center + n * radius);
      m.normals.push_back(inward ? -n : n);
      m.uvs.push_back({static_cast<float>(s) / segments, static_cast<float>(r) / rings});
    }
  }
  auto id = [&](int r, int s) { return static_cast<uint32_t>(r * (segments + 1) + s); };
  auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    m.indices.push_back(a);
    m.indices.push_back(inward ? c : b);
    m.indices.push_back(inward ? b : c);
  };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      // Outward winding: counter-clockwise seen from outside.
      if (r != 0) tri(id(r, s), id(r + 1, s), id(r, s + 1));
      if (r != rings - 1) tri(id(r, s + 1), id(r + 1, s), id(r + 1, s + 1));
    }
  return m;
}

namespace {

MeshData make_quad(const Vec3 c[4]) {
  MeshData m;
  for (int i = 0; i < 4; ++i) m.positions.push_back(c[i]);
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

MeshData make_box(const Vec3& lo, const Vec3& hi) {
  MeshData m;
  // Six outward-facing quads, flat normals.
  const Vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                     {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  const int f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 4, 7, 3},
                       {1, 2, 6, 5}, {0, 1, 5, 4}, {3, 7, 6, 2}};
  for (const auto& q : f) {
    uint32_t b = static_cast<uint32_t>(m.positions.size());
    for (int i : q) m.positions.push_back(p[i]);
    for (uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(b + i);
  }
  return m;
}

MeshData make_torus(const Vec3& center, float major, float minor, int seg_major, int seg_minor) {
  MeshData m;
  for (int i = 0; i <= seg_major; ++i) {
    float u = 2 * kPi * i / seg_major;
    Vec3 ring(std::cos(u), 0, -std::sin(u));
    for (int j = 0; j <= seg_minor; ++j) {
      float v = 2 * kPi * j / seg_minor;
      Vec3 n = ring * std::cos(v) + Vec3(0, std::sin(v), 0);
      m.positions.push_back(center + ring * major + n * minor);
      m.normals.push_back(n);
      m.uvs.push_back({static_cast<float>(i) / seg_major, static_cast<float>(j) / seg_minor});
    }
  }
  auto id = [&](int i, int j) { return static_cast<uint32_t>(i * (seg_minor + 1) + j); };
  for (int i = 0; i < seg_major; ++i)
    for (int j = 0; j < seg_minor; ++j) {
      m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

int segments_of(JsonObject& o, const char* k, int dflt, int lo) {
  int s = o.integer(k, dflt);
  if (s < lo || s > 4096) fail(o.file(), o.key(k), "must be in [" + std::to_string(lo) + ", 4096]");
  return s;
}

}  // namespace

MeshData make_shape(JsonObject& o) {
  std::string shape = o.string("shape");
  if (shape == "quad") {
    const auto& a = o.array("corners");
    if (a.size() != 4) fail(o.file(), o.key("corners"), "a quad needs 4 corners");
    Vec3 c[4];
    for (int i = 0; i < 4; ++i) c[i] = o.as_vec3(a[i], o.key("corners") + "[" + std::to_string(i) + "]");
    return make_quad(c);
  }
  if (shape == "box") {
    Vec3 lo = o.vec3("min"), hi = o.vec3("max");
    if (!(lo.x < hi.x && lo.y < hi.y && lo.z < hi.z))
      fail(o.file(), o.key("max"), "must be greater than min on every axis");
    return make_box(lo, hi);
  }
  if (shape == "sphere") {
    Vec3 c = o.vec3("center");
    float r = o.number("radius");
    if (!(r > 0)) fail(o.file(), o.key("radius"), "must be positive");
    int s = segments_of(o, "segments", 64, 4);
    return make_sphere(c, r, s, o.boolean("inward", false));
  }
  if (shape == "torus") {
    Vec3 c = o.vec3("center");
    float R = o.number("majorRadius"), r = o.number("minorRadius");
    if (!(R > 0 && r > 0)) fail(o.file(), o.key("minorRadius"), "radii must be positive");
    int a = segments_of(o, "majorSegments", 128, 3), b = segments_of(o, "minorSegments", 32, 3);
    return make_torus(c, R, r, a, b);
  }
  if (shape == "mesh") {
    MeshData m;
    const auto& p = o.array("positions");
    for (size_t i = 0; i < p.size(); ++i)
      m.positions.push_back(o.as_vec3(p[i], o.key("positions") + "[" + std::to_string(i) + "]"));
    const auto& idx = o.array("indices");
    for (size_t i = 0; i < idx.size(); ++i) {
      if (!idx[i].is_number_unsigned())
        fail(o.file(), o.key("indices") + "[" + std::to_string(i) + "]", "must be a non-negative integer");
      // Checked as 64 bits: get<uint32_t>() would wrap 4294967298 to 2.
      const uint64_t v = idx[i].get<uint64_t>();
      if (v >= p.size())
        fail(o.file(), o.key("indices") + "[" + std::to_string(i) + "]",
             "index " + std::to_string(v) + " is out of range (" + std::to_string(p.size()) + " positions)");
      m.indices.push_back(static_cast<uint32_t>(v));
    }
    if (o.has("normals")) {
      const auto& n = o.array("normals");
      if (n.size() != p.size()) fail(o.file(), o.key("normals"), "needs one normal per position");
      for (size_t i = 0; i < n.size(); ++i)
        m.normals.push_back(o.as_vec3(n[i], o.key("normals") + "[" + std::to_string(i) + "]"));
    }
    return m;
  }
  fail(o.file(), o.key("shape"),
       "unknown shape '" + shape + "' (expected quad, box, sphere, torus or mesh)");
}

}  // namespace relight::detail
