#pragma once
// The immutable Scene: meshes (flattened to one world-space triangle soup), materials,
// lights in relight's canonical model, camera, film and an optional environment map.
// Loaded once (load_scene), never modified; every later stage reads it.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/math.h"

namespace relight {

// glTF metallic-roughness: Lambert diffuse + GGX/Smith specular with Schlick Fresnel.
// A texture's placement on the surface: uv' = (a b c; d e f) (u, v, 1), glTF's
// KHR_texture_transform (offset, rotation, scale) as one affine map.
struct UvTransform {
  float a = 1, b = 0, c = 0, d = 0, e = 1, f = 0;
  Vec2 apply(Vec2 uv) const { return {a * uv.x + b * uv.y + c, d * uv.x + e * uv.y + f}; }
  bool identity() const { return a == 1 && b == 0 && c == 0 && d == 0 && e == 1 && f == 0; }
};

struct Material {
  std::string name;
  Vec3 base_color{0.8f, 0.8f, 0.8f};  // linear Rec.709 reflectance
  float metallic = 0.0f;              // [0, 1]
  float roughness = 0.5f;             // perceptual roughness [0, 1]; GGX alpha = roughness^2
  float specular = 1.0f;              // dielectric specular weight (KHR_materials_specular);
                                      // 0 makes a dielectric purely Lambertian
  int base_color_texture = -1;        // index into Scene::textures, multiplies base_color
  UvTransform base_color_uv;          // where base_color_texture is read
  // glTF's metallicRoughnessTexture (linear texels): G multiplies roughness, B metallic.
  int metallic_roughness_texture = -1;
  UvTransform metallic_roughness_uv;
};

// Linear Rec.709 RGB texels (sRGB-encoded sources are decoded on load); bilinear filtering;
// (0, 0) is the top-left texel as in glTF. Outside [0, 1] each axis repeats (the default, and
// the only mode of JSON and OBJ textures), clamps to the edge texels or repeats mirrored, as a
// glTF sampler's wrapS / wrapT say.
struct Texture {
  enum class Wrap : uint8_t { Repeat, Clamp, Mirror };
  std::string source;
  int width = 0, height = 0;
  std::vector<Vec3> texels;
  Wrap wrap_s = Wrap::Repeat, wrap_t = Wrap::Repeat;
  Vec3 sample(Vec2 uv) const;
};

// Canonical light model (docs/DESIGN.md, "Units, colour and conventions"). Radiometric,
// linear Rec.709.
struct Light {
  enum class Type : uint32_t { Point = 0, Spot = 1, Directional = 2, Rect = 3 };
  std::string name;
  Type type = Type::Point;
  Vec3 position;                  // point, spot, rect centre (world, scene units)
  Vec3 direction{0, -1, 0};       // unit; spot axis, directional travel, rect emission normal
  Vec3 color{1, 1, 1};            // linear RGB tint (from `color` or `temperature`)
  float intensity = 1.0f;         // point/spot W/sr, directional W/m^2, rect W/(sr m^2)
  float exposure = 0.0f;          // stops: intensity * 2^exposure
  float cone_angle = 0.7853982f;  // spot: outer half-angle, radians, (0, pi/2]
  float softness = 0.0f;          // spot: inner = outer * (1 - softness), glTF smooth falloff
  Vec3 rect_u, rect_v;            // rect: full edge vectors (size = |u| x |v|), u x v ~ direction
  bool enabled = true;
  bool shadows = true;

