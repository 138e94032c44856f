#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>

#include "core/color.h"

#include "core/error.h"
#include "scene/scene.h"
#include "scene/shading.h"
#include "test_util.h"

namespace relight {
namespace {

std::string base64(const std::vector<uint8_t>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = in[i] << 16 | (i + 1 < in.size() ? in[i + 1] << 8 : 0) | (i + 2 < in.size() ? in[i + 2] : 0);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[v & 63] : '=';
  }
  return out;
}

// One triangle in the XZ plane, a camera, and one light of each punctual kind.
std::string gltf_text() {
  std::vector<uint8_t> buf(44, 0);
  const float pos[9] = {-1, 0, -1, 1, 0, -1, 0, 0, 1};
  const uint16_t idx[3] = {0, 2, 1};
  std::memcpy(buf.data(), pos, 36);
  std::memcpy(buf.data() + 36, idx, 6);
  return R"({
  "asset": { "version": "2.0" },
  "scene": 0,
  "scenes": [ { "nodes": [0, 1, 2, 3, 4] } ],
  "nodes": [
    { "mesh": 0, "translation": [0, 0, 0] },
    { "camera": 0, "translation": [0, 0, 5] },
    { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0, 2, 0] },
    { "extensions": { "KHR_lights_punctual": { "light": 1 } }, "translation": [0, 3, 0],
      "rotation": [-0.70710678, 0, 0, 0.70710678] },
    { "extensions": { "KHR_lights_punctual": { "light": 2 } } }
  ],
  "cameras": [ { "type": "perspective", "perspective": { "yfov": 0.5, "aspectRatio": 2.0, "znear": 0.1 } } ],
  "extensionsUsed": [ "KHR_lights_punctual" ],
  "extensions": { "KHR_lights_punctual": { "lights": [
    { "type": "point", "intensity": 683, "color": [1, 0.5, 0.25] },
    { "type": "spot", "intensity": 1366, "spot": { "innerConeAngle": 0.2, "outerConeAngle": 0.4 } },
    { "type": "directional", "intensity": 6830 }
  ] } },
  "materials": [ { "pbrMetallicRoughness": { "baseColorFactor": [0.2, 0.4, 0.6, 1], "metallicFactor": 0.25, "roughnessFactor": 0.5 } } ],
  "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0 }, "indices": 1, "material": 0 } ] } ],
  "buffers": [ { "byteLength": 44, "uri": "data:application/octet-stream;base64,)" + base64(buf) + R"(" } ],
  "bufferViews": [ { "buffer": 0, "byteOffset": 0, "byteLength": 36 }, { "buffer": 0, "byteOffset": 36, "byteLength": 6 } ],
  "accessors": [
    { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1] },
    { "bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR" }
  ]
})";
}

// Material features relight does not model are named in one warning, not dropped silently.
TEST(Gltf, UnsupportedMaterialFeaturesAreNamed) {
  test::TempDir dir;
  std::string text = gltf_text();
  const std::string material = R"("materials": [ { "pbrMetallicRoughness")";
  ASSERT_NE(text.find(material), std::string::npos);
  text.replace(text.find(material), material.size(),
               R"("materials": [ { "emissiveFactor": [1, 0, 0], "alphaMode": "BLEND", "pbrMetallicRoughness")");
  testing::internal::CaptureStderr();
  Scene s = load_scene(dir.write("a.gltf", text));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("a.gltf: material features ignored (not modelled by relight): alphaMode BLEND (opaque) in 1 material, emission"),
            std::string::npos)
      << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  ASSERT_EQ(s.triangles.size(), 1u);
  testing::internal::CaptureStderr();
  load_scene(dir.write("b.gltf", gltf_text()));
  EXPECT_EQ(testing::internal::GetCapturedStderr().find("ignored"), std::string::npos);
}

TEST(Gltf, LoadsMeshCameraMaterialAndPunctualLightsInRelightUnits) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("a.gltf", gltf_text()));
  ASSERT_EQ(s.triangles.size(), 1u);
  EXPECT_NEAR(s.camera.yfov, 0.5f, 1e-6);
  EXPECT_NEAR(s.camera.position.z, 5.0f, 1e-6);
  EXPECT_NEAR(s.camera.forward.z, -1.0f, 1e-6);
  EXPECT_EQ(s.film.width, 640);
  EXPECT_EQ(s.film.height, 320);  // from the camera's aspect ratio
  const Material& m = s.materials[s.triangles[0].material];
  EXPECT_NEAR(m.base_color.y, 0.4f, 1e-6);
  EXPECT_NEAR(m.metallic, 0.25f, 1e-6);
  EXPECT_NEAR(m.roughness, 0.5f, 1e-6);
  ASSERT_EQ(s.lights.size(), 3u);
  // 683 cd -> 1 W/sr.
  EXPECT_EQ(s.lights[0].type, Light::Type::Point);
  EXPECT_NEAR(s.lights[0].intensity, 1.0f, 1e-6);
  EXPECT_NEAR(s.lights[0].color.y, 0.5f, 1e-6);
  EXPECT_NEAR(s.lights[0].position.y, 2.0f, 1e-6);
  // Spot: 1366 cd -> 2 W/sr, cones kept, pointing down (-Z of its node rotated -90 deg about X).
  EXPECT_EQ(s.lights[1].type, Light::Type::Spot);
  EXPECT_NEAR(s.lights[1].intensity, 2.0f, 1e-6);
  EXPECT_NEAR(s.lights[1].cone_angle, 0.4f, 1e-6);
  EXPECT_NEAR(s.lights[1].cone_angle * (1 - s.lights[1].softness), 0.2f, 1e-6);
  EXPECT_NEAR(s.lights[1].direction.y, -1.0f, 1e-5);
  // 6830 lux -> 10 W/m^2.
  EXPECT_EQ(s.lights[2].type, Light::Type::Directional);
  EXPECT_NEAR(s.lights[2].intensity, 10.0f, 1e-5);
  EXPECT_NEAR(s.lights[2].direction.z, -1.0f, 1e-6);
}

