// glTF 2.0 (.gltf / .glb) via tinygltf: node hierarchy, triangle meshes, metallic-roughness
// materials with base-colour textures, the first camera, KHR_lights_punctual.
// Units: KHR_lights_punctual gives point/spot intensity in candela (lm/sr) and directional in
// lux (lm/m^2); relight's lights are radiometric with a luminous efficacy of 683 lm/W:
// W/sr = cd / 683, W/m^2 = lux / 683.
// Every index, byte range and accessor format is checked here (tinygltf checks few), so a bad
// file is one error naming its key, not a crash, a range_check message or a silent default.
#include <tiny_gltf.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <functional>
#include <set>

#include "core/color.h"
#include "core/error.h"
#include "scene/builder.h"

namespace relight::detail {

namespace {

constexpr float kLumensPerWatt = 683.0f;

// Extensions relight implements; one that a file requires and is not here is an error.
const std::set<std::string> kImplementedExtensions = {"KHR_lights_punctual", "KHR_mesh_quantization",
                                                      "KHR_texture_transform"};

std::string at(const char* array, size_t i) { return std::string(array) + "[" + std::to_string(i) + "]"; }

// tinygltf's messages as one line of at most 200 characters: they can echo a whole data URI.
std::string one_line(const std::string& text) {
  std::string s;
  for (char ch : text) {
    if (ch == '\r') continue;
    if (ch == '\n')
      s += "; ";
    else
      s += ch;
  }
  while (!s.empty() && (s.back() == ';' || s.back() == ' ')) s.pop_back();
  constexpr size_t kMax = 200;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

const char* component_name(int ct) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return "an unknown component type";
  }
}

const char* type_name(int t) {
  switch (t) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "an unknown type";
  }
}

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

// The bytes of bufferViews[index], with the index, its buffer's index and its byte range checked
// (`key` is the key that refers to the view).
struct ViewBytes {
  const tinygltf::BufferView* view = nullptr;
  const unsigned char* data = nullptr;
  size_t length = 0;
  std::string key;  // "bufferViews[i]"
};

ViewBytes view_bytes(const tinygltf::Model& model, int index, const std::string& file, const std::string& key) {
  if (index < 0 || static_cast<size_t>(index) >= model.bufferViews.size())
    fail(file, key, "bufferView index " + std::to_string(index) + " out of range (the file has " +
                        std::to_string(model.bufferViews.size()) + ")");
  ViewBytes v;
  v.view = &model.bufferViews[index];
  v.key = at("bufferViews", index);
  if (v.view->buffer < 0 || static_cast<size_t>(v.view->buffer) >= model.buffers.size())
    fail(file, v.key + ".buffer", "buffer index " + std::to_string(v.view->buffer) + " out of range (the file has " +
                                      std::to_string(model.buffers.size()) + ")");
  const auto& buf = model.buffers[v.view->buffer].data;
  // Compared by subtraction, so a huge offset or length cannot wrap.
  if (v.view->byteOffset > buf.size() || v.view->byteLength > buf.size() - v.view->byteOffset)
    fail(file, v.key + ".byteLength",
         "byteOffset + byteLength is past the end of " + at("buffers", v.view->buffer) + " (" +
             std::to_string(buf.size()) + " bytes)");
  v.data = buf.data() + v.view->byteOffset;
  v.length = v.view->byteLength;
  return v;
}

// Whether `count` elements of `elem` bytes, `stride` apart from `offset`, lie within `length`
// bytes. By division, so no product or sum wraps (a count of 2^62 is refused, not wrapped).
bool fits(size_t count, size_t offset, size_t elem, size_t stride, size_t length) {
  if (count == 0) return offset <= length;
  if (offset > length || elem > length - offset) return false;
  return count - 1 <= (length - offset - elem) / stride;
}

