#pragma once
// The shading math for the CPU paths: the reference path tracer, the precompute and the CPU
// relighting path call these. The BRDF, the light model and the light jitter are defined once
// for both devices in scene/shading_common.h (shaders/direct.comp compiles the same text);
// this header adds what only the CPU uses (materials, BRDF sampling, relight::Light).
#include <cstdint>
#include <string>

#include "core/math.h"
#include "scene/scene.h"
#include "scene/shading_common.h"

namespace relight {

// Where direct light is shaded (the same on the CPU and GPU paths; the points: shading_points()
// in gather/view_samples.h):
//   sample: at every sub-sample that hits a surface (the reference; shadow edges, highlights
//           and falloff inside a pixel are antialiased);
//   pixel:  once per pixel and surface, as multisampling does: at the first of the pixel's
//           sub-samples on each triangle, standing for all of them (its weight). Edges between
//           surfaces stay antialiased and coverage is exact, but lighting detail inside one
//           triangle's part of a pixel is shaded once: for interactive work, where direct light
//           is the largest per-frame cost and scales with the shaded points.
enum class ShadingRate { Sample, Pixel };
// "sample" or "pixel"; anything else fails naming `file` (may be empty) and `key`.
ShadingRate parse_shading_rate(const std::string& name, const std::string& file, const std::string& key);
const char* shading_rate_name(ShadingRate rate);

// The GPU path's shadow-map resolution: texels per side of a point or spot light's views
// (render --shadow-map-size, a shot's "shadowMapSize"; the CPU path traces rays). Why this
// default: gpu/relighter_gpu.h (GpuFrameOptions::map_size).
inline constexpr uint32_t kDefaultShadowMapSize = 1024, kMinShadowMapSize = 64, kMaxShadowMapSize = 4096;
// `size` when it lies in [kMinShadowMapSize, kMaxShadowMapSize]; else fails naming `file` and `key`.
uint32_t check_shadow_map_size(int64_t size, const std::string& file, const std::string& key);

// The BRDF (struct Brdf, brdf_eval) is scene/shading_common.h's.
inline constexpr float kMinAlpha = 2e-3f;

// Specular chains (gather/view_samples.h): a surface is near-specular, and a chain follows its
// specular lobe, where it has one and its GGX alpha is below chain_roughness^2 (0: no chains);
// a chain has at most kMaxChainDepth reflections.
inline constexpr float kDefaultChainRoughness = 0.06f;
inline constexpr int kMaxChainDepth = 4;
inline bool near_specular(const Brdf& b, float chain_roughness) {
  return chain_roughness > 0 && b.has_specular() && b.alpha < chain_roughness * chain_roughness;
}

Brdf make_brdf(const Scene& scene, uint32_t material, Vec2 uv);
// Base colour at a point (textures applied): the albedo AOV.
Vec3 base_color(const Scene& scene, uint32_t material, Vec2 uv);

struct BrdfSample {
  Vec3 wi;
  Vec3 weight;  // f cos / pdf
  float pdf = 0;
  bool valid = false;
};
// Samples the diffuse lobe (cosine) or the specular lobe (GGX visible normals, Heitz 2018)
// with probabilities from their estimated albedos; pdf is the mixture pdf.
BrdfSample brdf_sample(const Brdf& b, const Vec3& n, const Vec3& wo, float u0, float u1, float u2);
float brdf_pdf(const Brdf& b, const Vec3& n, const Vec3& wo, const Vec3& wi);
// Samples the specular lobe alone (GGX visible normals): weight = f_s cos / pdf of the specular
// term f_s = F D Vis, i.e. F G2 / G1; pdf is the lobe's. Invalid for a BRDF without one.
BrdfSample specular_sample(const Brdf& b, const Vec3& n, const Vec3& wo, float u1, float u2);

// Light arriving at a point from one light, for one light sample.
struct LightSample {
  Vec3 wi;            // unit, from the point towards the light
  float distance = 0; // to the light sample (INFINITY for directional)
  Vec3 radiance;      // L_i / pdf: multiply by f * cos(theta_i) to get the contribution
  bool valid = false;
};
// sample_light() of shading_common.h for a relight::Light.
LightSample sample_light(const Light& light, const Vec3& p, float u0, float u1);
// What the shared shading reads of a light (the spot's cone cosines computed).
ShadedLight shaded_light(const Light& light);

// The relighting paths' light jitter (light_jitter, light_stratum) is shading_common.h's.

// Rect lights in the relighting paths get a jittered side x side grid of samples (soft
// shadows), side = round(sqrt(rect_samples)); delta lights one sample.
inline constexpr int kMaxRectSamples = 4096;  // (a 64 x 64 grid)
inline int rect_side(int rect_samples) {
  return std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(rect_samples)))));
}
// Whether n rect samples fill a side x side grid (what --rect-samples and its kin accept).
inline bool rect_samples_square(int n) { return rect_side(n) * rect_side(n) == n; }
// A progressive refine of `rect_samples` a point in passes of `pass_samples` (0: off): the step
// of rect_pass_stratum (shading_common.h), step^2 passes, where the pass's side divides the
// grid's and is smaller; else 1 (all the samples at once).
inline int rect_pass_step(int rect_samples, int pass_samples) {
  if (pass_samples <= 0) return 1;
  const int side = rect_side(rect_samples), pass = rect_side(pass_samples);
  return pass < side && side % pass == 0 ? side / pass : 1;
}
// Point ids for light_jitter: view sample i, gather sample g.
inline uint32_t view_point_id(size_t i) { return static_cast<uint32_t>(i) * 2u; }
inline uint32_t gather_point_id(size_t g) { return static_cast<uint32_t>(g) * 2u + 1u; }

// spot_falloff() of shading_common.h for a relight::Light.
float spot_falloff(const Light& light, const Vec3& light_to_point_unit);

}  // namespace relight