TEST(Gltf, BaseColourTextureIsDecodedFromSrgb) {
  test::TempDir dir;
  // A 2x1 PNG: left texel sRGB 188 (linear ~0.5), right texel 255.
  {
    auto out = OIIO::ImageOutput::create((dir / "tex.png").string());
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::UINT8);
    const uint8_t px[6] = {188, 188, 188, 255, 255, 255};
    ASSERT_TRUE(out->open((dir / "tex.png").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px));
    out->close();
  }
  std::string text = gltf_text();
  const std::string mat = R"("materials": [ { "pbrMetallicRoughness": { "baseColorFactor": [0.2, 0.4, 0.6, 1], "metallicFactor": 0.25, "roughnessFactor": 0.5 } } ],)";
  auto at = text.find(mat);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, mat.size(), R"("materials": [ { "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } } ],
    "textures": [ { "source": 0 } ], "images": [ { "uri": "tex.png" } ],)");
  Scene s = load_scene(dir.write("t.gltf", text));
  const Material& m = s.materials[s.triangles[0].material];
  ASSERT_GE(m.base_color_texture, 0);
  const Texture& t = s.textures[m.base_color_texture];
  ASSERT_EQ(t.width, 2);
  EXPECT_NEAR(t.texels[0].x, srgb_to_linear(188 / 255.0f), 1e-5);
  EXPECT_NEAR(t.texels[1].y, 1.0f, 1e-6);
  EXPECT_NEAR(m.metallic, 1.0f, 1e-6);  // glTF defaults
  // Bilinear in the middle of a texel returns it.
  EXPECT_NEAR(t.sample({0.25f, 0.5f}).x, t.texels[0].x, 1e-5);
}

// A texel or a texture coordinate that is NaN (or a negative texel) is an error naming the
// file, not a NaN frame later.
TEST(Gltf, NonFiniteTexelsAndTextureCoordinatesAreErrors) {
  test::TempDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (float bad : {nan, -0.5f}) {
    auto out = OIIO::ImageOutput::create((dir / "tex.exr").string());
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::FLOAT);
    const float px[6] = {0.5f, 0.5f, 0.5f, 0.25f, bad, 0.25f};
    ASSERT_TRUE(out->open((dir / "tex.exr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px));
    out->close();
    // (glTF images are 8-bit PNG or JPEG here; float textures come from JSON and MTL files.)
    try {
      load_scene(dir.write("t.json", R"({ "camera": { "position": [0, 1, 3], "target": [0, 0, 0], "fov": 40 },
        "film": { "width": 8, "height": 8 }, "materials": { "t": { "baseColorTexture": "tex.exr" } },
        "geometry": [ { "shape": "quad", "material": "t", "corners": [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]] } ],
        "lights": [ { "type": "point", "position": [0, 1, 0], "intensity": 1 } ] })"));
      ADD_FAILURE() << "texel " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("tex.exr: texture has a negative or non-finite texel at (1, 0)"), std::string::npos)
          << e.what();
    }
  }
  // The triangle with TEXCOORD_0, one of them NaN.
  std::string text = gltf_text();
  std::vector<uint8_t> buf(68, 0);
  const float pos[9] = {-1, 0, -1, 1, 0, -1, 0, 0, 1}, uv[6] = {0, 0, 1, 0, nan, 1};
  const uint16_t idx[3] = {0, 2, 1};
  std::memcpy(buf.data(), pos, 36);
  std::memcpy(buf.data() + 36, idx, 6);
  std::memcpy(buf.data() + 44, uv, 24);
  const size_t from = text.find(R"("buffers")"), to = text.find(R"(  "accessors")");
  text.replace(from, to - from, R"("buffers": [ { "byteLength": 68, "uri": "data:application/octet-stream;base64,)" + base64(buf) +
                             R"(" } ],
  "bufferViews": [ { "buffer": 0, "byteOffset": 0, "byteLength": 36 }, { "buffer": 0, "byteOffset": 36, "byteLength": 6 },
                   { "buffer": 0, "byteOffset": 44, "byteLength": 24 } ],
)");
  const std::string acc = R"({ "bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR" })";
  text.replace(text.find(acc), acc.size(), acc + R"(,
    { "bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2" })");
  const std::string attr = R"("attributes": { "POSITION": 0 })";
  text.replace(text.find(attr), attr.size(), R"("attributes": { "POSITION": 0, "TEXCOORD_0": 2 })");
  try {
    load_scene(dir.write("uv.gltf", text));
    ADD_FAILURE() << "a NaN texture coordinate accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("non-finite texture coordinate"), std::string::npos) << e.what();
  }
  // The same with the NaN replaced loads.
  const float ok_uv = 0.5f;
  std::memcpy(buf.data() + 44 + 16, &ok_uv, 4);
  const size_t u = text.find("base64,") + 7;
  text.replace(u, text.find('"', u) - u, base64(buf));
  EXPECT_EQ(load_scene(dir.write("uv2.gltf", text)).triangles.size(), 1u);
}