// Reads accessor element i, component c as double (normalized integers mapped to [0, 1] or
// [-1, 1]), with the accessor's sparse substitution applied.
class AccessorReader {
 public:
  AccessorReader(const tinygltf::Model& model, int index, const std::string& file, const std::string& what) {
    if (index < 0 || static_cast<size_t>(index) >= model.accessors.size())
      fail(file, what, "accessor index " + std::to_string(index) + " out of range (the file has " +
                           std::to_string(model.accessors.size()) + ")");
    acc_ = &model.accessors[index];
    key_ = at("accessors", index);
    comps_ = tinygltf::GetNumComponentsInType(acc_->type);
    csize_ = tinygltf::GetComponentSizeInBytes(acc_->componentType);
    if (comps_ <= 0) fail(file, key_ + ".type", "unsupported accessor type");
    if (csize_ <= 0) fail(file, key_ + ".componentType", "unsupported component type");
    elem_ = static_cast<size_t>(comps_) * csize_;
    if (acc_->bufferView < 0) fail(file, key_ + ".bufferView", "accessors without a bufferView are not supported");
    ViewBytes v = view_bytes(model, acc_->bufferView, file, key_ + ".bufferView");
    const int stride = acc_->ByteStride(*v.view);
    if (stride <= 0 || static_cast<size_t>(stride) < elem_)
      fail(file, v.key + ".byteStride", "invalid for " + key_ + " (" + std::to_string(elem_) + "-byte elements)");
    stride_ = static_cast<size_t>(stride);
    if (!fits(acc_->count, acc_->byteOffset, elem_, stride_, v.length))
      fail(file, key_ + ".count",
           std::to_string(acc_->count) + " elements from byteOffset " + std::to_string(acc_->byteOffset) +
               " read past the end of " + v.key + " (" + std::to_string(v.length) + " bytes)");
    base_ = v.data + acc_->byteOffset;
    if (acc_->sparse.isSparse) read_sparse(model, file);
  }
  size_t count() const { return acc_->count; }
  int components() const { return comps_; }
  int type() const { return acc_->type; }
  int component_type() const { return acc_->componentType; }
  bool normalized() const { return acc_->normalized; }
  const std::string& key() const { return key_; }
  double get(size_t i, int c) const {
    if (!sparse_index_.empty()) {
      auto it = std::lower_bound(sparse_index_.begin(), sparse_index_.end(), i);
      if (it != sparse_index_.end() && *it == i)
        return read(sparse_values_ + static_cast<size_t>(it - sparse_index_.begin()) * elem_ + c * csize_);
    }
    return read(base_ + i * stride_ + c * csize_);
  }

 private:
  // Sparse substitution: `count` strictly increasing element indices and their values (tightly
  // packed, in the accessor's format) replace those elements of the base data.
  void read_sparse(const tinygltf::Model& model, const std::string& file) {
    const auto& sp = acc_->sparse;
    const std::string skey = key_ + ".sparse";
    if (sp.count < 1 || static_cast<size_t>(sp.count) > acc_->count)
      fail(file, skey + ".count", "must be in [1, " + key_ + ".count]");
    const int ict = sp.indices.componentType;
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      fail(file, skey + ".indices.componentType", "must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    const size_t isize = static_cast<size_t>(tinygltf::GetComponentSizeInBytes(ict));
    ViewBytes iv = view_bytes(model, sp.indices.bufferView, file, skey + ".indices.bufferView");
    ViewBytes vv = view_bytes(model, sp.values.bufferView, file, skey + ".values.bufferView");
    const size_t n = static_cast<size_t>(sp.count);
    if (sp.indices.byteOffset < 0 || !fits(n, static_cast<size_t>(sp.indices.byteOffset), isize, isize, iv.length))
      fail(file, skey + ".indices", "reads past the end of " + iv.key);
    if (sp.values.byteOffset < 0 || !fits(n, static_cast<size_t>(sp.values.byteOffset), elem_, elem_, vv.length))
      fail(file, skey + ".values", "reads past the end of " + vv.key);
    sparse_index_.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const unsigned char* p = iv.data + sp.indices.byteOffset + k * isize;
      size_t e = 0;
      if (isize == 1) {
        e = *p;
      } else if (isize == 2) {
        uint16_t v; std::memcpy(&v, p, 2); e = v;
      } else {
        uint32_t v; std::memcpy(&v, p, 4); e = v;
      }
      if (e >= acc_->count || (k > 0 && e <= sparse_index_[k - 1]))
        fail(file, skey + ".indices", "must be strictly increasing and less than " + key_ + ".count");
      sparse_index_[k] = e;
    }
    sparse_values_ = vv.data + sp.values.byteOffset;
  }
  double read(const unsigned char* p) const {
    switch (acc_->componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: { float v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return acc_->normalized ? *p / 255.0 : *p;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v; std::memcpy(&v, p, 2); return acc_->normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return v; }
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v; std::memcpy(&v, p, 1); return acc_->normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v; std::memcpy(&v, p, 2); return acc_->normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      default: return 0;
    }
  }

