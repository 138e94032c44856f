// OBJ + MTL geometry (tinyobjloader). MTL mapping: Kd -> baseColor (map_Kd -> texture),
// Pm -> metallic, Pr -> roughness; without Pr, a non-black Ks gives a specular dielectric with
// roughness sqrt(2 / (Ns + 2)) (the Phong-to-Beckmann relation), a black Ks a Lambertian one.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string_view>

#include "core/error.h"
#include "scene/builder.h"

namespace relight::detail {

namespace {
// A text file's contents without a UTF-8 byte order mark (some Windows tools write one; to
// tinyobjloader it is part of the first keyword, so the first vertex or material is lost).
std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "", "cannot open file");
  std::ostringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  return text;
}

// tinyobjloader's messages as one line of at most 200 characters: they end in newlines, run
// several together, and one is "Degenerated face found\n.".
std::string one_line(const std::string& text) {
  std::string s;
  std::istringstream in(text);
  for (std::string part; std::getline(in, part);) {
    while (!part.empty() && (part.back() == '\r' || part.back() == ' ')) part.pop_back();
    if (part.empty() || part == ".") continue;
    s += (s.empty() ? "" : "; ") + part;
  }
  constexpr size_t kMax = 200;
  if (s.size() > kMax) s = s.substr(0, kMax) + "...";
  return s;
}

std::vector<std::string_view> split_blanks(std::string_view line) {
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  std::vector<std::string_view> tokens;
  for (size_t j = 0; j < line.size();) {
    while (j < line.size() && blank(line[j])) ++j;
    size_t k = j;
    while (k < line.size() && !blank(line[k])) ++k;
    if (k > j) tokens.push_back(line.substr(j, k - j));
    j = k;
  }
  return tokens;
}

// Calls `each(number, line)` for every line of `text` (without its '\r\n').
template <class F>
void for_lines(std::string_view text, F&& each) {
  size_t number = 1;
  for (size_t j = 0; j < text.size(); ++number) {
    size_t k = text.find('\n', j);
    if (k == std::string_view::npos) k = text.size();
    std::string_view line = text.substr(j, k - j);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    each(number, line);
    j = k + 1;
  }
}

// tinyobjloader reads a number it cannot parse ("nan", "inf", "1.0f", "x") as 0: a wrong vertex
// or colour with no word. The values of a line whose keyword is a number key must be finite
// numbers (but MTL's colours given as "spectral FILE" or "xyz X Y Z", left to tinyobjloader).
void check_values(const std::string& path, size_t number, const std::vector<std::string_view>& tokens) {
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

struct ObjText {
  std::string text;                   // without a BOM
  std::vector<std::string> mtllibs;   // the material libraries its mtllib lines name
};

// Reads an OBJ and checks what tinyobjloader does not: finite v/vn/vt values, and `f` indices
// (it parses them with atoi, so 99999999999999999999 wraps to some in-range vertex, and it
// never checks a normal index against the vn count).
ObjText scan_obj(const std::string& path) {
  ObjText obj{read_text(path), {}};
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  static const char* const kKinds[3] = {"vertex", "texture coordinate", "normal"};
  static const char* const kKeys[3] = {"v", "vt", "vn"};
  size_t count[3] = {0, 0, 0};
  long long largest[3] = {0, 0, 0};  // the largest positive index of each kind, and its line
  size_t largest_line[3] = {0, 0, 0};
  for_lines(obj.text, [&](size_t number, std::string_view line) {
    const std::vector<std::string_view> tokens = split_blanks(line);
    if (tokens.empty()) return;
    const std::string at = "line " + std::to_string(number);
    if (tokens[0] == "mtllib") {
      // Blender writes `mtllib my mats.mtl` for "my mats.mtl": the whole rest of the line when
      // that file exists, else blank-separated names.
      std::string_view rest = line.substr(line.find("mtllib") + 6);
      while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
      while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
      std::error_code ec;
      if (tokens.size() > 2 && std::filesystem::is_regular_file(dir / std::string(rest), ec)) {
        obj.mtllibs.emplace_back(rest);
      } else {
        for (size_t t = 1; t < tokens.size(); ++t) obj.mtllibs.emplace_back(tokens[t]);
      }
      return;
    }
    for (int kind = 0; kind < 3; ++kind)
      if (tokens[0] == kKeys[kind]) {
        check_values(path, number, tokens);
        ++count[kind];
        return;
      }
    if (tokens[0] != "f") return;
    for (size_t t = 1; t < tokens.size(); ++t) {
      const std::string_view v = tokens[t];
      if (v[0] == '#') {  // a comment after the indices, which tinyobjloader would read as one
        const std::ptrdiff_t from = v.data() - obj.text.data();
        const std::ptrdiff_t to = line.data() + line.size() - obj.text.data();
        std::fill(obj.text.begin() + from, obj.text.begin() + to, ' ');
        break;
      }
      if (v == "\\") continue;     // a line continuation (likewise)
      size_t from = 0;
      for (int kind = 0; kind < 3 && from <= v.size(); ++kind) {
        size_t to = v.find('/', from);
        if (to == std::string_view::npos) to = v.size();
        const std::string_view part = v.substr(from, to - from);
        from = to + 1;
        if (part.empty()) continue;  // "1//2": no texture coordinate
        long long x = 0;
        const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), x);
        const std::string what = "'f' value '" + std::string(v) + "': " + kKinds[kind] + " index ";
        if (ec == std::errc::result_out_of_range || (ec == std::errc() && (x > INT_MAX || x < -INT_MAX)))
          fail(path, at, what + std::string(part) + " is out of range");
        if (ec != std::errc() || end != part.data() + part.size())
          fail(path, at, what + "'" + std::string(part) + "' is not an integer");
        if (x == 0) fail(path, at, what + "0 (OBJ indices start at 1)");
        if (x < 0 && static_cast<size_t>(-x) > count[kind])
          fail(path, at, what + std::to_string(x) + " is out of range (" + std::to_string(count[kind]) + " '" +
                             kKeys[kind] + "' lines before it)");
        if (x > largest[kind]) largest[kind] = x, largest_line[kind] = number;
      }
    }
  });
  for (int kind = 0; kind < 3; ++kind)
    if (static_cast<size_t>(largest[kind]) > count[kind])
      fail(path, "line " + std::to_string(largest_line[kind]),
           std::string("'f' ") + kKinds[kind] + " index " + std::to_string(largest[kind]) +
               " is out of range (the file has " + std::to_string(count[kind]) + " '" + kKeys[kind] + "' lines)");
  return obj;
}

