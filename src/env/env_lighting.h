#pragma once
// Environment PRT for the fixed view, per frame (docs/DESIGN.md, "Environment lighting"): the
// environment map is projected to spherical harmonics once (at rotation 0); each frame takes
// its look — intensity, exposure, tint, rotation — applies the rotation in SH space (no
// re-projection: a new rotation costs one band-wise rotation of n² × 3 coefficients) and each
// pixel's environment radiance is the dot product of its transfer vector with those
// coefficients (transfer/transfer.h, EnvTransfer). Swapping the map needs no new precompute.
#include <vector>

#include "core/math.h"
#include "gather/view_samples.h"
#include "scene/scene.h"
#include "scene/shot.h"
#include "sh/sh.h"
#include "transfer/transfer.h"

namespace relight {

// How a frame lights with the environment: the precomputed transfer (shadows,
// interreflections, every BRDF), or the unshadowed irradiance preview of diffuse surfaces.
enum class EnvMode { Prt, Irradiance };
const char* env_mode_name(EnvMode m);  // "prt", "irradiance"

// What a frame does with the environment, besides the map itself.
struct EnvLook {
  bool enabled = true;
  float intensity = 1;     // the scene's environment.intensity (a shot may key it)
  float exposure = 0;      // stops, on top
  Vec3 tint{1, 1, 1};      // linear RGB multiplier
  // The environment's rotation, map frame to world (Environment::rotation_matrix(): the map is
  // seen towards R m), applied to the map's coefficients by sh::Rotation(R).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};
// The environment's rotation with its legacy angle replaced: orientation · R_y(−yaw) (yaw in
// radians about +Y, the scene file's "rotation"), as Environment::rotation_matrix().
Eigen::Matrix3d env_rotation(const Environment& env, float yaw);
// The scene's environment's own look (on/off, intensity, exposure, tint, rotation matrix).
EnvLook env_look(const Environment& env);
// A shot's or a session's look at a frame, as the frame engine takes it (Mat3 -> Eigen, the
// same convention).
EnvLook env_look(const EnvironmentLook& look);

class EnvLighting {
 public:
  // Projects `map` (R, G, B; Environment's lat-long layout) to SH of `order`.
  EnvLighting(const Image& map, int order);
  int order() const { return order_; }
  // The frame's coefficients: Rotation(look.rotation) · the map's × intensity × 2^exposure × tint.
  sh::CoeffsRgb coefficients(const EnvLook& look) const;

 private:
  int order_;
  sh::CoeffsRgb base_;  // at rotation 0, intensity 1
};

// Each pixel's environment radiance (RGB, interleaved, width × height of the transfer's film;
// 0 for pixels outside `t`'s rows): L(x, c) = max(0, sum_k T[x][k][c] l[k][c]) (a truncated SH
// rings negative beside a small bright source: light is never negative). `l` may be of a higher
// order than `t` (its first order² rows are used), not lower (Error).
void env_radiance(const EnvTransfer& t, size_t pixels, const sh::CoeffsRgb& l, std::vector<float>& rgb);

// The unshadowed irradiance preview (Ramamoorthi & Hanrahan 2001; `--env-mode irradiance`): no
// environment transfer needed. Each view sample's diffuse part (Brdf::diffuse / π) times the
// 9-coefficient irradiance of the frame's lighting at its shading normal — no visibility, no
// interreflection, no specular — and a background sub-sample the lighting's own SH value at its
// camera direction; the mean over the pixel's sub-samples. A fast preview for diffuse scenes.
class EnvIrradiancePreview {
 public:
  EnvIrradiancePreview(const ViewSamples& view, const Camera& camera, const Film& film);
  // `l`: the frame's lighting (order >= 3; EnvLighting::coefficients). RGB per pixel.
  void radiance(const sh::CoeffsRgb& l, std::vector<float>& rgb) const;

 private:
  size_t pixels_ = 0;
  int spp_ = 1;
  struct Point {
    uint32_t pixel;
    Vec3 weight;  // diffuse / π / spp (hit) or 1 / spp (background)
    Eigen::Vector3d dir;  // shading normal (hit) or camera direction (background)
    bool background;
  };
  std::vector<Point> points_;
};

}  // namespace relight