  const tinygltf::Accessor* acc_ = nullptr;
  std::string key_;
  const unsigned char* base_ = nullptr;
  const unsigned char* sparse_values_ = nullptr;
  std::vector<size_t> sparse_index_;
  int comps_ = 0, csize_ = 0;
  size_t elem_ = 0, stride_ = 0;
};

// The formats glTF allows for an attribute: its type, and which component types (with or
// without `normalized`): core glTF plus KHR_mesh_quantization's integer forms.
void check_format(const AccessorReader& a, const std::string& file, const std::string& what, int type,
                  const std::vector<int>& plain, const std::vector<int>& normalized, const char* allowed) {
  const std::vector<int>& ok = a.normalized() ? normalized : plain;
  if (a.type() != type || std::find(ok.begin(), ok.end(), a.component_type()) == ok.end())
    fail(file, what,
         std::string("must be ") + allowed + "; " + a.key() + " is " + type_name(a.type()) + " of " +
             (a.normalized() ? "normalized " : "") + component_name(a.component_type()));
}

// A texture reference's KHR_texture_transform (offset, rotation, scale: uv' = T R S uv) as one
// affine map; its texCoord, where it gives one, replaces `tex_coord`, and `tex_coord_key` names
// the key the set came from. (R = [cos sin; -sin cos] as the extension's JSON example and
// every implementation read it; the GLSL listing in its README, taken column-major, is the
// transpose: KhronosGroup/glTF issue 1563.)
UvTransform texture_transform(const tinygltf::ExtensionMap& extensions, const std::string& file, const std::string& key,
                              int& tex_coord, std::string& tex_coord_key) {
  tex_coord_key = key + ".texCoord";
  UvTransform t;
  const auto it = extensions.find("KHR_texture_transform");
  if (it == extensions.end()) return t;
  const std::string ek = key + ".extensions.KHR_texture_transform";
  const tinygltf::Value& v = it->second;
  if (!v.IsObject()) fail(file, ek, "must be an object");
  auto number = [&](const tinygltf::Value& x, const std::string& k) {
    if (!x.IsNumber() || !std::isfinite(x.GetNumberAsDouble())) fail(file, ek + "." + k, "must be a finite number");
    return static_cast<float>(x.GetNumberAsDouble());
  };
  auto pair = [&](const char* k, float fallback, float out[2]) {
    out[0] = out[1] = fallback;
    if (!v.Has(k)) return;
    const tinygltf::Value& a = v.Get(k);
    if (!a.IsArray() || a.ArrayLen() != 2) fail(file, ek + "." + k, "must be an array of 2 numbers");
    for (int i = 0; i < 2; ++i) out[i] = number(a.Get(i), std::string(k) + "[" + std::to_string(i) + "]");
  };
  float offset[2], scale[2];
  pair("offset", 0, offset);
  pair("scale", 1, scale);
  const float r = v.Has("rotation") ? number(v.Get("rotation"), "rotation") : 0.0f;
  const float c = std::cos(r), sn = std::sin(r);
  t.a = c * scale[0], t.b = sn * scale[1], t.c = offset[0];
  t.d = -sn * scale[0], t.e = c * scale[1], t.f = offset[1];
  if (v.Has("texCoord")) {
    const tinygltf::Value& tc = v.Get("texCoord");
    if (!tc.IsInt() || tc.GetNumberAsInt() < 0) fail(file, ek + ".texCoord", "must be a non-negative integer");
    tex_coord = tc.GetNumberAsInt();
    tex_coord_key = ek + ".texCoord";
  }
  return t;
}