// A glTF written by a test: binary chunks in one base64 data-URI buffer (a bufferView each),
// accessors as JSON fields, and the file's other members given as text.
class GltfDoc {
 public:
  int view(const void* data, size_t n) {
    while (buf_.size() % 4) buf_.push_back(0);
    views_.push_back(R"({ "buffer": 0, "byteOffset": )" + std::to_string(buf_.size()) + R"(, "byteLength": )" +
                     std::to_string(n) + " }");
    const auto* p = static_cast<const uint8_t*>(data);
    buf_.insert(buf_.end(), p, p + n);
    return static_cast<int>(views_.size()) - 1;
  }
  // `fields`: the accessor's members without braces.
  int accessor(const std::string& fields) {
    accessors_.push_back("{ " + fields + " }");
    return static_cast<int>(accessors_.size()) - 1;
  }
  int floats(const std::vector<float>& v, const std::string& type, size_t count) {
    const int bv = view(v.data(), v.size() * 4);
    return accessor(R"("bufferView": )" + std::to_string(bv) + R"(, "componentType": 5126, "count": )" +
                    std::to_string(count) + R"(, "type": ")" + type + R"(")");
  }
  int u16(const std::vector<uint16_t>& v) {
    const int bv = view(v.data(), v.size() * 2);
    return accessor(R"("bufferView": )" + std::to_string(bv) + R"(, "componentType": 5123, "count": )" +
                    std::to_string(v.size()) + R"(, "type": "SCALAR")");
  }
  std::string text(const std::string& rest) const {
    auto join = [](const std::vector<std::string>& v) {
      std::string out;
      for (const auto& e : v) out += (out.empty() ? "" : ", ") + e;
      return out;
    };
    return R"({ "asset": { "version": "2.0" }, )" + rest + R"(,
  "buffers": [ { "byteLength": )" + std::to_string(buf_.size()) + R"(, "uri": "data:application/octet-stream;base64,)" +
           base64(buf_) + R"(" } ],
  "bufferViews": [ )" + join(views_) + R"( ],
  "accessors": [ )" + join(accessors_) + " ] }";
  }

 private:
  std::vector<uint8_t> buf_;
  std::vector<std::string> views_, accessors_;
};

// A 2x2 quad in the XZ plane facing +Y (its winding and, with `normals`, its NORMALs):
// accessors 0 POSITION, 1 indices, 2 NORMAL.
GltfDoc quad_doc(bool normals = true) {
  GltfDoc d;
  d.floats({-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1}, "VEC3", 4);
  d.u16({0, 3, 2, 0, 2, 1});
  if (normals) d.floats({0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0}, "VEC3", 4);
  return d;
}

const char* kQuadMesh = R"("meshes": [ { "primitives": [ { "attributes": { "POSITION": 0, "NORMAL": 2 }, "indices": 1 } ] } ])";
const char* kCamera = R"("cameras": [ { "type": "perspective", "perspective": { "yfov": 0.8, "znear": 0.1 } } ])";

// The message loading `text` (written as `name`) fails with; "" when it loads.
std::string load_error(const test::TempDir& dir, const std::string& name, const std::string& text) {
  try {
    load_scene(dir.write(name, text));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR(message, part) EXPECT_NE((message).find(part), std::string::npos) << (message)

// Accessor and buffer view ranges are checked without overflow (a count of 2^62 once wrapped
// the check and crashed), and indices out of range name their key, not vector::at.
TEST(Gltf, AccessorRangesAndIndicesAreCheckedAndNamed) {
  test::TempDir dir;
  const std::string mesh = R"("nodes": [ { "mesh": 0 } ], "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0 } } ] } ])";
  auto with_position = [&](const std::string& fields) {
    GltfDoc d = quad_doc();
    d.accessor(fields);  // accessor 3
    std::string m = mesh;
    m.replace(m.find(R"("POSITION": 0)"), 13, R"("POSITION": 3)");
    return d.text(m);
  };
  std::string e = load_error(dir, "a.gltf", with_position(R"("bufferView": 0, "componentType": 5126, "count": 4611686018427387904, "type": "VEC3")"));
  EXPECT_ERROR(e, "a.gltf: accessors[3].count: 4611686018427387904 elements from byteOffset 0 read past the end of bufferViews[0] (48 bytes)");
  e = load_error(dir, "b.gltf", with_position(R"("bufferView": 0, "byteOffset": 4, "componentType": 5126, "count": 4, "type": "VEC3")"));
  EXPECT_ERROR(e, "b.gltf: accessors[3].count: 4 elements from byteOffset 4 read past the end of bufferViews[0]");
  e = load_error(dir, "c.gltf", with_position(R"("bufferView": 99, "componentType": 5126, "count": 4, "type": "VEC3")"));
  EXPECT_ERROR(e, "c.gltf: accessors[3].bufferView: bufferView index 99 out of range (the file has 3)");
  std::string text = quad_doc().text(mesh);
  text.replace(text.find(R"("POSITION": 0)"), 13, R"("POSITION": 99)");
  e = load_error(dir, "d.gltf", text);
  EXPECT_ERROR(e, "d.gltf: meshes[0].primitives[0].attributes.POSITION: accessor index 99 out of range (the file has 3)");
  text = quad_doc().text(mesh);
  text.replace(text.find(R"({ "buffer": 0)"), 13, R"({ "buffer": 3)");
  e = load_error(dir, "e.gltf", text);
  EXPECT_ERROR(e, "e.gltf: bufferViews[0].buffer: buffer index 3 out of range (the file has 1)");
  text = quad_doc().text(mesh);
  text.replace(text.find(R"("byteLength": 48 })"), 18, R"("byteLength": 4800 })");
  e = load_error(dir, "f.gltf", text);
  EXPECT_ERROR(e, "f.gltf: bufferViews[0].byteLength: byteOffset + byteLength is past the end of buffers[0]");
}

// glTF nodes form a strict tree. A node shared by two parents, 40 levels deep, was visited 2^40
// times (out of memory); it is an error naming the node. Cycles are still found.
TEST(Gltf, NodeWithTwoParentsIsAnErrorAndCyclesAreFound) {
  test::TempDir dir;
  std::string nodes;
  for (int level = 0; level < 40; ++level) {
    const std::string kids = level < 39 ? R"(, "children": [)" + std::to_string(2 * level + 2) + ", " +
                                              std::to_string(2 * level + 3) + "]"
                                        : "";
    nodes += std::string(level ? ", " : "") + R"({ "mesh": 0)" + kids + " }, { \"mesh\": 0" + kids + " }";
  }
  std::string e = load_error(dir, "dag.gltf", quad_doc().text(R"("nodes": [ )" + nodes + " ], " + kQuadMesh));
  EXPECT_ERROR(e, "dag.gltf: nodes[2]: is a child of both nodes[0] and nodes[1] (glTF nodes form a tree");
  e = load_error(dir, "cycle.gltf", quad_doc().text(std::string(R"("nodes": [ { "mesh": 0 }, { "children": [2] }, { "children": [1] } ], )") + kQuadMesh));
  EXPECT_ERROR(e, "cycle.gltf: nodes[1]: node hierarchy has a cycle");
  e = load_error(dir, "twice.gltf", quad_doc().text(std::string(R"("nodes": [ { "children": [1, 1] }, { "mesh": 0 } ], )") + kQuadMesh));
  EXPECT_ERROR(e, "twice.gltf: nodes[0].children: lists nodes[1] twice");
  e = load_error(dir, "root.gltf", quad_doc().text(std::string(R"("scenes": [ { "nodes": [0, 1] } ], "nodes": [ { "children": [1] }, { "mesh": 0 } ], )") + kQuadMesh));
  EXPECT_ERROR(e, "root.gltf: scenes[0].nodes: nodes[1] is a child of nodes[0], not a root node");
}

