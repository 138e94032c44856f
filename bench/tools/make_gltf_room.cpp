// relight_make_gltf_room: the accuracy benchmark's furnished room, written as a glTF 2.0 file of
// the kind a DCC exports (issue 26, item 6: accuracy beyond the Lambertian Cornell box).
//
//   relight_make_gltf_room OUT_DIR
//
// writes, into OUT_DIR (bench/scenes/ in the repository; the files there are this tool's output):
//   gltf_room.gltf          a closed room (floor, ceiling, four walls: a dark floor ~0.2, light
//                           ceiling, back and front walls ~0.8, a red and a green side wall), a
//                           cube, a tall tower and a shelf (two uprights, four boards, a node
//                           hierarchy), a perspective camera inside the room and
//                           KHR_lights_punctual: two point lights and a spot. Every material is
//                           glTF's default dielectric: pbrMetallicRoughness with only
//                           baseColorFactor chosen (metallicFactor 0, roughnessFactor 1).
//   gltf_room_metal.gltf    the same room with the cube, tower and shelf rough metals (gold
//                           roughness 0.5, copper 0.3, steel 0.5); the walls as above.
//   gltf_room_textured.gltf the metal room with a textured floor: a checker of polished metal
//                           and rough dark dielectric tiles (0.5 m) from a baseColorTexture (sRGB)
//                           and a metallicRoughnessTexture (linear; G roughness, B metallic), both
//                           16x16 PNGs tiled by KHR_texture_transform (scale 4 x 5 over the floor's
//                           TEXCOORD_0), embedded as data URIs.
//   gltf_room_lambert.json  a relight scene of gltf_room.gltf's meshes with every material's
//                           dielectric specular weight 0 (pure Lambertian; glTF itself says this
//                           only through KHR_materials_specular, which relight's glTF loader does
//                           not read) and the same camera and lights, converted as the glTF
//                           loader converts them (candela / 683 = W/sr).
//
// Each file is one file: the binary buffer is embedded as a base64 data URI. Every box is closed
// with flat per-face normals and counter-clockwise winding seen from the side the normal points
// to: furniture faces outward, the room's six faces inward (relight's gather samples are
// one-sided and take the winding's side). The output is deterministic (same bytes every run).
#include <nlohmann/json.hpp>