// `srgb`: the texels are sRGB-encoded (base colour) and decoded; else linear (metallicRoughness).
Texture texture_from_image(const tinygltf::Model& model, int index, const std::string& file, bool srgb) {
  const tinygltf::Image& img = model.images[index];
  const std::string key = at("images", index);
  if (img.image.empty() || img.width <= 0 || img.height <= 0 || img.component <= 0) {
    // Said once, here, with the path: tinygltf's own lines about it are not printed.
    if (img.bufferView >= 0) fail(file, key + ".bufferView", "embedded image could not be decoded");
    if (img.uri.rfind("data:", 0) == 0) fail(file, key + ".uri", "data URI image could not be decoded");
    if (img.uri.empty()) fail(file, key, "image has neither a uri nor a bufferView");
    const std::filesystem::path p = std::filesystem::path(file).parent_path() / img.uri;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(p, ec)) fail(file, key + ".uri", "image file not found: " + p.string());
    fail(file, key + ".uri", "cannot decode image " + p.string() + " (PNG or JPEG expected)");
  }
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
      c[k] = srgb ? srgb_to_linear(v) : v;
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
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  const bool binary = ext == ".glb";
  bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                   : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) fail(path, "", "cannot load glTF: " + (err.empty() ? std::string("malformed file") : one_line(err)));

  for (size_t i = 0; i < model.extensionsRequired.size(); ++i) {
    const std::string& e = model.extensionsRequired[i];
    if (!kImplementedExtensions.count(e))
      fail(path, "extensionsRequired", "extension " + e + " is required but not implemented by relight");
  }

  // Materials and textures.
  std::vector<uint32_t> mat_index(model.materials.size() + 1);
  // The TEXCOORD set each material's textures read (-1: no texture of the file's).
  std::vector<int> mat_uv_set(model.materials.size() + 1, -1);
  std::vector<int> tex_index(model.textures.size(), -2), tex_index_linear(model.textures.size(), -2);
  std::vector<std::string> uv_key(model.materials.size() + 1);  // the key that set it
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
      // The material's textures (base colour, sRGB; metallicRoughness, linear), each read once
      // however many materials share it, through one TEXCOORD set a material.
      auto texture = [&](const tinygltf::TextureInfo& info, const std::string& tkey, bool srgb, UvTransform& uv) {
        const int ti = info.index;
        if (static_cast<size_t>(ti) >= model.textures.size()) fail(path, tkey, "texture index out of range");
        std::vector<int>& cache = srgb ? tex_index : tex_index_linear;
        if (cache[ti] == -2) {
          int src = model.textures[ti].source;
          if (src < 0 || static_cast<size_t>(src) >= model.images.size())
            fail(path, "textures[" + std::to_string(ti) + "].source", "image index out of range");
          Texture t = texture_from_image(model, src, path, srgb);
          // The sampler's wrap modes (glTF's default: repeat).
          const int si = model.textures[ti].sampler;
          if (si >= 0) {
            if (static_cast<size_t>(si) >= model.samplers.size())
              fail(path, "textures[" + std::to_string(ti) + "].sampler", "sampler index out of range");
            auto wrap = [&](int mode, const char* k) {
              if (mode == TINYGLTF_TEXTURE_WRAP_REPEAT) return Texture::Wrap::Repeat;
              if (mode == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return Texture::Wrap::Clamp;
              if (mode == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return Texture::Wrap::Mirror;
              fail(path, "samplers[" + std::to_string(si) + "]." + k,
                   std::to_string(mode) + " is not a wrap mode (10497 REPEAT, 33071 CLAMP_TO_EDGE, 33648 MIRRORED_REPEAT)");
            };
            t.wrap_s = wrap(model.samplers[si].wrapS, "wrapS");
            t.wrap_t = wrap(model.samplers[si].wrapT, "wrapT");
          }
          cache[ti] = builder.add_texture(std::move(t));
        }
        if (info.texCoord < 0) fail(path, tkey + ".texCoord", "must not be negative");
        int set = info.texCoord;
        std::string set_key;
        uv = texture_transform(info.extensions, path, tkey, set, set_key);
        if (mat_uv_set[i] >= 0 && mat_uv_set[i] != set)
          fail(path, set_key,
               "reads TEXCOORD_" + std::to_string(set) + " where the material's other texture reads TEXCOORD_" +
                   std::to_string(mat_uv_set[i]) + " (relight reads one set a material)");
        mat_uv_set[i] = set;
        uv_key[i] = set_key;
        return cache[ti];
      };
      if (pbr.baseColorTexture.index >= 0)
        m.base_color_texture =
            texture(pbr.baseColorTexture, key + ".pbrMetallicRoughness.baseColorTexture", true, m.base_color_uv);
      if (pbr.metallicRoughnessTexture.index >= 0)
        m.metallic_roughness_texture = texture(pbr.metallicRoughnessTexture,
                                               key + ".pbrMetallicRoughness.metallicRoughnessTexture", false,
                                               m.metallic_roughness_uv);
      const auto& gm = model.materials[i];
      if (gm.normalTexture.index >= 0) ++unsupported["normalTexture"];
      if (gm.occlusionTexture.index >= 0) ++unsupported["occlusionTexture"];
      const bool emits = gm.emissiveTexture.index >= 0 ||
                         std::any_of(gm.emissiveFactor.begin(), gm.emissiveFactor.end(), [](double e) { return e != 0; });
      if (emits) ++unsupported["emission (emissive surfaces are not lights)"];
      if (gm.alphaMode != "OPAQUE" && !gm.alphaMode.empty()) ++unsupported["alphaMode " + gm.alphaMode + " (opaque)"];
      for (const auto& [e, value] : gm.extensions) ++unsupported[e];
    }
    mat_index[i] = builder.add_material(m);
  }
  warn_unmodelled(path, unsupported);
  {
    // Extensions only used (the file reads without them) that relight ignores: one line, less
    // those the material warning has named.
    std::string list;
    for (const std::string& e : model.extensionsUsed) {
      if (kImplementedExtensions.count(e)) continue;
      const bool named = std::any_of(unsupported.begin(), unsupported.end(),
                                     [&](const auto& u) { return u.first.find(e) != std::string::npos; });
      if (!named) list += (list.empty() ? "" : ", ") + e;
    }
    if (!list.empty())
      std::fprintf(stderr, "warning: %s: extensions ignored (not implemented by relight): %s\n", path.c_str(),
                   list.c_str());
  }

  // The node hierarchy must be a strict tree (glTF: a node has at most one parent). Checked
  // before the traversal, so a node shared by two parents is an error rather than visited
  // once per path (2^depth times), and a cycle is found without recursing into it.
  const size_t node_count = model.nodes.size();
  std::vector<int> parent(node_count, -1);
  for (size_t i = 0; i < node_count; ++i)
    for (int c : model.nodes[i].children) {
      if (c < 0 || static_cast<size_t>(c) >= node_count)
        fail(path, at("nodes", i) + ".children", "node index " + std::to_string(c) + " out of range");
      if (parent[c] == static_cast<int>(i))
        fail(path, at("nodes", i) + ".children", "lists " + at("nodes", c) + " twice");
      if (parent[c] >= 0)
        fail(path, at("nodes", c),
             "is a child of both " + at("nodes", parent[c]) + " and " + at("nodes", i) +
                 " (glTF nodes form a tree: a node has at most one parent)");
      parent[c] = static_cast<int>(i);
    }
  {
    // Walk up from each node; meeting the walk's own path again is a cycle.
    std::vector<int> state(node_count, 0);  // 0 unseen, 1 on the current walk, 2 reaches a root
    for (size_t i = 0; i < node_count; ++i) {
      std::vector<int> walk;
      int n = static_cast<int>(i);
      while (n >= 0 && state[n] == 0) state[n] = 1, walk.push_back(n), n = parent[n];
      if (n >= 0 && state[n] == 1) fail(path, at("nodes", n), "node hierarchy has a cycle");
      for (int w : walk) state[w] = 2;
    }
  }

  Scene& scene = builder.scene();
  bool have_camera = false;
  bool warned_range = false;
  size_t untextured = 0;  // primitives drawn with a textured material but no TEXCOORD set
  std::function<void(int, const Mat4&, int)> visit = [&](int ni, const Mat4& parent_xf, int depth) {
    if (depth > 256) fail(path, "nodes", "node hierarchy too deep");
    const auto& node = model.nodes[ni];
    const std::string key = "nodes[" + std::to_string(ni) + "]";
    Mat4 xf = parent_xf * node_matrix(node);
    if (node.mesh >= 0) {
      if (static_cast<size_t>(node.mesh) >= model.meshes.size()) fail(path, key + ".mesh", "index out of range");
      const auto& mesh = model.meshes[node.mesh];
      for (size_t pi = 0; pi < mesh.primitives.size(); ++pi) {
        const auto& prim = mesh.primitives[pi];
        std::string pkey = "meshes[" + std::to_string(node.mesh) + "].primitives[" + std::to_string(pi) + "]";
        const std::string akey = pkey + ".attributes.";
        int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
        if (mode > TINYGLTF_MODE_TRIANGLE_FAN)
          fail(path, pkey + ".mode", "must be 0 to 6 (4: triangles), not " + std::to_string(mode));
        if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
            mode != TINYGLTF_MODE_TRIANGLE_FAN) {
          std::fprintf(stderr, "warning: %s: %s: points/lines primitive skipped\n", path.c_str(), pkey.c_str());
          continue;
        }
        constexpr int kF = TINYGLTF_COMPONENT_TYPE_FLOAT, kB = TINYGLTF_COMPONENT_TYPE_BYTE,
                      kUB = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, kS = TINYGLTF_COMPONENT_TYPE_SHORT,
                      kUS = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, kUI = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        auto pos_it = prim.attributes.find("POSITION");
        if (pos_it == prim.attributes.end()) fail(path, pkey, "primitive has no POSITION");
        MeshData md;
        AccessorReader pos(model, pos_it->second, path, akey + "POSITION");
        check_format(pos, path, akey + "POSITION", TINYGLTF_TYPE_VEC3, {kF, kB, kUB, kS, kUS}, {kB, kUB, kS, kUS},
                     "VEC3 of FLOAT (or of BYTE or SHORT, KHR_mesh_quantization)");
        for (size_t i = 0; i < pos.count(); ++i)
          md.positions.push_back(Vec3(float(pos.get(i, 0)), float(pos.get(i, 1)), float(pos.get(i, 2))));
        if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
          AccessorReader nr(model, it->second, path, akey + "NORMAL");
          check_format(nr, path, akey + "NORMAL", TINYGLTF_TYPE_VEC3, {kF}, {kB, kS},
                       "VEC3 of FLOAT (or of normalized BYTE or SHORT, KHR_mesh_quantization)");
          if (nr.count() != pos.count())
            fail(path, akey + "NORMAL", "count " + std::to_string(nr.count()) + " differs from POSITION's " +
                                            std::to_string(pos.count()));
          for (size_t i = 0; i < nr.count(); ++i)
            md.normals.push_back(Vec3(float(nr.get(i, 0)), float(nr.get(i, 1)), float(nr.get(i, 2))));
        }
        int mi = prim.material;
        if (mi >= static_cast<int>(model.materials.size())) fail(path, pkey + ".material", "index out of range");
        const size_t mslot = mi < 0 ? model.materials.size() : static_cast<size_t>(mi);
        // The texture's TEXCOORD set; without a texture of the file's, TEXCOORD_0 if present.
        const int uv_set = std::max(mat_uv_set[mslot], 0);
        const std::string uv_name = "TEXCOORD_" + std::to_string(uv_set);
        if (auto it = prim.attributes.find(uv_name); it != prim.attributes.end()) {
          AccessorReader uv(model, it->second, path, akey + uv_name);
          check_format(uv, path, akey + uv_name, TINYGLTF_TYPE_VEC2, {kF, kB, kUB, kS, kUS}, {kB, kUB, kS, kUS},
                       "VEC2 of FLOAT (or of BYTE or SHORT, KHR_mesh_quantization)");
          if (uv.count() != pos.count())
            fail(path, akey + uv_name, "count " + std::to_string(uv.count()) + " differs from POSITION's " +
                                           std::to_string(pos.count()));
          for (size_t i = 0; i < uv.count(); ++i)
            md.uvs.push_back({float(uv.get(i, 0)), float(uv.get(i, 1))});
        } else if (uv_set > 0) {
          fail(path, uv_key[mslot], "the texture reads " + uv_name + ", which " + pkey + " does not have");
        } else if (mat_uv_set[mslot] >= 0) {
          ++untextured;  // (glTF requires the set; an exporter may still leave it out)
        }
        std::vector<uint32_t> idx;
        if (prim.indices >= 0) {
          AccessorReader ir(model, prim.indices, path, pkey + ".indices");
          check_format(ir, path, pkey + ".indices", TINYGLTF_TYPE_SCALAR, {kUB, kUS, kUI}, {},
                       "SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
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
        md.material = mat_index[mslot];
        builder.add_mesh(md, options.to_world * xf, path + ": " + pkey);
      }
    }
    if (full_scene && node.camera >= 0 && !have_camera) {
      if (static_cast<size_t>(node.camera) >= model.cameras.size()) fail(path, key + ".camera", "index out of range");
      const auto& cam = model.cameras[node.camera];
      const std::string ckey = "cameras[" + std::to_string(node.camera) + "]";
      if (cam.type != "perspective") fail(path, ckey, "only perspective cameras are supported");
      float yfov = static_cast<float>(cam.perspective.yfov);
      if (!(yfov > 0 && yfov < kPi)) fail(path, ckey + ".yfov", "must be in (0, 180) degrees");
      // A zero scale (or axes collapsed onto each other) leaves no view direction: an error,
      // not a NaN camera basis and a black frame.
      const Vec3 forward = normalize(xf.vector(Vec3(0, 0, -1))), up = normalize(xf.vector(Vec3(0, 1, 0)));
      const Vec3 right = normalize(cross(forward, up));
      if (!is_finite(right) || length2(right) < 0.5f || length2(forward) < 0.5f)
        fail(path, key, "degenerate camera transform (zero scale or collapsed axes)");
      // 640 wide: the film is 32 to 12800 rows.
      double aspect = cam.perspective.aspectRatio > 0 ? cam.perspective.aspectRatio : 4.0 / 3.0;
      if (!(aspect >= 0.05 && aspect <= 20)) fail(path, ckey + ".perspective.aspectRatio", "must be in [0.05, 20]");
      scene.camera.yfov = yfov;
      scene.camera.position = xf.point(Vec3(0));
      scene.camera.forward = forward;
      scene.camera.right = right;
      scene.camera.up = cross(scene.camera.right, scene.camera.forward);
      scene.film.width = 640;
      scene.film.height = std::max(1, static_cast<int>(std::lround(640 / aspect)));
      have_camera = true;
    }
    if (full_scene) {
      auto lext = node.extensions.find("KHR_lights_punctual");
      if (lext != node.extensions.end() && lext->second.Has("light")) {
        int li = lext->second.Get("light").GetNumberAsInt();
        std::string lkey = "extensions.KHR_lights_punctual.lights[" + std::to_string(li) + "]";
        if (li < 0 || static_cast<size_t>(li) >= model.lights.size()) fail(path, key, "light index out of range");
        const auto& gl = model.lights[li];
        Light l;
        l.name = gl.name;
        if (!gl.color.empty() && gl.color.size() != 3) fail(path, lkey + ".color", "must have 3 components (RGB)");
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
          // inner == outer is a hard edge (softness 0; Blender writes it for Spot Blend 0).
          if (!(inner >= 0 && inner <= outer)) fail(path, lkey + ".spot.innerConeAngle", "must be in [0, outerConeAngle]");
          l.cone_angle = outer;
          l.softness = std::max(0.0f, 1.0f - inner / outer);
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
  std::string roots_key = "nodes";
  int si = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (!model.scenes.empty()) {
    if (static_cast<size_t>(si) >= model.scenes.size()) fail(path, "scene", "index out of range");
    roots = model.scenes[si].nodes;
    roots_key = at("scenes", si) + ".nodes";
  } else {
    // No scenes: the roots are the nodes that are nobody's child (not every node, which would
    // draw each child once more per ancestor).
    for (size_t i = 0; i < node_count; ++i)
      if (parent[i] < 0) roots.push_back(static_cast<int>(i));
  }
  std::vector<bool> is_root(node_count, false);
  for (int r : roots) {
    if (r < 0 || static_cast<size_t>(r) >= node_count)
      fail(path, roots_key, "node index " + std::to_string(r) + " out of range");
    if (parent[r] >= 0)
      fail(path, roots_key, at("nodes", r) + " is a child of " + at("nodes", parent[r]) + ", not a root node");
    if (is_root[r]) fail(path, roots_key, "lists " + at("nodes", r) + " twice");
    is_root[r] = true;
  }

  for (int r : roots) visit(r, Mat4::identity(), 0);
  if (untextured > 0)
    std::fprintf(stderr,
                 "warning: %s: %zu primitive%s with a textured material but no TEXCOORD_0: %s textures are read at "
                 "uv (0, 0)\n",
                 path.c_str(), untextured, untextured == 1 ? "" : "s", untextured == 1 ? "its" : "their");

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
  // tinygltf's warnings, folded into one line and said only once the file has loaded (an
  // error about the same thing, a missing image, is said once, with its key, instead).
  if (!warn.empty()) std::fprintf(stderr, "warning: %s: %s\n", path.c_str(), one_line(warn).c_str());
}

}  // namespace relight::detail
