// glTF 2.0 (.gltf / .glb) via tinygltf: node hierarchy, triangle meshes, metallic-roughness
// materials with base-colour textures, the first camera, KHR_lights_punctual.
// Units: KHR_lights_punctual gives point/spot intensity in candela (lm/sr) and directional in
// lux (lm/m^2); relight's lights are radiometric with a luminous efficacy of 683 lm/W:
// W/sr = cd / 683, W/m^2 = lux / 683.
#include <tiny_gltf.h>

#include <algorithm>
#include <cstdio>
#include <functional>

#include "core/color.h"
#include "core/error.h"
#include "scene/builder.h"

namespace relight::detail {

namespace {

constexpr float kLumensPerWatt = 683.0f;

Mat4 node_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    Mat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m.m[c][r] = static_cast<float>(n.matrix[c * 4 + r]);
    return m;
  }
  Mat4 t = Mat4::identity(), r = Mat4::identity(), s = Mat4::identity();
  if (n.translation.size() == 3)
    t = Mat4::translate(Vec3(float(n.translation[0]), float(n.translation[1]), float(n.translation[2])));
  if (n.rotation.size() == 4)
    r = Mat4::rotate_quat(float(n.rotation[0]), float(n.rotation[1]), float(n.rotation[2]),
                          float(n.rotation[3]));
  if (n.scale.size() == 3) s = Mat4::scale(Vec3(float(n.scale[0]), float(n.scale[1]), float(n.scale[2])));
  return t * r * s;
}

// Reads accessor element i, component c as float (normalized integers mapped to [0, 1]).
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, int index, const std::string& file,
                 const std::string& what)
      : acc_(model.accessors.at(index)) {
    if (acc_.bufferView < 0) fail(file, what, "sparse or bufferless accessors are not supported");
    const auto& view = model.bufferViews.at(acc_.bufferView);
    const auto& buf = model.buffers.at(view.buffer);
    comps_ = tinygltf::GetNumComponentsInType(acc_.type);
    csize_ = tinygltf::GetComponentSizeInBytes(acc_.componentType);
    if (comps_ <= 0 || csize_ <= 0) fail(file, what, "unsupported accessor type");
    stride_ = acc_.ByteStride(view);
    if (stride_ <= 0) fail(file, what, "invalid byte stride");
    base_ = buf.data.data() + view.byteOffset + acc_.byteOffset;
    size_t need = acc_.count ? view.byteOffset + acc_.byteOffset + (acc_.count - 1) * stride_ +
                                   comps_ * csize_
                             : 0;
    if (need > buf.data.size()) fail(file, what, "accessor reads past the end of its buffer");
  }
  size_t count() const { return acc_.count; }
  int components() const { return comps_; }
  double get(size_t i, int c) const {
    const unsigned char* p = base_ + i * stride_ + c * csize_;
    switch (acc_.componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return acc_.normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v; std::memcpy(&v, p, 2); return acc_.normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v; std::memcpy(&v, p, 1); return acc_.normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v; std::memcpy(&v, p, 2); return acc_.normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      default: return 0;
    }
  }

 private:
  const tinygltf::Accessor& acc_;
  const unsigned char* base_ = nullptr;
  int comps_ = 0, csize_ = 0, stride_ = 0;
};

Texture texture_from_image(const tinygltf::Image& img, const std::string& file) {
  if (img.image.empty() || img.width <= 0 || img.height <= 0 || img.component <= 0)
    fail(file, "images." + img.name, "image could not be decoded");
  Texture t;
  t.source = file + ":" + (img.uri.empty() ? img.name : img.uri);
  t.width = img.width;
  t.height = img.height;
  t.texels.resize(static_cast<size_t>(img.width) * img.height);
  const int bits = img.bits, nc = img.component;
  for (size_t i = 0; i < t.texels.size(); ++i) {
    float c[3];
    for (int k = 0; k < 3; ++k) {
      int src = std::min(k, nc - 1);
      if (nc == 2 && k > 0) src = 0;  // grey + alpha
      float v;
      if (bits == 16) {
        uint16_t s;
        std::memcpy(&s, &img.image[(i * nc + src) * 2], 2);
        v = s / 65535.0f;
      } else {
        v = img.image[i * nc + src] / 255.0f;
      }
      c[k] = srgb_to_linear(v);  // glTF base colour textures are sRGB-encoded
    }
    t.texels[i] = Vec3(c[0], c[1], c[2]);
  }
  return t;
}

}  // namespace