// Without "scenes", the roots are the nodes nobody has as a child: a child is drawn once, not
// once for itself and once more under its parent.
TEST(Gltf, WithoutScenesTheRootsAreTheNodesWithNoParent) {
  test::TempDir dir;
  Scene s = load_scene(dir.write("a.gltf", quad_doc().text(std::string(R"("nodes": [ { "mesh": 0, "children": [1] },
    { "mesh": 0, "translation": [0, 1, 0], "children": [2] }, { "mesh": 0, "translation": [0, 1, 0] } ], )") +
                                                               kQuadMesh + ", " + kCamera)));
  EXPECT_EQ(s.triangles.size(), 6u);  // three quads
  EXPECT_NEAR(s.bounds_max.y, 2.0f, 1e-6);
}

// A mirrored node (determinant < 0) keeps its NORMALs outward, the way its flipped winding
// faces: the normal matrix is the inverse transpose's direction, not the cofactor matrix (det
// times it), which turned them inward. The same for a JSON scene's transform.
TEST(Gltf, MirroredNodesKeepOutwardNormals) {
  test::TempDir dir;
  auto check = [](const Scene& s, size_t triangles) {
    ASSERT_EQ(s.triangles.size(), triangles);
    for (const Triangle& t : s.triangles) {
      const Vec3 a = s.positions[t.v[0]], b = s.positions[t.v[1]], c = s.positions[t.v[2]];
      const Vec3 winding = normalize(cross(b - a, c - a));
      for (uint32_t v : t.v) {
        EXPECT_NEAR(s.normals[v].y, 1.0f, 1e-6) << "vertex " << v;  // as the unmirrored quad's
        EXPECT_GT(dot(s.normals[v], winding), 0.999f) << "vertex " << v;
      }
    }
  };
  // The quad as it is, mirrored in X, mirrored in X and Z under a rotation (det > 0 again), and
  // mirrored by a matrix.
  Scene s = load_scene(dir.write("m.gltf", quad_doc().text(std::string(R"("nodes": [ { "mesh": 0 },
    { "mesh": 0, "translation": [3, 0, 0], "scale": [-1, 1, 1] },
    { "mesh": 0, "translation": [6, 0, 0], "rotation": [0, 0.38268343, 0, 0.92387953], "scale": [-1, 1, -2] },
    { "mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -0.5, 0, 0, 0, 9, 1] } ], )") + kQuadMesh + ", " + kCamera)));
  check(s, 8);
  dir.write("q.gltf", quad_doc().text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kQuadMesh));
  Scene j = load_scene(dir.write("s.json", R"({ "camera": { "position": [0, 3, 3], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 8, "height": 8 },
    "geometry": [ { "file": "q.gltf" }, { "file": "q.gltf", "transform": { "translate": [3, 0, 0], "scale": [-1, 1, 1] } } ] })"));
  check(j, 4);
}

// A required extension relight does not implement is an error; one only used is a warning.
TEST(Gltf, RequiredExtensionsRelightDoesNotImplementAreErrors) {
  test::TempDir dir;
  const std::string body = std::string(R"("nodes": [ { "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] } ], )") +
                           kQuadMesh + ", " + kCamera;
  for (const char* ext : {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_texture_basisu"}) {
    const std::string e = load_error(dir, "r.gltf", quad_doc().text(R"("extensionsUsed": [")" + std::string(ext) +
                                                                     R"("], "extensionsRequired": [")" + ext + R"("], )" + body));
    EXPECT_ERROR(e, std::string("r.gltf: extensionsRequired: extension ") + ext + " is required but not implemented by relight");
  }
  testing::internal::CaptureStderr();
  Scene s = load_scene(dir.write("u.gltf", quad_doc().text(R"("extensionsUsed": ["EXT_meshopt_compression", "KHR_lights_punctual", "KHR_mesh_quantization"],
    "extensionsRequired": ["KHR_lights_punctual", "KHR_mesh_quantization"], )" + body)));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "warning: " + (dir / "u.gltf").string() +
                     ": extensions ignored (not implemented by relight): EXT_meshopt_compression\n");
  EXPECT_EQ(s.triangles.size(), 2u);
}

