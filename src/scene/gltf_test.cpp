#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "core/color.h"

#include "core/error.h"
#include "scene/scene.h"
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