#include "core/image.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using json = nlohmann::ordered_json;

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator*(V3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V3 normalize(V3 a) { return a * (1.0 / std::sqrt(dot(a, a))); }

double radians(double deg) { return deg * std::numbers::pi / 180.0; }

// A quaternion [x, y, z, w] turning (0, 0, -1), the direction glTF cameras and spots look
// along, to the unit direction d (the shortest arc; d must not be (0, 0, 1)).
std::array<double, 4> aim_quaternion(V3 d) {
  const V3 a{0, 0, -1};
  d = normalize(d);
  const V3 axis = cross(a, d);
  const double w = 1.0 + dot(a, d);
  const double n = std::sqrt(dot(axis, axis) + w * w);
  return {axis.x / n, axis.y / n, axis.z / n, w / n};
}

// A quaternion of a rotation by deg degrees about +Y.
std::array<double, 4> yaw_quaternion(double deg) {
  const double h = radians(deg) / 2;
  return {0, std::sin(h), 0, std::cos(h)};
}

// Rotates v by the unit quaternion q = [x, y, z, w].
V3 rotate(const std::array<double, 4>& q, V3 v) {
  const V3 u{q[0], q[1], q[2]};
  const double s = q[3];
  return u * (2 * dot(u, v)) + v * (s * s - dot(u, u)) + cross(u, v) * (2 * s);
}

// One primitive's triangles: positions and normals (float), indices (uint16).
struct Primitive {
  std::vector<float> positions, normals, uvs;  // uvs: none, or 2 per vertex (TEXCOORD_0)
  std::vector<uint16_t> indices;
  int material = 0;

  // A quad p0 p1 p2 p3, counter-clockwise seen from the side n points to (checked).
  void quad(V3 p0, V3 p1, V3 p2, V3 p3, V3 n) {
    const V3 face = cross(p1 - p0, p2 - p0);
    if (!(dot(face, n) > 0) || !(dot(cross(p2 - p0, p3 - p0), n) > 0))
      throw std::logic_error("a quad's winding does not face its normal");
    if (positions.size() / 3 + 4 > 65535) throw std::logic_error("too many vertices for uint16 indices");
    const auto base = static_cast<uint16_t>(positions.size() / 3);
    for (V3 p : {p0, p1, p2, p3}) {
      positions.insert(positions.end(), {float(p.x), float(p.y), float(p.z)});
      normals.insert(normals.end(), {float(n.x), float(n.y), float(n.z)});
    }
    indices.insert(indices.end(), {base, uint16_t(base + 1), uint16_t(base + 2), base,
                                   uint16_t(base + 2), uint16_t(base + 3)});
  }

  // The six faces of the box [lo, hi]; inward: normals and winding towards the inside (a room).
  // only: a bit mask of the faces to add (bit k: -X +X -Y +Y -Z +Z), all by default.
  void box(V3 lo, V3 hi, bool inward = false, unsigned only = 0x3f) {
    // For each axis and side: the normal and the face's corners, counter-clockwise seen from
    // outside (a right-handed loop about the outward normal).
    auto corner = [&](int ix, int iy, int iz) { return V3{ix ? hi.x : lo.x, iy ? hi.y : lo.y, iz ? hi.z : lo.z}; };
    struct Face {
      V3 n;
      std::array<std::array<int, 3>, 4> c;
    };
    const std::array<Face, 6> faces{{
        {{-1, 0, 0}, {{{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}}},
        {{1, 0, 0}, {{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}}},
        {{0, -1, 0}, {{{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}}},
        {{0, 1, 0}, {{{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}}}},
        {{0, 0, -1}, {{{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}}}},
        {{0, 0, 1}, {{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}}},
    }};
    for (int k = 0; k < 6; ++k) {
      if (!(only >> k & 1u)) continue;
      const Face& f = faces[k];
      V3 p[4];
      for (int i = 0; i < 4; ++i) p[i] = corner(f.c[i][0], f.c[i][1], f.c[i][2]);
      if (inward)
        quad(p[0], p[3], p[2], p[1], f.n * -1.0);
      else
        quad(p[0], p[1], p[2], p[3], f.n);
    }
  }
};

// The binary buffer and the JSON arrays that describe it.
class Writer {
 public:
  json buffer_views = json::array(), accessors = json::array();

  // Appends a primitive's three arrays; returns its glTF primitive object.
  json add(const Primitive& p) {
    const size_t count = p.positions.size() / 3;
    std::array<float, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], p.positions[3 * i + c]);
        hi[c] = std::max(hi[c], p.positions[3 * i + c]);
      }
    const int pos = accessor(view(p.positions.data(), p.positions.size() * 4, 34962), 5126, count, "VEC3");
    accessors[pos]["min"] = lo;
    accessors[pos]["max"] = hi;
    const int nrm = accessor(view(p.normals.data(), p.normals.size() * 4, 34962), 5126, count, "VEC3");
    const int idx = accessor(view(p.indices.data(), p.indices.size() * 2, 34963), 5123, p.indices.size(), "SCALAR");
    json attributes{{"POSITION", pos}, {"NORMAL", nrm}};
    if (!p.uvs.empty()) {
      if (p.uvs.size() != 2 * count) throw std::logic_error("a primitive's uvs are not 2 per vertex");
      attributes["TEXCOORD_0"] = accessor(view(p.uvs.data(), p.uvs.size() * 4, 34962), 5126, count, "VEC2");
    }
    return json{{"attributes", attributes}, {"indices", idx}, {"material", p.material}, {"mode", 4}};
  }

  json buffer() const {
    return json{{"byteLength", bytes_.size()},
                {"uri", "data:application/octet-stream;base64," + base64(bytes_)}};
  }

 private:
  std::vector<unsigned char> bytes_;

  int view(const void* data, size_t size, int target) {
    while (bytes_.size() % 4) bytes_.push_back(0);  // every view starts 4-byte aligned
    const size_t offset = bytes_.size();
    const auto* b = static_cast<const unsigned char*>(data);
    bytes_.insert(bytes_.end(), b, b + size);  // (the host is little-endian, as glTF is)
    buffer_views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}, {"target", target}});
    return static_cast<int>(buffer_views.size() - 1);
  }
  int accessor(int view_index, int component_type, size_t count, const char* type) {
    accessors.push_back({{"bufferView", view_index}, {"componentType", component_type}, {"count", count},
                         {"type", type}});
    return static_cast<int>(accessors.size() - 1);
  }

 public:
  static std::string base64(const std::vector<unsigned char>& in) {
    static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    for (size_t i = 0; i < in.size(); i += 3) {
      const uint32_t a = in[i], b = i + 1 < in.size() ? in[i + 1] : 0, c = i + 2 < in.size() ? in[i + 2] : 0;
      const uint32_t v = a << 16 | b << 8 | c;
      out += k[v >> 18 & 63];
      out += k[v >> 12 & 63];
      out += i + 1 < in.size() ? k[v >> 6 & 63] : '=';
      out += i + 2 < in.size() ? k[v & 63] : '=';
    }
    return out;
  }
};