// Sparse accessors are applied: their indices' elements are replaced by their values.
TEST(Gltf, SparseAccessorsAreApplied) {
  test::TempDir dir;
  auto doc = [](const std::vector<uint16_t>& which) {
    GltfDoc d = quad_doc();
    const float lift[6] = {1, 2, -1, -1, 3, 1};  // vertices 1 and 3 raised
    const int iv = d.view(which.data(), which.size() * 2), vv = d.view(lift, 24);
    d.accessor(R"("bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
      "sparse": { "count": 2, "indices": { "bufferView": )" + std::to_string(iv) +
               R"(, "componentType": 5123 }, "values": { "bufferView": )" + std::to_string(vv) + " } }");
    return d.text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kCamera +
                  R"(, "meshes": [ { "primitives": [ { "attributes": { "POSITION": 3 }, "indices": 1 } ] } ])");
  };
  Scene s = load_scene(dir.write("a.gltf", doc({1, 3})));
  ASSERT_EQ(s.positions.size(), 6u);  // flat-shaded: three vertices per triangle
  float lo = 1e9f, hi = -1e9f;
  for (const Vec3& p : s.positions) lo = std::min(lo, p.y), hi = std::max(hi, p.y);
  EXPECT_EQ(lo, 0.0f);
  EXPECT_EQ(hi, 3.0f);
  EXPECT_NEAR(s.bounds_max.y, 3.0f, 1e-6);
  for (const Vec3& p : s.positions) {
    if (p.x == 1 && p.z == -1) {
      EXPECT_EQ(p.y, 2.0f);  // vertex 1
    } else if (p.x == -1 && p.z == 1) {
      EXPECT_EQ(p.y, 3.0f);  // vertex 3
    } else {
      EXPECT_EQ(p.y, 0.0f);  // vertices 0 and 2, not replaced
    }
  }
  EXPECT_ERROR(load_error(dir, "b.gltf", doc({3, 1})),
               "b.gltf: accessors[3].sparse.indices: must be strictly increasing and less than accessors[3].count");
  EXPECT_ERROR(load_error(dir, "c.gltf", doc({1, 4})), "c.gltf: accessors[3].sparse.indices: must be strictly increasing");
}

// The extension is matched without regard to case: a .GLB is binary, not parsed as JSON.
TEST(Gltf, UpperCaseGlbIsReadAsBinary) {
  test::TempDir dir;
  std::string json = quad_doc().text(std::string(R"("nodes": [ { "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] } ], )") +
                                     kQuadMesh + ", " + kCamera);
  while (json.size() % 4) json += ' ';
  auto u32 = [](std::string& out, uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  std::string glb = "glTF";
  u32(glb, 2);
  u32(glb, static_cast<uint32_t>(12 + 8 + json.size()));
  u32(glb, static_cast<uint32_t>(json.size()));
  glb += "JSON" + json;
  {
    std::ofstream out(dir / "a.GLB", std::ios::binary);
    out << glb;
  }
  EXPECT_EQ(load_scene(dir / "a.GLB").triangles.size(), 2u);
}

// A missing image is one error line naming images[i].uri and the path looked for; tinygltf's
// own lines about it are not printed.
TEST(Gltf, MissingImageIsOneErrorNamingItsUri) {
  test::TempDir dir;
  GltfDoc d = quad_doc();
  d.floats({0, 0, 1, 0, 1, 1, 0, 1}, "VEC2", 4);
  const std::string text = d.text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kCamera + R"(,
    "materials": [ { "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } } ],
    "textures": [ { "source": 0 } ], "images": [ { "uri": "nope/missing.png" } ],
    "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0, "TEXCOORD_0": 3 }, "indices": 1, "material": 0 } ] } ])");
  testing::internal::CaptureStderr();
  const std::string e = load_error(dir, "t.gltf", text);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(e, (dir / "t.gltf").string() + ": images[0].uri: image file not found: " + (dir / "nope/missing.png").string());
}

// Texture coordinates: a texture's texCoord set is read (and its absence is an error), a
// TEXCOORD that is not VEC2 is an error, and KHR_texture_transform is said, not applied.
TEST(Gltf, TextureCoordinateSetsAndFormatsAreChecked) {
  test::TempDir dir;
  {
    auto out = OIIO::ImageOutput::create((dir / "tex.png").string());
    OIIO::ImageSpec spec(2, 1, 3, OIIO::TypeDesc::UINT8);
    const uint8_t px[6] = {0, 0, 0, 255, 255, 255};
    ASSERT_TRUE(out->open((dir / "tex.png").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px));
    out->close();
  }
  auto doc = [&](const std::string& texinfo, const std::string& attributes, bool vec3_uv = false) {
    GltfDoc d = quad_doc();
    d.floats({0.1f, 0, 0.1f, 0, 0.1f, 0, 0.1f, 0}, "VEC2", 4);  // 3: TEXCOORD_0
    if (vec3_uv)
      d.floats({0.9f, 0, 0, 0.9f, 0, 0, 0.9f, 0, 0, 0.9f, 0, 0}, "VEC3", 4);  // 4
    else
      d.floats({0.9f, 0, 0.9f, 0, 0.9f, 0, 0.9f, 0}, "VEC2", 4);  // 4: TEXCOORD_1
    return d.text(std::string(R"("nodes": [ { "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] } ], )") + kCamera + R"(,
      "materials": [ { "pbrMetallicRoughness": { "baseColorTexture": { "index": 0)" + texinfo + R"( } } } ],
      "textures": [ { "source": 0 } ], "images": [ { "uri": "tex.png" } ],
      "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0)" + attributes + R"( }, "indices": 1, "material": 0 } ] } ])");
  };
  Scene s = load_scene(dir.write("a.gltf", doc(R"(, "texCoord": 1)", R"(, "TEXCOORD_0": 3, "TEXCOORD_1": 4)")));
  ASSERT_FALSE(s.uvs.empty());
  for (const Vec2& uv : s.uvs) EXPECT_NEAR(uv.x, 0.9f, 1e-6);  // TEXCOORD_1's
  EXPECT_ERROR(load_error(dir, "b.gltf", doc(R"(, "texCoord": 1)", R"(, "TEXCOORD_0": 3)")),
               "b.gltf: materials[0].pbrMetallicRoughness.baseColorTexture.texCoord: the texture reads TEXCOORD_1, "
               "which meshes[0].primitives[0] does not have");
  EXPECT_ERROR(load_error(dir, "c.gltf", doc("", R"(, "TEXCOORD_0": 4)", true)),
               "c.gltf: meshes[0].primitives[0].attributes.TEXCOORD_0: must be VEC2 of FLOAT (or of BYTE or SHORT, "
               "KHR_mesh_quantization); accessors[4] is VEC3 of FLOAT");
  // A textured material on a primitive without TEXCOORD_0: said in one warning.
  testing::internal::CaptureStderr();
  load_scene(dir.write("d.gltf", doc("", "")));
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_ERROR(err, "d.gltf: 1 primitive with a textured material but no TEXCOORD_0: its textures are read at uv (0, 0)");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  // KHR_texture_transform's texCoord replaces the reference's.
  Scene e = load_scene(dir.write("e.gltf", doc(R"(, "extensions": { "KHR_texture_transform": { "texCoord": 1 } })",
                                               R"(, "TEXCOORD_0": 3, "TEXCOORD_1": 4)")));
  for (const Vec2& uv : e.uvs) EXPECT_NEAR(uv.x, 0.9f, 1e-6);
}