  // color * intensity * 2^exposure: the quantity in the units above.
  Vec3 scaled() const { return color * (intensity * std::exp2(exposure)); }
};

struct Camera {
  Vec3 position;
  Vec3 forward{0, 0, -1}, up{0, 1, 0}, right{1, 0, 0};  // orthonormal, world space
  float yfov = 0.6981317f;                             // vertical field of view, radians
};

struct Film {
  static constexpr int kMaxSize = 32768;  // the largest width or height a scene may have
  int width = 512, height = 512;
  int spp = 16;  // samples per pixel: default for `reference`, sub-samples of view samples
};

// Lat-long (equirectangular) radiance map: +Y up, row 0 at +Y (v = θ/π from +Y), u = 0 at -Z
// going towards +X (as most DCCs); nearest-texel lookup.
//
// Orientation. The environment's rotation (map frame to world) is
//   R = orientation · R_y(−rotation)                    (R_y: right-handed about +Y)
//   radiance(ω) = intensity · map(Rᵀ ω)
// so a feature at map direction m is seen towards R m. This is sh::Rotation's convention (a
// rotated function is f(Rᵀω)): Rotation(rotation_matrix()) turns the coefficients of the map at
// rotation 0 into the environment's. `rotation` alone reads the map at azimuth φ − rotation (the
// scene file's `"rotation": DEG`). The scene file's `"rotation": {"axis": a, "angle": A}` sets
// orientation = rot(a, −A) (right-handed about a): the map is read at ω turned by A about a, so
// axis +Y with angle A is the same as `"rotation": A`.
//
// Its look (the scene file's "intensity", "exposure", "tint", "enabled"; shots key the same):
// the radiance is intensity · 2^exposure · tint · map, and none at all while it is off.
struct Environment {
  std::string source;
  Image image;  // R, G, B
  float intensity = 1.0f;
  float exposure = 0.0f;                 // stops, on top of intensity
  Vec3 tint{1.0f, 1.0f, 1.0f};           // linear RGB multiplier
  bool enabled = true;                   // false: no environment light (the map and transfer stay)
  float rotation = 0.0f;                 // radians about +Y (the legacy form above)
  Mat3 orientation = Mat3::identity();   // proper rotation, applied after `rotation`
  Mat3 rotation_matrix() const;          // R above
  // Where a world direction (unit) reads the map: u, v in [0, 1).
  Vec2 map_uv(const Vec3& dir) const;
  // The world direction at map position u (azimuth, 2πu) and cos θ (θ from the map's +Y):
  // map_uv's inverse.
  Vec3 map_direction(float u, float cos_theta) const;
  // What multiplies the map: tint · intensity · 2^exposure, 0 while off.
  Vec3 scale() const { return enabled ? tint * (intensity * std::exp2(exposure)) : Vec3(0.0f); }
  // scale() · texel (x, y): the radiance of every direction map_uv puts in that texel.
  Vec3 texel(int x, int y) const {
    return Vec3(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2)) * scale();
  }
  Vec3 radiance(const Vec3& dir) const;
};

struct Triangle {
  uint32_t v[3];
  uint32_t material;
};

struct Scene {
  std::string source;  // file it was loaded from
  // Geometry in world space; one vertex array, normals and uvs per vertex.
  std::vector<Vec3> positions, normals;
  std::vector<Vec2> uvs;
  std::vector<Triangle> triangles;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  Camera camera;
  Film film;
  std::optional<Environment> environment;
  size_t dropped_triangles = 0;  // degenerate triangles removed on load

  Vec3 bounds_min, bounds_max;  // of all geometry
  double total_area = 0;        // sum of triangle areas
  float extent() const { return length(bounds_max - bounds_min); }

  double triangle_area(size_t t) const;
  // Base distance that ray origins leave surfaces by (RayTracer::offset adds 1e-5 |p|):
  // scaled with the scene's size and distance from the origin.
  float ray_epsilon() const {
    return std::max(std::max(max_abs(bounds_min), max_abs(bounds_max)), extent()) * 2e-6f;
  }
  Vec3 face_normal(size_t t) const;  // unit, by winding
};

// Command-line overrides applied at load time (every image-producing subcommand).
struct LoadOptions {
  int width = 0, height = 0;  // 0: keep the scene's film; the vertical fov is kept either way
  int spp = 0;
};

// Loads .json, .gltf or .glb. Throws Error naming the file and key on any bad input.
Scene load_scene(const std::filesystem::path& path, const LoadOptions& options = {});

}  // namespace relight