void load_gltf(const std::string& path, SceneBuilder& builder, const GeometryOptions& options,
               bool full_scene) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) fail(path, "", "file not found");
  }
  bool binary = std::filesystem::path(path).extension() == ".glb";
  bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                   : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    for (auto& ch : err)
      if (ch == '\n') ch = ' ';
    fail(path, "", "cannot load glTF: " + (err.empty() ? std::string("malformed file") : err));
  }
  if (!warn.empty()) std::fprintf(stderr, "warning: %s: %s", path.c_str(), warn.c_str());

  // Materials and textures.
  std::vector<uint32_t> mat_index(model.materials.size() + 1);
  std::vector<int> tex_index(model.textures.size(), -2);
  // Material features relight does not model, counted by name and said in one warning (not
  // dropped silently: a DCC's glTF often has normal maps or emission).
  std::map<std::string, int> unsupported;
  for (size_t i = 0; i <= model.materials.size(); ++i) {
    std::string name = i < model.materials.size() ? model.materials[i].name : "default";
    if (options.override_material >= 0) {
      mat_index[i] = static_cast<uint32_t>(options.override_material);
      continue;
    }
    bool mapped = false;
    for (const auto& [from, to] : options.material_map)
      if (from == name) mat_index[i] = to, mapped = true;
    if (mapped) continue;
    Material m;
    m.name = name;
    // glTF's defaults: base colour 1, metallic 1, roughness 1.
    m.base_color = Vec3(1);
    m.metallic = 1;
    m.roughness = 1;
    if (i < model.materials.size()) {
      const auto& pbr = model.materials[i].pbrMetallicRoughness;
      std::string key = "materials[" + std::to_string(i) + "]";
      if (pbr.baseColorFactor.size() >= 3)
        m.base_color = Vec3(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]),
                            float(pbr.baseColorFactor[2]));
      m.metallic = static_cast<float>(pbr.metallicFactor);
      m.roughness = static_cast<float>(pbr.roughnessFactor);
      if (!is_finite(m.base_color) || !std::isfinite(m.metallic) || !std::isfinite(m.roughness))
        fail(path, key, "non-finite material factor");
      m.base_color = Vec3(clamp01(m.base_color.x), clamp01(m.base_color.y), clamp01(m.base_color.z));
      m.metallic = clamp01(m.metallic);
      m.roughness = clamp01(m.roughness);
      int ti = pbr.baseColorTexture.index;
      if (ti >= 0) {
        if (static_cast<size_t>(ti) >= model.textures.size())
          fail(path, key + ".baseColorTexture", "texture index out of range");
        if (tex_index[ti] == -2) {
          int src = model.textures[ti].source;
          if (src < 0 || static_cast<size_t>(src) >= model.images.size())
            fail(path, "textures[" + std::to_string(ti) + "].source", "image index out of range");
          tex_index[ti] = builder.add_texture(texture_from_image(model.images[src], path));
        }
        m.base_color_texture = tex_index[ti];
      }
      const auto& gm = model.materials[i];
      if (pbr.metallicRoughnessTexture.index >= 0) ++unsupported["metallicRoughnessTexture (the factors are used)"];
      if (gm.normalTexture.index >= 0) ++unsupported["normalTexture"];
      if (gm.occlusionTexture.index >= 0) ++unsupported["occlusionTexture"];
      const bool emits = gm.emissiveTexture.index >= 0 ||
                         std::any_of(gm.emissiveFactor.begin(), gm.emissiveFactor.end(), [](double e) { return e != 0; });
      if (emits) ++unsupported["emission (emissive surfaces are not lights)"];
      if (gm.alphaMode != "OPAQUE" && !gm.alphaMode.empty()) ++unsupported["alphaMode " + gm.alphaMode + " (opaque)"];
      for (const auto& [ext, value] : gm.extensions) ++unsupported[ext];
    }
    mat_index[i] = builder.add_material(m);
  }
  warn_unmodelled(path, unsupported);

  Scene& scene = builder.scene();
  bool have_camera = false;
  bool warned_range = false;
  std::function<void(int, const Mat4&, int)> visit = [&](int ni, const Mat4& parent, int depth) {
    if (ni < 0 || static_cast<size_t>(ni) >= model.nodes.size())
      fail(path, "nodes", "node index " + std::to_string(ni) + " out of range");
    if (depth > 256) fail(path, "nodes", "node hierarchy too deep (cycle?)");
    const auto& node = model.nodes[ni];
    const std::string key = "nodes[" + std::to_string(ni) + "]";
    Mat4 xf = parent * node_matrix(node);
    if (node.mesh >= 0) {
      if (static_cast<size_t>(node.mesh) >= model.meshes.size()) fail(path, key + ".mesh", "index out of range");
      const auto& mesh = model.meshes[node.mesh];
      for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const auto& prim = mesh.primitives[pi];
        std::string pkey = "meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(pi) + "]";
        int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            mode != TINYGLTF_MODE_TRIANGLE_FAN) {
          std::fprintf(stderr, "warning: %s: %s: points/lines primitive skipped\n", path.c_str(), pkey.c_str());
          continue;
        }
        auto pos_it = prim.attributes.find("POSITION");
        if (pos_it == prim.attributes.end()) fail(path, pkey, "primitive has no POSITION");
        MeshData md;
        AccessorReader pos(model, pos_it->second, path, pkey + ".POSITION");
        if (pos.components() != 3) fail(path, pkey + ".POSITION", "must be VEC3");
        for (size_t i = 0; i < pos.count(); ++i)
          md.positions.push_back(Vec3(float(pos.get(i, 0)), float(pos.get(i, 1)), float(pos.get(i, 2))));
        if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
          AccessorReader nr(model, it->second, path, pkey + ".NORMAL");
          if (nr.count() == pos.count() && nr.components() == 3)
            for (size_t i = 0; i < nr.count(); ++i)
              md.normals.push_back(Vec3(float(nr.get(i, 0)), float(nr.get(i, 1)), float(nr.get(i, 2))));
        }
        if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
          AccessorReader uv(model, it->second, path, pkey + ".TEXCOORD_0");
          if (uv.count() == pos.count() && uv.components() == 2)
            for (size_t i = 0; i < uv.count(); ++i)
              md.uvs.push_back({float(uv.get(i, 0)), float(uv.get(i, 1))});
        }
        std::vector<uint32_t> idx;
        if (prim.indices >= 0) {
          AccessorReader ir(model, prim.indices, path, pkey + ".indices");
          for (size_t i = 0; i < ir.count(); ++i) idx.push_back(static_cast<uint32_t>(ir.get(i, 0)));
        } else {
          for (size_t i = 0; i < pos.count(); ++i) idx.push_back(static_cast<uint32_t>(i));
        }
        if (mode == TINYGLTF_MODE_TRIANGLES) {
          md.indices = idx;
        } else {
          for (size_t i = 2; i < idx.size(); ++i) {
            if (mode == TINYGLTF_MODE_TRIANGLE_FAN)
              md.indices.insert(md.indices.end(), {idx[0], idx[i - 1], idx[i]});
            else if (i % 2 == 0)
              md.indices.insert(md.indices.end(), {idx[i - 2], idx[i - 1], idx[i]});
            else
              md.indices.insert(md.indices.end(), {idx[i - 1], idx[i - 2], idx[i]});
          }
        }
        int mi = prim.material;
        if (mi >= static_cast<int>(model.materials.size())) fail(path, pkey + ".material", "index out of range");
        md.material = mat_index[mi < 0 ? model.materials.size() : static_cast<size_t>(mi)];
        builder.add_mesh(md, options.to_world * xf, path + ": " + pkey);
      }
    }
    if (full_scene && node.camera >= 0 && !have_camera) {
      if (static_cast<size_t>(node.camera) >= model.cameras.size()) fail(path, key + ".camera", "index out of range");
      const auto& cam = model.cameras[node.camera];
      if (cam.type != "perspective") fail(path, "cameras[" + std::to_string(node.camera) + "]",
                                          "only perspective cameras are supported");
      float yfov = static_cast<float>(cam.perspective.yfov);
      if (!(yfov > 0 && yfov < kPi)) fail(path, "cameras[" + std::to_string(node.camera) + "].yfov",
                                          "must be in (0, 180) degrees");
      scene.camera.yfov = yfov;
      scene.camera.position = xf.point(Vec3(0));
      scene.camera.forward = normalize(xf.vector(Vec3(0, 0, -1)));
      Vec3 up = normalize(xf.vector(Vec3(0, 1, 0)));
      scene.camera.right = normalize(cross(scene.camera.forward, up));
      scene.camera.up = cross(scene.camera.right, scene.camera.forward);
      double aspect = cam.perspective.aspectRatio > 0 ? cam.perspective.aspectRatio : 4.0 / 3.0;
      scene.film.width = 640;
      scene.film.height = std::max(1, static_cast<int>(std::lround(640 / aspect)));
      have_camera = true;
    }
    if (full_scene) {
      auto ext = node.extensions.find("KHR_lights_punctual");
      if (ext != node.extensions.end() && ext->second.Has("light")) {
        int li = ext->second.Get("light").GetNumberAsInt();
        std::string lkey = "extensions.KHR_lights_punctual.lights[" + std::to_string(li) + "]";
        if (li < 0 || static_cast<size_t>(li) >= model.lights.size()) fail(path, key, "light index out of range");
        const auto& gl = model.lights[li];
        Light l;
        l.name = gl.name;
        l.color = gl.color.size() == 3 ? Vec3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2])) : Vec3(1);
        l.intensity = static_cast<float>(gl.intensity) / kLumensPerWatt;
        l.position = xf.point(Vec3(0));
        l.direction = normalize(xf.vector(Vec3(0, 0, -1)));
        if (gl.type == "point") {
          l.type = Light::Type::Point;
        } else if (gl.type == "spot") {
          l.type = Light::Type::Spot;
          float outer = static_cast<float>(gl.spot.outerConeAngle);
          float inner = static_cast<float>(gl.spot.innerConeAngle);
          if (!(outer > 0 && outer <= kPi / 2 + 1e-6f)) fail(path, lkey + ".spot.outerConeAngle", "must be in (0, pi/2]");
          if (!(inner >= 0 && inner < outer)) fail(path, lkey + ".spot.innerConeAngle", "must be in [0, outerConeAngle)");
          l.cone_angle = outer;
          l.softness = 1.0f - inner / outer;
        } else if (gl.type == "directional") {
          l.type = Light::Type::Directional;
        } else {
          fail(path, lkey + ".type", "unknown light type '" + gl.type + "'");
        }
        if (gl.range > 0 && !warned_range) {
          std::fprintf(stderr, "warning: %s: light range is ignored (physical inverse-square falloff)\n", path.c_str());
          warned_range = true;
        }
        check_light(l, path, lkey);
        scene.lights.push_back(l);
      }
    }
    for (int c : node.children) visit(c, xf, depth + 1);
  };
  std::vector<int> roots;
  int si = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (!model.scenes.empty()) {
    if (static_cast<size_t>(si) >= model.scenes.size()) fail(path, "scene", "index out of range");
    roots = model.scenes[si].nodes;
  } else {
    for (size_t i = 0; i < model.nodes.size(); ++i) roots.push_back(static_cast<int>(i));
  }
  for (int r : roots) visit(r, Mat4::identity(), 0);

  if (full_scene && !have_camera) {
    // No camera: frame the bounds from +Z, and say so.
    Vec3 lo(INFINITY), hi(-INFINITY);
    for (const Vec3& p : scene.positions) lo = vmin(lo, p), hi = vmax(hi, p);
    if (scene.positions.empty()) fail(path, "meshes", "scene has no geometry");
    Vec3 c = (lo + hi) * 0.5f;
    float r = length(hi - lo) * 0.5f;
    scene.camera.yfov = 40 * kPi / 180;
    scene.camera.position = c + Vec3(0, 0, r / std::tan(scene.camera.yfov / 2) * 1.1f);
    scene.camera.forward = Vec3(0, 0, -1);
    scene.camera.up = Vec3(0, 1, 0);
    scene.camera.right = Vec3(1, 0, 0);
    std::fprintf(stderr, "warning: %s: no camera in the glTF; framing the scene from +Z\n", path.c_str());
  }
}

}  // namespace relight::detail