// Reads an MTL: checks its numbers (Pr and Pm in [0, 1], as the scene JSON's roughness and
// metallic), and gives a one-value colour (`Kd 0.5`) its grey: the MTL spec says g and b default
// to r, tinyobjloader sets them to 0.
std::string scan_mtl(const std::string& path) {
  const std::string text = read_text(path);
  std::string out;
  out.reserve(text.size());
  for_lines(text, [&](size_t number, std::string_view line) {
    const std::vector<std::string_view> tokens = split_blanks(line);
    static const std::initializer_list<std::string_view> kNumbers = {
        "Ka", "Kd", "Ks", "Ke", "Tf", "Ns", "Ni", "d", "Tr", "Pr", "Pm", "Ps", "Pc", "Pcr", "aniso", "anisor"};
    static const std::initializer_list<std::string_view> kColours = {"Ka", "Kd", "Ks", "Ke", "Tf"};
    const bool numbers = !tokens.empty() && std::find(kNumbers.begin(), kNumbers.end(), tokens[0]) != kNumbers.end() &&
                         !(tokens.size() > 1 && (tokens[1] == "spectral" || tokens[1] == "xyz"));
    if (numbers) {
      check_values(path, number, tokens);
      if ((tokens[0] == "Pr" || tokens[0] == "Pm") && tokens.size() > 1) {
        const double x = std::strtod(std::string(tokens[1]).c_str(), nullptr);
        if (!(x >= 0 && x <= 1))
          fail(path, "line " + std::to_string(number),
               "'" + std::string(tokens[0]) + "' value '" + std::string(tokens[1]) + "' must be in [0, 1]");
      }
      if (tokens.size() == 2 && std::find(kColours.begin(), kColours.end(), tokens[0]) != kColours.end()) {
        const std::string v(tokens[1]);
        out += std::string(tokens[0]) + " " + v + " " + v + " " + v + "\n";
        return;
      }
    }
    out += line;
    out += '\n';
  });
  return out;
}

// Hands tinyobjloader the material libraries scan_obj found (checked and fixed by scan_mtl),
// all at its first mtllib line, whatever name it split from that line.
class MtlReader : public tinyobj::MaterialReader {
 public:
  explicit MtlReader(std::vector<std::string> texts) : texts_(std::move(texts)) {}
  ~MtlReader() override = default;
  bool operator()(const std::string&, std::vector<tinyobj::material_t>* materials, std::map<std::string, int>* map,
                  std::string* warn, std::string* err) override {
    if (done_) return true;
    done_ = true;
    for (const std::string& t : texts_) {
      std::istringstream s(t);
      tinyobj::LoadMtl(map, materials, &s, warn, err);
    }
    return true;
  }

 private:
  std::vector<std::string> texts_;
  bool done_ = false;
};
}  // namespace

void load_obj(const std::string& path, SceneBuilder& builder, const GeometryOptions& options) {
  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) fail(path, "", "file not found");
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  ObjText obj = scan_obj(path);
  std::vector<std::string> mtl_texts;
  for (const std::string& mtl : obj.mtllibs) {
    const std::filesystem::path f = dir / mtl;
    std::error_code ec;
    if (std::filesystem::is_regular_file(f, ec))
      mtl_texts.push_back(scan_mtl(f.string()));
    else
      std::fprintf(stderr, "warning: %s: material library '%s' not found (its materials are the default grey)\n",
                   path.c_str(), mtl.c_str());
  }
  MtlReader mtl_reader(std::move(mtl_texts));
  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> mtls;
  std::string warning, error;
  {
    std::istringstream in(obj.text);
    obj.text.clear();
    if (!tinyobj::LoadObj(&attrib, &shapes, &mtls, &warning, &error, &in, &mtl_reader, true, true))
      fail(path, "", "cannot parse OBJ: " + (error.empty() ? std::string("malformed file") : one_line(error)));
  }
  if (!warning.empty()) std::fprintf(stderr, "warning: %s: %s\n", path.c_str(), one_line(warning).c_str());


  // Map OBJ materials to scene materials.
  std::vector<uint32_t> mat_index(mtls.size() + 1);
  std::map<std::string, int> unsupported;  // MTL features relight does not model, by name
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

  for (const auto& shape : shapes) {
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
      if (normals && 3 * static_cast<size_t>(i.normal_index) + 2 >= attrib.normals.size())
        fail(path, shape.name, "f ... normal index out of range");
      if (i.texcoord_index >= 0 && 2 * static_cast<size_t>(i.texcoord_index) + 1 >= attrib.texcoords.size())
        fail(path, shape.name, "f ... texture coordinate index out of range");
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