// A PNG of w x 1 texels (RGB, 8 bits) in `dir`.
void write_png(const test::TempDir& dir, const std::string& name, int w, const std::vector<uint8_t>& rgb) {
  auto out = OIIO::ImageOutput::create((dir / name).string());
  OIIO::ImageSpec spec(w, 1, 3, OIIO::TypeDesc::UINT8);
  ASSERT_TRUE(out->open((dir / name).string(), spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, rgb.data()));
  out->close();
}

// A quad with TEXCOORD_0 and one material of `pbr` (the pbrMetallicRoughness object's members),
// its textures 0 = base.png, 1 = mr.png (`textures`: their JSON, with `samplers` if any).
std::string textured_quad(const std::string& pbr,
                          const std::string& textures = R"("textures": [ { "source": 0 }, { "source": 1 } ])") {
  GltfDoc d = quad_doc();
  d.floats({0, 0, 1, 0, 1, 1, 0, 1}, "VEC2", 4);  // 3: TEXCOORD_0
  return d.text(std::string(R"("nodes": [ { "mesh": 0 }, { "camera": 0, "translation": [0, 0, 5] } ], )") + kCamera + R"(,
    "materials": [ { "pbrMetallicRoughness": { )" + pbr + R"( } } ],
    )" + textures + R"(, "images": [ { "uri": "base.png" }, { "uri": "mr.png" } ],
    "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0, "TEXCOORD_0": 3 }, "indices": 1, "material": 0 } ] } ])");
}