// The PNG file of an 8-bit RGB image of w x h texels (row 0 at the top), as relight writes
// PNGs (core/image.h write_png), made through a temporary file at `scratch`.
std::vector<unsigned char> png_rgb(const std::string& scratch, int w, int h, const std::vector<unsigned char>& rgb) {
  std::vector<float> v(rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i) v[i] = rgb[i] / 255.0f;  // (write_png rounds back to the byte)
  relight::write_png(scratch, w, h, v);
  std::ifstream f(scratch, std::ios::binary);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  f.close();
  std::remove(scratch.c_str());
  if (bytes.empty()) throw std::runtime_error(scratch + ": cannot read back the PNG");
  return bytes;
}

// The floor's two tile textures: a 2 x 2 checker of 8 x 8 texel squares (`a` at the top left).
std::vector<unsigned char> checker(std::array<unsigned char, 3> a, std::array<unsigned char, 3> b) {
  std::vector<unsigned char> rgb;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const auto& c = ((x / 8) ^ (y / 8)) ? b : a;
      rgb.insert(rgb.end(), c.begin(), c.end());
    }
  return rgb;
}

struct MaterialDef {
  const char* name;
  std::array<double, 3> base;
  double metallic, roughness;
};

// The room. Metres, +Y up; the room spans x [-2, 2], y [0, 2.6], z [-5, 0]; the camera stands
// 0.35 m in front of the front wall (z = 0) looking down -Z towards the back wall.
constexpr double kX = 2.0, kH = 2.6, kD = 5.0;

struct Light {
  const char* name;
  const char* type;
  V3 position, target;  // target: spots only
  std::array<double, 3> color;
  double candela;
  double inner_deg = 0, outer_deg = 0;
};
const std::array<Light, 3> kLights{{
    {"ceiling_lamp", "point", {0.0, 2.3, -2.6}, {}, {1.0, 0.9, 0.78}, 3500},
    {"fill_lamp", "point", {1.35, 1.25, -0.9}, {}, {0.8, 0.88, 1.0}, 800},
    {"spot", "spot", {-1.65, 2.4, -1.1}, {0.45, 0.6, -3.4}, {1.0, 0.95, 0.85}, 7000, 18, 28},
}};
const V3 kCameraPosition{0.0, 1.45, -0.35};
const double kCameraPitchDeg = -10, kCameraYfovDeg = 55, kAspect = 4.0 / 3.0;

