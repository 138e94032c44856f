#pragma once
// Internal to src/scene: assembles a Scene from loaders' meshes, then validates it.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace relight::detail {

// One loader mesh in object space. Normals and uvs are optional (empty) or per vertex.
struct MeshData {
  std::vector<Vec3> positions, normals;
  std::vector<Vec2> uvs;
  std::vector<uint32_t> indices;             // 3 per triangle
  std::vector<uint32_t> triangle_materials;  // per triangle; or empty and `material` for all
  uint32_t material = 0;
};

class SceneBuilder {
 public:
  explicit SceneBuilder(std::string source) { scene_.source = std::move(source); }
  uint32_t add_material(Material m);
  int add_texture(Texture t);
  // Transforms to world space. Meshes without normals get flat (per-face) normals.
  void add_mesh(const MeshData& mesh, const Mat4& to_world, const std::string& where);
  Scene& scene() { return scene_; }
  // Drops degenerate triangles (with one counted warning), computes bounds and area, and
  // fails if nothing is left.
  Scene finish();

 private:
  Scene scene_;
};

// Loaders that append to a builder. `material_map` renames source materials to scene materials
// (JSON "materials" override); `override_material` >= 0 replaces every material.
struct GeometryOptions {
  Mat4 to_world = Mat4::identity();
  int override_material = -1;
  std::vector<std::pair<std::string, uint32_t>> material_map;
};
void load_obj(const std::string& path, SceneBuilder& builder, const GeometryOptions& options);
// When `full_scene` is set, the glTF camera and lights are loaded too.
void load_gltf(const std::string& path, SceneBuilder& builder, const GeometryOptions& options,
               bool full_scene);
Scene load_json_scene(const std::string& path);
// A JSON scene's "environment" object (scenes/README.md; `path` names the scene file in errors,
// "file" is relative to `dir`); its map is read only when `read_map` (the session checks a
// saved look without it).
Environment environment_from_json(const nlohmann::json& environment, const std::string& path,
                                  const std::filesystem::path& dir, bool read_map);
// An environment map (lat-long EXR): its R, G and B channels (by name, else its first three),
// every value finite and non-negative (slightly negative ones, resampling ringing, are clamped to
// 0 with a warning), else an Error naming the file. Scenes and shots read
// their maps through it.
Image load_environment_map(const std::string& path);

// Texture from an image file via OpenImageIO; 8-bit sources are treated as sRGB-encoded.
Texture load_texture_file(const std::string& path);
// Validation of lights shared by every loader.
// Checks a light's values; `key` names it in errors (then the value's key, then `when`, e.g.
// " at frame 12"). Its radiance scale (Light::scaled) must be
// at most kMaxLightRadiance: light falls off as 1 / r^2 down to r = 1e-8 (sample_light), and
// frames are computed in float (max 3.4e38), so a light beyond that could overflow them.
inline constexpr float kMaxLightRadiance = 1e18f;
// The farthest from the origin (in each coordinate) the camera and any geometry may be: Embree
// refuses rays that start beyond ~1.8e18 (its validity bound) and, at 1e17, float spacing is
// already ~1e10 units: a scene out there is a unit mistake.
inline constexpr float kMaxCoordinate = 1e17f;
void check_light(const Light& light, const std::string& file, const std::string& key, const std::string& when = "");
// The material features of `file` that relight does not model (by name, with the count of
// materials that use each), said in one warning line; nothing when there are none.
void warn_unmodelled(const std::string& file, const std::map<std::string, int>& features);

}  // namespace relight::detail
