// OBJ + MTL geometry (tinyobjloader). MTL mapping: Kd -> baseColor (map_Kd -> texture),
// Pm -> metallic, Pr -> roughness; without Pr, a non-black Ks gives a specular dielectric with
// roughness sqrt(2 / (Ns + 2)) (the Phong-to-Beckmann relation), a black Ks a Lambertian one.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string_view>

#include "core/error.h"
#include "scene/builder.h"

namespace relight::detail {

namespace {
// tinyobjloader reads a number it cannot parse ("nan", "inf", "1.0f", "x") as 0: a wrong vertex
// or colour with no word. The values on the lines of `path` whose keyword is in `keys` must be
// finite numbers (but MTL's colours given as "spectral FILE" or "xyz X Y Z", left to
// tinyobjloader). Returns the names on its mtllib lines.
std::vector<std::string> check_numbers(const std::string& path, std::initializer_list<std::string_view> keys) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> mtllibs;
  std::string line;
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  for (size_t number = 1; std::getline(in, line); ++number) {
    std::vector<std::string_view> tokens;
    for (size_t j = 0; j < line.size();) {
      while (j < line.size() && blank(line[j])) ++j;
      size_t k = j;
      while (k < line.size() && !blank(line[k])) ++k;
      if (k > j) tokens.emplace_back(line.data() + j, k - j);
      j = k;
    }
    if (tokens.empty()) continue;
    if (tokens[0] == "mtllib") {
      for (size_t t = 1; t < tokens.size(); ++t) mtllibs.emplace_back(tokens[t]);
      continue;
    }
    if (std::find(keys.begin(), keys.end(), tokens[0]) == keys.end()) continue;
    if (tokens.size() > 1 && (tokens[1] == "spectral" || tokens[1] == "xyz")) continue;
    for (size_t t = 1; t < tokens.size(); ++t) {
      const std::string_view v = tokens[t];
      const char* first = v.data() + (v[0] == '+' ? 1 : 0);
      double x = 0;
      const auto [end, ec] = std::from_chars(first, v.data() + v.size(), x);
      if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x))
        fail(path, "line " + std::to_string(number),
             "'" + std::string(tokens[0]) + "' value '" + std::string(v) + "' is not a finite number");
    }
  }
  return mtllibs;
}
}  // namespace