// Writes one glTF file; metal: the furniture's materials are rough metals; textured: and the
// floor a textured checker of metal and dielectric tiles.
json make_gltf(bool metal, bool textured = false, const std::string& scratch = "") {
  std::vector<MaterialDef> materials = {
      {"floor_dark", {0.2, 0.17, 0.14}, 0, 1},
      {"wall_light", {0.8, 0.78, 0.74}, 0, 1},
      {"wall_red", {0.63, 0.065, 0.05}, 0, 1},
      {"wall_green", {0.14, 0.45, 0.091}, 0, 1},
  };
  if (metal) {
    materials.push_back({"gold", {1.0, 0.77, 0.34}, 1, 0.5});
    materials.push_back({"copper", {0.95, 0.64, 0.54}, 1, 0.3});
    materials.push_back({"steel", {0.56, 0.57, 0.58}, 1, 0.5});
  } else {
    materials.push_back({"cube_white", {0.75, 0.73, 0.68}, 0, 1});
    materials.push_back({"tower_blue", {0.2, 0.32, 0.6}, 0, 1});
    materials.push_back({"shelf_wood", {0.5, 0.32, 0.18}, 0, 1});
  }
  enum { kFloor, kWallLight, kRed, kGreen, kCube, kTower, kShelf };

  Writer w;
  json meshes = json::array(), nodes = json::array();
  auto mesh = [&](const char* name, std::vector<Primitive> prims) {
    json m{{"name", name}, {"primitives", json::array()}};
    for (const Primitive& p : prims) m["primitives"].push_back(w.add(p));
    meshes.push_back(m);
    return static_cast<int>(meshes.size() - 1);
  };
  auto prim = [](int material) {
    Primitive p;
    p.material = material;
    return p;
  };

  // The room: one mesh, a primitive per surface (its own material), all facing inward.
  const V3 lo{-kX, 0, -kD}, hi{kX, kH, 0};
  Primitive floor = prim(kFloor), ceiling = prim(kWallLight), back = prim(kWallLight), front = prim(kWallLight),
            left = prim(kRed), right = prim(kGreen);
  left.box(lo, hi, true, 1u << 0);
  right.box(lo, hi, true, 1u << 1);
  floor.box(lo, hi, true, 1u << 2);
  if (textured)  // TEXCOORD_0: the floor's x and z over [0, 1]
    for (size_t i = 0; i < floor.positions.size(); i += 3)
      floor.uvs.insert(floor.uvs.end(), {float((floor.positions[i] + kX) / (2 * kX)), float(-floor.positions[i + 2] / kD)});
  ceiling.box(lo, hi, true, 1u << 3);
  back.box(lo, hi, true, 1u << 4);
  front.box(lo, hi, true, 1u << 5);
  const int room = mesh("room", {floor, ceiling, back, front, left, right});

  // Furniture, each modelled about its own origin (the bottom face's centre) and placed by its
  // node: the cube, the tower, and the shelf's uprights and boards as children of the shelf.
  auto box_mesh = [&](const char* name, int material, V3 size, V3 centre_offset = {}) {
    Primitive p = prim(material);
    const V3 half = size * 0.5;
    const V3 c = centre_offset + V3{0, half.y, 0};
    p.box(c - half, c + half);
    return mesh(name, {p});
  };
  const int cube = box_mesh("cube", kCube, {0.7, 0.7, 0.7});
  const int tower = box_mesh("tower", kTower, {0.45, 1.9, 0.45});
  const double depth = 0.32, board_w = 1.15, upright_w = 0.04, height = 1.6, board_t = 0.03;
  const int upright = box_mesh("shelf_upright", kShelf, {upright_w, height, depth});
  const int board = box_mesh("shelf_board", kShelf, {board_w, board_t, depth});

  auto node = [&](json n) {
    nodes.push_back(std::move(n));
    return static_cast<int>(nodes.size() - 1);
  };
  std::vector<int> roots;
  roots.push_back(node({{"name", "room"}, {"mesh", room}}));
  roots.push_back(node({{"name", "cube"}, {"mesh", cube}, {"rotation", yaw_quaternion(25)},
                        {"translation", {-0.7, 0.0, -2.8}}}));
  roots.push_back(node({{"name", "tower"}, {"mesh", tower}, {"rotation", yaw_quaternion(-15)},
                        {"translation", {0.95, 0.0, -3.6}}}));
  std::vector<int> shelf_parts;
  const double x_upright = (board_w + upright_w) / 2 + 0.005;  // 5 mm clear of the boards' ends
  for (double sx : {-1.0, 1.0})
    shelf_parts.push_back(node({{"name", sx < 0 ? "shelf_upright_left" : "shelf_upright_right"},
                                {"mesh", upright},
                                {"translation", {sx * x_upright, 0.0, 0.0}}}));
  const std::array<double, 4> board_y{0.12, 0.55, 1.0, height - board_t - 0.005};
  for (size_t i = 0; i < board_y.size(); ++i)
    shelf_parts.push_back(node({{"name", "shelf_board_" + std::to_string(i)},
                                {"mesh", board},
                                {"translation", {0.0, board_y[i], 0.0}}}));
  // Against the back wall, 5 cm clear of it.
  roots.push_back(node({{"name", "shelf"}, {"children", shelf_parts},
                        {"translation", {-1.05, 0.0, -kD + 0.05 + depth / 2}}}));

  // The camera: pitched down about X only (no roll).
  const V3 view{0, std::sin(radians(kCameraPitchDeg)), -std::cos(radians(kCameraPitchDeg))};
  roots.push_back(node({{"name", "camera"}, {"camera", 0}, {"rotation", aim_quaternion(view)},
                        {"translation", {kCameraPosition.x, kCameraPosition.y, kCameraPosition.z}}}));

  json lights = json::array();
  for (size_t i = 0; i < kLights.size(); ++i) {
    const Light& l = kLights[i];
    json gl{{"name", l.name}, {"type", l.type}, {"color", l.color}, {"intensity", l.candela}};
    json n{{"name", std::string(l.name) + "_node"},
           {"translation", {l.position.x, l.position.y, l.position.z}},
           {"extensions", {{"KHR_lights_punctual", {{"light", i}}}}}};
    if (std::string(l.type) == "spot") {
      gl["spot"] = {{"innerConeAngle", radians(l.inner_deg)}, {"outerConeAngle", radians(l.outer_deg)}};
      const std::array<double, 4> q = aim_quaternion(l.target - l.position);
      const V3 d = rotate(q, {0, 0, -1});
      if (dot(d, normalize(l.target - l.position)) < 0.999999) throw std::logic_error("spot aim");
      n["rotation"] = q;
    }
    lights.push_back(gl);
    roots.push_back(node(n));
  }

  json mats = json::array();
  for (const MaterialDef& m : materials)
    mats.push_back({{"name", m.name},
                    {"pbrMetallicRoughness",
                     {{"baseColorFactor", {m.base[0], m.base[1], m.base[2], 1.0}},
                      {"metallicFactor", m.metallic},
                      {"roughnessFactor", m.roughness}}}});

  json g;
  g["asset"] = {{"version", "2.0"}, {"generator", "relight bench/tools/make_gltf_room.cpp"}};
  g["extensionsUsed"] = {"KHR_lights_punctual"};
  if (textured) {
    // Light tiles: polished metal (base sRGB 210, roughness 0.25, metallic 1); dark tiles:
    // rough dielectric (base sRGB 70/55/45, roughness 1, metallic 0). Factors 1: the textures rule.
    const json tiling{{"KHR_texture_transform", {{"scale", {4.0, 5.0}}}}};
    json& floor_mat = mats[kFloor];
    floor_mat["name"] = "floor_checker";
    floor_mat["pbrMetallicRoughness"] = {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}},
                                         {"metallicFactor", 1.0},
                                         {"roughnessFactor", 1.0},
                                         {"baseColorTexture", {{"index", 0}, {"extensions", tiling}}},
                                         {"metallicRoughnessTexture", {{"index", 1}, {"extensions", tiling}}}};
    g["extensionsUsed"].push_back("KHR_texture_transform");
    auto image = [&](const std::vector<unsigned char>& rgb) {
      return json{{"mimeType", "image/png"},
                  {"uri", "data:image/png;base64," + Writer::base64(png_rgb(scratch, 16, 16, rgb))}};
    };
    g["images"] = {image(checker({210, 210, 210}, {70, 55, 45})), image(checker({0, 64, 255}, {0, 255, 0}))};
    g["samplers"] = {{{"wrapS", 10497}, {"wrapT", 10497}}};
    g["textures"] = {{{"source", 0}, {"sampler", 0}}, {{"source", 1}, {"sampler", 0}}};
  }
  g["extensions"] = {{"KHR_lights_punctual", {{"lights", lights}}}};
  g["scene"] = 0;
  g["scenes"] = {{{"name", textured ? "gltf_room_textured" : metal ? "gltf_room_metal" : "gltf_room"}, {"nodes", roots}}};
  g["nodes"] = nodes;
  g["cameras"] = {{{"name", "camera"},
                   {"type", "perspective"},
                   {"perspective", {{"aspectRatio", kAspect}, {"yfov", radians(kCameraYfovDeg)},
                                    {"znear", 0.05}, {"zfar", 100.0}}}}};
  g["meshes"] = meshes;
  g["materials"] = mats;
  g["accessors"] = w.accessors;
  g["bufferViews"] = w.buffer_views;
  g["buffers"] = {w.buffer()};
  return g;
}