// KHR_texture_transform is applied as the extension defines it, uv' = T(offset) R(rotation)
// S(scale) uv, on the base colour and the metallicRoughness textures alike.
TEST(Gltf, TextureTransformsAreApplied) {
  test::TempDir dir;
  write_png(dir, "base.png", 4, {0, 0, 0, 85, 85, 85, 170, 170, 170, 255, 255, 255});
  write_png(dir, "mr.png", 4, {0, 255, 0, 0, 170, 85, 0, 85, 170, 0, 0, 255});
  const std::string xf = R"(, "extensions": { "KHR_texture_transform": { "offset": [0.25, -0.5], "rotation": 0.6, "scale": [2, 3] } })";
  Scene s = load_scene(dir.write("a.gltf", textured_quad(R"("baseColorTexture": { "index": 0)" + xf + R"( },
    "metallicRoughnessTexture": { "index": 1)" + xf + " }")));
  const uint32_t mi = s.triangles[0].material;
  const Material& m = s.materials[mi];
  ASSERT_GE(m.base_color_texture, 0);
  ASSERT_GE(m.metallic_roughness_texture, 0);
  // The extension's matrices, multiplied out here independently of the loader.
  const double c = std::cos(0.6), sn = std::sin(0.6);
  const double T[3][3] = {{1, 0, 0.25}, {0, 1, -0.5}, {0, 0, 1}}, R[3][3] = {{c, sn, 0}, {-sn, c, 0}, {0, 0, 1}},
               S[3][3] = {{2, 0, 0}, {0, 3, 0}, {0, 0, 1}};
  auto mul = [](const double A[3][3], const double B[3][3], double out[3][3]) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        out[i][j] = 0;
        for (int k = 0; k < 3; ++k) out[i][j] += A[i][k] * B[k][j];
      }
  };
  double TR[3][3], M[3][3];
  mul(T, R, TR);
  mul(TR, S, M);
  for (const Vec2 uv : {Vec2{0.1f, 0.2f}, Vec2{0.7f, 0.35f}, Vec2{0.45f, 0.9f}}) {
    const Vec2 want{float(M[0][0] * uv.x + M[0][1] * uv.y + M[0][2]), float(M[1][0] * uv.x + M[1][1] * uv.y + M[1][2])};
    for (const UvTransform& t : {m.base_color_uv, m.metallic_roughness_uv}) {
      EXPECT_NEAR(t.apply(uv).x, want.x, 1e-5);
      EXPECT_NEAR(t.apply(uv).y, want.y, 1e-5);
    }
    const Vec3 tex = s.textures[m.base_color_texture].sample(want);
    EXPECT_NEAR(base_color(s, mi, uv).x, tex.x, 1e-5);
    EXPECT_NE(base_color(s, mi, uv).x, s.textures[m.base_color_texture].sample(uv).x);
  }
  // The extension's own JSON example (offset [0, 1], rotation pi/2, scale 0.5: the texture's
  // lower-left quadrant, glTF's v pointing down the image) maps the unit square's corners onto
  // that quadrant's: (0, 0) -> (0, 1), (1, 0) -> (0, 0.5), (0, 1) -> (0.5, 1), (1, 1) -> (0.5, 0.5).
  Scene q = load_scene(dir.write("q.gltf", textured_quad(R"("baseColorTexture": { "index": 0, "extensions": {
    "KHR_texture_transform": { "offset": [0, 1], "rotation": 1.57079632679, "scale": [0.5, 0.5] } } })")));
  const UvTransform& qt = q.materials[q.triangles[0].material].base_color_uv;
  const float corners[4][4] = {{0, 0, 0, 1}, {1, 0, 0, 0.5f}, {0, 1, 0.5f, 1}, {1, 1, 0.5f, 0.5f}};
  for (const auto& c4 : corners) {
    EXPECT_NEAR(qt.apply({c4[0], c4[1]}).x, c4[2], 1e-6) << c4[0] << ", " << c4[1];
    EXPECT_NEAR(qt.apply({c4[0], c4[1]}).y, c4[3], 1e-6) << c4[0] << ", " << c4[1];
  }
  // Different sets for a material's two textures: an error naming the second.
  const std::string e = load_error(dir, "b.gltf", textured_quad(R"("baseColorTexture": { "index": 0 },
    "metallicRoughnessTexture": { "index": 1, "texCoord": 1 })"));
  EXPECT_ERROR(e, "b.gltf: materials[0].pbrMetallicRoughness.metallicRoughnessTexture.texCoord: reads TEXCOORD_1 where "
                  "the material's other texture reads TEXCOORD_0 (relight reads one set a material)");
  // A sampler's wrap modes: repeat (the default), clamp to the edge, mirrored repeat; another
  // value is an error naming the sampler.
  Scene w = load_scene(dir.write("w.gltf", textured_quad(R"("baseColorTexture": { "index": 0 })",
                                                         R"("samplers": [ { "wrapS": 33071, "wrapT": 33648 } ],
    "textures": [ { "source": 0, "sampler": 0 }, { "source": 1 } ])")));
  const Texture& wt = w.textures[w.materials[w.triangles[0].material].base_color_texture];
  EXPECT_EQ(wt.wrap_s, Texture::Wrap::Clamp);
  EXPECT_EQ(wt.wrap_t, Texture::Wrap::Mirror);
  EXPECT_ERROR(load_error(dir, "x.gltf", textured_quad(R"("baseColorTexture": { "index": 0 })",
                                                      R"("samplers": [ { "wrapS": 1234 } ],
    "textures": [ { "source": 0, "sampler": 0 }, { "source": 1 } ])")),
               "x.gltf: samplers[0].wrapS: 1234 is not a wrap mode");
  // ... also where the extension's texCoord gives the set: the error names that key.
  EXPECT_ERROR(load_error(dir, "d.gltf", textured_quad(R"("baseColorTexture": { "index": 0 },
    "metallicRoughnessTexture": { "index": 1, "extensions": { "KHR_texture_transform": { "texCoord": 2 } } })")),
               "d.gltf: materials[0].pbrMetallicRoughness.metallicRoughnessTexture.extensions.KHR_texture_transform."
               "texCoord: reads TEXCOORD_2 where the material's other texture reads TEXCOORD_0");
  const std::string bad = load_error(dir, "c.gltf", textured_quad(R"("baseColorTexture": { "index": 0,
    "extensions": { "KHR_texture_transform": { "scale": [2] } } })"));
  EXPECT_ERROR(bad, "c.gltf: materials[0].pbrMetallicRoughness.baseColorTexture.extensions.KHR_texture_transform.scale: "
                    "must be an array of 2 numbers");
}

// metallicRoughnessTexture: its linear G multiplies roughnessFactor and B metallicFactor, in
// every BRDF made from the material (view and gather samples, the reference).
TEST(Gltf, MetallicRoughnessTexturesScaleTheFactors) {
  test::TempDir dir;
  write_png(dir, "base.png", 2, {255, 128, 0, 255, 128, 0});
  // Texel 0: rough dielectric (G 255, B 0); texel 1: smoother metal (G 64, B 255).
  write_png(dir, "mr.png", 2, {0, 255, 0, 0, 64, 255});
  Scene s = load_scene(dir.write("a.gltf", textured_quad(R"("baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.8,
    "roughnessFactor": 0.9, "metallicRoughnessTexture": { "index": 1 })")));
  const uint32_t mi = s.triangles[0].material;
  const Brdf rough = make_brdf(s, mi, {0.25f, 0.5f}), smooth = make_brdf(s, mi, {0.75f, 0.5f});
  EXPECT_NEAR(rough.alpha, 0.9f * 0.9f, 1e-5);
  EXPECT_NEAR(rough.f0.x, 0.04f, 1e-6);  // metallic 0.8 x 0
  EXPECT_NEAR(rough.diffuse.x, 1.0f, 1e-6);
  const float r = 0.9f * 64 / 255.0f;  // linear texels: not sRGB-decoded
  EXPECT_NEAR(smooth.alpha, std::max(kMinAlpha, r * r), 1e-5);
  EXPECT_NEAR(smooth.f0.x, 0.04f + (1 - 0.04f) * 0.8f, 1e-5);  // metallic 0.8 x 1
  EXPECT_NEAR(smooth.diffuse.x, 0.2f, 1e-5);
  // Without the texture: the factors alone, and no warning about it.
  testing::internal::CaptureStderr();
  Scene f = load_scene(dir.write("b.gltf", textured_quad(R"("metallicFactor": 0.8, "roughnessFactor": 0.9)")));
  EXPECT_EQ(testing::internal::GetCapturedStderr().find("metallicRoughness"), std::string::npos);
  EXPECT_NEAR(make_brdf(f, f.triangles[0].material, {0.75f, 0.5f}).alpha, 0.81f, 1e-5);
}

// Attribute and index accessors of a format glTF does not allow are errors naming the
// attribute; KHR_mesh_quantization's integer positions and normals load.
TEST(Gltf, AttributeFormatsAreChecked) {
  test::TempDir dir;
  auto with = [&](const std::string& name, const std::string& fields, const std::string& attributes, const std::string& indices = "1") {
    GltfDoc d = quad_doc();
    const int16_t q[16] = {-32767, 0, -32767, 0, 32767, 0, -32767, 0, 32767, 0, 32767, 0, -32767, 0, 32767, 0};
    d.view(q, sizeof q);  // bufferView 3: VEC3 SHORT positions, 8 bytes apart
    d.accessor(fields);   // accessor 3
    return load_error(dir, name, d.text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kCamera +
                                         R"(, "meshes": [ { "primitives": [ { "attributes": { )" + attributes +
                                         R"( }, "indices": )" + indices + " } ] } ]"));
  };
  const std::string at = "meshes[0].primitives[0].attributes.";
  std::string e = with("a.gltf", R"("bufferView": 0, "componentType": 5126, "count": 12, "type": "SCALAR")", R"("POSITION": 0)", "3");
  EXPECT_ERROR(e, "a.gltf: meshes[0].primitives[0].indices: must be SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or "
                  "UNSIGNED_INT; accessors[3] is SCALAR of FLOAT");
  e = with("b.gltf", R"("bufferView": 0, "componentType": 5125, "count": 4, "type": "VEC3")", R"("POSITION": 3)");
  EXPECT_ERROR(e, "b.gltf: " + at + "POSITION: must be VEC3 of FLOAT (or of BYTE or SHORT, KHR_mesh_quantization); "
                  "accessors[3] is VEC3 of UNSIGNED_INT");
  e = with("c.gltf", R"("bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC4")", R"("POSITION": 0, "NORMAL": 3)");
  EXPECT_ERROR(e, "c.gltf: " + at + "NORMAL: must be VEC3 of FLOAT (or of normalized BYTE or SHORT, KHR_mesh_quantization); "
                  "accessors[3] is VEC4 of FLOAT");
  e = with("d.gltf", R"("bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3")", R"("POSITION": 0, "NORMAL": 3)");
  EXPECT_ERROR(e, "d.gltf: " + at + "NORMAL: count 3 differs from POSITION's 4");
  e = with("e.gltf", R"("bufferView": 3, "byteStride": 8, "componentType": 5122, "normalized": true, "count": 4, "type": "VEC3")",
           R"("POSITION": 3, "NORMAL": 2)");
  EXPECT_EQ(e, "");
  e = with("f.gltf", R"("bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3")", R"("POSITION": 0)");
  EXPECT_EQ(e, "");
  std::string text = quad_doc().text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kCamera +
                                     R"(, "meshes": [ { "primitives": [ { "attributes": { "POSITION": 0 }, "indices": 1, "mode": 7 } ] } ])");
  EXPECT_ERROR(load_error(dir, "h.gltf", text), "h.gltf: meshes[0].primitives[0].mode: must be 0 to 6 (4: triangles), not 7");
}

// Lights and cameras: a 4-component colour and a camera with no view direction (zero scale)
// are errors; a spot with innerConeAngle == outerConeAngle (Blender's Spot Blend 0) is a hard
// edge, softness 0.
TEST(Gltf, LightColourCameraTransformAndSpotConesAreChecked) {
  test::TempDir dir;
  auto doc = [](const std::string& light, const std::string& camera_node) {
    return quad_doc().text(R"("nodes": [ { "mesh": 0 }, { "camera": 0)" + camera_node + R"( },
        { "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0, 2, 0] } ],
      "extensionsUsed": [ "KHR_lights_punctual" ],
      "extensions": { "KHR_lights_punctual": { "lights": [ )" + light + R"( ] } }, )" + kQuadMesh + ", " + kCamera);
  };
  const std::string cam = R"(, "translation": [0, 0, 5])";
  EXPECT_ERROR(load_error(dir, "a.gltf", doc(R"({ "type": "point", "intensity": 683, "color": [1, 0, 0, 1] })", cam)),
               "a.gltf: extensions.KHR_lights_punctual.lights[0].color: must have 3 components (RGB)");
  EXPECT_ERROR(load_error(dir, "b.gltf", doc(R"({ "type": "point", "intensity": 683 })", cam + R"(, "scale": [0, 0, 0])")),
               "b.gltf: nodes[1]: degenerate camera transform (zero scale or collapsed axes)");
  Scene s = load_scene(dir.write("c.gltf", doc(R"({ "type": "spot", "intensity": 683, "spot": { "innerConeAngle": 0.6, "outerConeAngle": 0.6 } })", cam)));
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_NEAR(s.lights[0].cone_angle, 0.6f, 1e-6);
  EXPECT_EQ(s.lights[0].softness, 0.0f);
  EXPECT_ERROR(load_error(dir, "d.gltf", doc(R"({ "type": "spot", "spot": { "innerConeAngle": 0.7, "outerConeAngle": 0.6 } })", cam)),
               "d.gltf: extensions.KHR_lights_punctual.lights[0].spot.innerConeAngle: must be in [0, outerConeAngle]");
}

// tinygltf's errors can echo a whole data URI: the passed-through text is capped.
TEST(Gltf, LongLoaderMessagesAreCapped) {
  test::TempDir dir;
  GltfDoc d = quad_doc();
  for (int i = 0; i < 20; ++i) d.floats(std::vector<float>(30, 1.0f), "SCALAR", 30);
  std::string text = d.text(std::string(R"("nodes": [ { "mesh": 0 } ], )") + kQuadMesh);
  const size_t at = text.find(R"("byteLength": )", text.find(R"("buffers")"));
  text.replace(at, text.find(',', at) - at, R"("byteLength": 10000000)");
  const std::string e = load_error(dir, "a.gltf", text);
  EXPECT_ERROR(e, "a.gltf: cannot load glTF: ");
  EXPECT_LT(e.size(), (dir / "a.gltf").string().size() + 240) << e;
  EXPECT_EQ(e.substr(e.size() - 3), "...");
}

TEST(Gltf, AsGeometryOfAJsonScene) {
  test::TempDir dir;
  dir.write("a.gltf", gltf_text());
  Scene s = load_scene(dir.write("s.json", R"({ "camera": { "position": [0, 1, 3], "target": [0, 0, 0], "fov": 40 },
    "film": { "width": 8, "height": 8 },
    "geometry": [ { "file": "a.gltf", "transform": { "translate": [0, 1, 0], "scale": 2 } } ] })"));
  ASSERT_EQ(s.triangles.size(), 1u);
  EXPECT_NEAR(s.bounds_min.y, 1.0f, 1e-6);
  EXPECT_NEAR(s.total_area, 4.0 * 2.0, 1e-4);  // area 2 scaled by 2^2
  EXPECT_TRUE(s.lights.empty());                // only geometry is taken from a referenced glTF
}

}  // namespace
}  // namespace relight