void load_obj(const std::string& path, SceneBuilder& builder, const GeometryOptions& options) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.mtl_search_path = std::filesystem::path(path).parent_path().string();
  tinyobj::ObjReader reader;
  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) fail(path, "", "file not found");
  }
  if (!reader.ParseFromFile(path, config)) fail(path, "", "cannot parse OBJ: " + reader.Error());
  for (const std::string& mtl : check_numbers(path, {"v", "vn", "vt"})) {
    const std::filesystem::path f = std::filesystem::path(config.mtl_search_path) / mtl;
    std::error_code ec;
    if (std::filesystem::is_regular_file(f, ec))  // (a missing one: tinyobjloader's warning)
      check_numbers(f.string(), {"Ka", "Kd", "Ks", "Ke", "Tf", "Ns", "Ni", "d", "Tr", "Pr", "Pm", "Ps", "Pc", "Pcr",
                                 "aniso", "anisor"});
  }
  if (!reader.Warning().empty())
    std::fprintf(stderr, "warning: %s: %s", path.c_str(), reader.Warning().c_str());
  const auto& attrib = reader.GetAttrib();
  const auto& mtls = reader.GetMaterials();

  // Map OBJ materials to scene materials.
  std::vector<uint32_t> mat_index(mtls.size() + 1);
  std::map<std::string, int> unsupported;  // MTL features relight does not model, by name
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  for (size_t i = 0; i <= mtls.size(); ++i) {
    std::string name = i < mtls.size() ? mtls[i].name : std::string("default");
    if (options.override_material >= 0) {
      mat_index[i] = static_cast<uint32_t>(options.override_material);
      continue;
    }
    bool mapped = false;
    for (const auto& [from, to] : options.material_map)
      if (from == name) {
        mat_index[i] = to;
        mapped = true;
      }
    if (mapped) continue;
    Material m;
    m.name = name;
    if (i < mtls.size()) {
      const auto& t = mtls[i];
      m.base_color = Vec3(t.diffuse[0], t.diffuse[1], t.diffuse[2]);
      float ks = std::max(t.specular[0], std::max(t.specular[1], t.specular[2]));
      m.metallic = std::clamp(t.metallic, 0.0f, 1.0f);
      if (t.roughness > 0) {
        m.roughness = std::clamp(t.roughness, 0.0f, 1.0f);
      } else {
        m.roughness = ks > 0 ? std::sqrt(2.0f / (std::max(t.shininess, 0.0f) + 2.0f)) : 1.0f;
        m.specular = ks > 0 ? 1.0f : 0.0f;
      }
      if (!t.diffuse_texname.empty())
        m.base_color_texture = builder.add_texture(load_texture_file((dir / t.diffuse_texname).string()));
      // What relight does not model, named in one warning below.
      auto any = [](const float* v) { return v[0] != 0 || v[1] != 0 || v[2] != 0; };
      if (any(t.emission) || !t.emissive_texname.empty()) ++unsupported["emission Ke/map_Ke (emissive surfaces are not lights)"];
      if (!t.bump_texname.empty() || !t.normal_texname.empty() || !t.displacement_texname.empty())
        ++unsupported["bump, normal and displacement maps"];
      if (t.dissolve < 1 || !t.alpha_texname.empty()) ++unsupported["transparency d/map_d (opaque)"];
      if (!t.specular_texname.empty() || !t.specular_highlight_texname.empty() || !t.roughness_texname.empty() ||
          !t.metallic_texname.empty())
        ++unsupported["specular, roughness and metallic maps (the values are used)"];
    }
    for (int c = 0; c < 3; ++c)
      if (!(m.base_color[c] >= 0 && m.base_color[c] <= 1))
        fail(path, "material '" + name + "'.Kd", "components must be in [0, 1]");
    mat_index[i] = builder.add_material(m);
  }
  warn_unmodelled(path, unsupported);
  for (const auto& [from, to] : options.material_map) {
    bool found = false;
    for (const auto& t : mtls) found |= t.name == from;
    if (!found && !(from == "default" && mtls.empty()))
      fail(path, "materials." + from, "the OBJ has no material of that name");
  }

  for (const auto& shape : reader.GetShapes()) {
    MeshData mesh;
    const auto& idx = shape.mesh.indices;
    bool normals = !attrib.normals.empty();
    for (const auto& i : idx) normals = normals && i.normal_index >= 0;
    for (size_t k = 0; k < idx.size(); ++k) {
      const auto& i = idx[k];
      if (i.vertex_index < 0 || 3 * static_cast<size_t>(i.vertex_index) + 2 >= attrib.vertices.size())
        fail(path, shape.name, "vertex index out of range");
      mesh.positions.push_back({attrib.vertices[3 * i.vertex_index], attrib.vertices[3 * i.vertex_index + 1],
                                attrib.vertices[3 * i.vertex_index + 2]});
      if (normals)
        mesh.normals.push_back({attrib.normals[3 * i.normal_index], attrib.normals[3 * i.normal_index + 1],
                                attrib.normals[3 * i.normal_index + 2]});
      if (i.texcoord_index >= 0 && 2 * static_cast<size_t>(i.texcoord_index) + 1 < attrib.texcoords.size())
        mesh.uvs.push_back({attrib.texcoords[2 * i.texcoord_index],
                            1.0f - attrib.texcoords[2 * i.texcoord_index + 1]});
      mesh.indices.push_back(static_cast<uint32_t>(k));
    }
    if (mesh.uvs.size() != mesh.positions.size()) mesh.uvs.clear();
    for (int mid : shape.mesh.material_ids)
      mesh.triangle_materials.push_back(mat_index[mid >= 0 && static_cast<size_t>(mid) < mtls.size()
                                                      ? static_cast<size_t>(mid)
                                                      : mtls.size()]);
    builder.add_mesh(mesh, options.to_world, path + ": " + shape.name);
  }
}

}  // namespace relight::detail
