#include "scene/scene.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "scene/builder.h"

namespace relight {

double Scene::triangle_area(size_t t) const {
  const Triangle& tri = triangles[t];
  const Vec3 c = cross(positions[tri.v[1]] - positions[tri.v[0]], positions[tri.v[2]] - positions[tri.v[0]]);
  // (squared in double: a float overflows for edges beyond ~4e9)
  return 0.5 * std::sqrt(double(c.x) * c.x + double(c.y) * c.y + double(c.z) * c.z);
}

Vec3 Scene::face_normal(size_t t) const {
  const Triangle& tri = triangles[t];
  return normalize(cross(positions[tri.v[1]] - positions[tri.v[0]],
                         positions[tri.v[2]] - positions[tri.v[0]]));
}

Vec3 Texture::sample(Vec2 uv) const {
  // Per axis: the texel coordinate (the repeat's period taken out first: exact for any uv), and
  // the texel index of a neighbour i in [-1, n] wrapped into [0, n).
  auto coordinate = [](float u, int n, Wrap w) {
    if (w == Wrap::Repeat) return (u - std::floor(u)) * n - 0.5f;
    if (w == Wrap::Mirror) return (u - 2 * std::floor(u / 2)) * n - 0.5f;  // period 2
    return std::clamp(u, 0.0f, 1.0f) * n - 0.5f;
  };
  auto index = [](int i, int n, Wrap w) {
    if (w == Wrap::Repeat) return ((i % n) + n) % n;
    if (w == Wrap::Clamp) return std::clamp(i, 0, n - 1);
    const int m = ((i % (2 * n)) + 2 * n) % (2 * n);  // mirrored: 0 … n-1, n-1 … 0
    return m < n ? m : 2 * n - 1 - m;
  };
  float fx = coordinate(uv.x, width, wrap_s);
  float fy = coordinate(uv.y, height, wrap_t);
  int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  float tx = fx - x0, ty = fy - y0;
  auto at = [&](int x, int y) {
    x = index(x, width, wrap_s);
    y = index(y, height, wrap_t);
    return texels[static_cast<size_t>(y) * width + x];
  };
  return lerp(lerp(at(x0, y0), at(x0 + 1, y0), tx), lerp(at(x0, y0 + 1), at(x0 + 1, y0 + 1), tx),
              ty);
}

Mat3 Environment::rotation_matrix() const {
  return orientation * Mat3::rotate_axis_angle(Vec3(0, 1, 0), -rotation);
}

Vec2 Environment::map_uv(const Vec3& dir) const {
  // Rᵀ dir = R_y(rotation) orientationᵀ dir; R_y(rotation) subtracts `rotation` from the azimuth.
  const Vec3 m = orientation.transpose_times(dir);
  float phi = std::atan2(m.x, -m.z) - rotation;  // 0 at -Z, increasing towards +X
  float u = phi / (2 * kPi);
  u -= std::floor(u);
  float v = std::acos(std::clamp(m.y, -1.0f, 1.0f)) / kPi;
  return {std::min(u, 0x1.fffffep-1f), std::min(v, 0x1.fffffep-1f)};
}

Vec3 Environment::map_direction(float u, float cos_theta) const {
  const float phi = 2 * kPi * u + rotation;
  const float sin_theta = std::sqrt(std::max(0.0f, 1 - cos_theta * cos_theta));
  return orientation * Vec3(sin_theta * std::sin(phi), cos_theta, -sin_theta * std::cos(phi));
}

Vec3 Environment::radiance(const Vec3& dir) const {
  const Vec2 uv = map_uv(dir);
  int x = std::min(image.width - 1, static_cast<int>(uv.x * image.width));
  int y = std::min(image.height - 1, static_cast<int>(uv.y * image.height));
  return texel(x, y);
}

Scene load_scene(const std::filesystem::path& path, const LoadOptions& options) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(file, "", "file not found");
  if (std::filesystem::is_directory(path, ec)) fail(file, "", "is a directory, not a scene file");
  std::string ext = path.extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  Scene scene;
  if (ext == ".json") {
    scene = detail::load_json_scene(file);
  } else if (ext == ".gltf" || ext == ".glb") {
    detail::SceneBuilder builder(file);
    detail::load_gltf(file, builder, {}, true);
    scene = builder.finish();
  } else if (ext == ".obj") {
    fail(file, "", "an OBJ file has no camera or lights: reference it from a .json scene");
  } else {
    fail(file, "", "unknown scene format '" + ext + "' (expected .json, .gltf or .glb)");
  }
  if (options.width < 0 || options.height < 0) fail("", "--width/--height", "must be positive");
  if (options.width > 0) scene.film.width = options.width;
  if (options.height > 0) scene.film.height = options.height;
  if (options.spp > 0) scene.film.spp = options.spp;
  if (scene.film.width <= 0 || scene.film.height <= 0 || scene.film.width > Film::kMaxSize ||
      scene.film.height > Film::kMaxSize)
    fail(file, "film", "film size must be between 1x1 and " + std::to_string(Film::kMaxSize) + "x" +
                           std::to_string(Film::kMaxSize));
  return scene;
}

}  // namespace relight