// gltf_room.gltf's meshes as a relight scene whose materials have specular 0, with the glTF's
// camera and lights (W/sr = cd / 683; softness = 1 - inner / outer, as the glTF loader sets it).
json make_lambert_scene(const json& gltf) {
  json materials = json::object(), map = json::object();
  for (const json& m : gltf["materials"]) {
    const std::string name = m["name"].get<std::string>() + "_lambert";
    const json& f = m["pbrMetallicRoughness"]["baseColorFactor"];
    materials[name] = {{"baseColor", {f[0], f[1], f[2]}},
                       {"metallic", m["pbrMetallicRoughness"]["metallicFactor"]},
                       {"roughness", m["pbrMetallicRoughness"]["roughnessFactor"]},
                       {"specular", 0}};
    map[m["name"].get<std::string>()] = name;
  }
  const V3 view{0, std::sin(radians(kCameraPitchDeg)), -std::cos(radians(kCameraPitchDeg))};
  json lights = json::array();
  for (const Light& l : kLights) {
    json j{{"name", l.name}, {"type", l.type},
           {"position", {l.position.x, l.position.y, l.position.z}},
           {"color", l.color}, {"intensity", l.candela / 683.0}};
    if (std::string(l.type) == "spot") {
      j["target"] = {l.target.x, l.target.y, l.target.z};
      j["coneAngle"] = l.outer_deg;
      j["softness"] = 1.0 - l.inner_deg / l.outer_deg;
    }
    lights.push_back(j);
  }
  json s;
  s["camera"] = {{"position", {kCameraPosition.x, kCameraPosition.y, kCameraPosition.z}},
                 {"direction", {view.x, view.y, view.z}},
                 {"up", {0, 1, 0}},
                 {"fov", kCameraYfovDeg}};
  s["film"] = {{"width", 640}, {"height", 480}, {"spp", 16}};
  s["materials"] = materials;
  s["geometry"] = {{{"file", "gltf_room.gltf"}, {"materials", map}}};
  s["lights"] = lights;
  return s;
}

void write(const std::string& path, const json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << j.dump(1) << '\n';
    if (!f) throw std::runtime_error(tmp + ": cannot write");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error(path + ": cannot rename into place");
  std::printf("wrote %s\n", path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: relight_make_gltf_room OUT_DIR\n");
    return 2;
  }
  try {
    const std::string dir = argv[1];
    const json room = make_gltf(false);
    write(dir + "/gltf_room.gltf", room);
    write(dir + "/gltf_room_metal.gltf", make_gltf(true));
    write(dir + "/gltf_room_textured.gltf", make_gltf(true, true, dir + "/.make_gltf_room_texture.png"));
    write(dir + "/gltf_room_lambert.json", make_lambert_scene(room));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relight_make_gltf_room: %s\n", e.what());
    return 1;
  }
  return 0;
}
