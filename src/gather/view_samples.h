#pragma once
// View samples: the deep framebuffer. For every pixel S stratified sub-samples, each the
// primary hit of a camera ray with everything later stages need to shade it for a fixed view.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/image.h"
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

// Plain data, saved as is (little-endian, 104 bytes). World space, unit vectors.
struct ViewSample {
  Vec3 p;           // hit position
  Vec3 ng;          // geometric normal, facing the camera
  Vec3 ns;          // shading normal, in ng's hemisphere
  Vec3 wo;          // unit direction from p towards the camera
  Vec3 diffuse;     // Brdf::diffuse
  Vec3 f0;          // Brdf::f0
  float f90 = 0;    // Brdf::f90
  float spec_d = 0; // Brdf::spec_d
  float alpha = 1;  // Brdf::alpha for direct light: the lobe filtered by the pixel (make_view_samples)
  uint32_t prim = UINT32_MAX;  // triangle index in the Scene; UINT32_MAX for background
  Vec3 albedo;      // base colour (the albedo AOV)
  float depth = 0;  // along the camera's forward axis
  float surface_alpha = 1;  // the surface's own GGX alpha (what F's and the environment's paths sample)
  bool background() const { return prim == UINT32_MAX; }
  // The BRDF that shades direct light (small lights' highlights anti-aliased by the filtered lobe).
  Brdf brdf() const { return Brdf{diffuse, f0, f90, spec_d, alpha}; }
  // The surface's BRDF: the paths of F and of the environment's transfer sample it (their many
  // directions over the pixel's sub-samples resolve the footprint themselves).
  Brdf surface_brdf() const { return Brdf{diffuse, f0, f90, spec_d, surface_alpha}; }
};
static_assert(sizeof(ViewSample) == 108);

struct ViewSamples {
  int width = 0, height = 0, spp = 0;  // sample (x, y, s) at index (y * width + x) * spp + s
  std::vector<ViewSample> samples;
  // The film positions used (pixel units), same indexing; kept so results are reproducible.
  std::vector<Vec2> film;
  size_t background_count() const;
};

// The shaded points of a frame at a ShadingRate (scene/shading.h), pixel by pixel: pixel p's
// are [first[p], first[p + 1]); point k is view sample sample[k] (never background), standing
// for weight[k] of the pixel's S sub-samples (its direct light: sum of weight * radiance, / S).
// The points come in surfaces, each a pixel's points on one triangle, consecutive (at the
// sample rate a pixel's points are ordered by the triangle, in the order their triangles first
// appear; at the pixel rate each point is a surface): surface g's points are
// [surface_first[g], surface_first[g + 1]). The GPU looks up shadow maps once per surface.
struct ShadingPoints {
  std::vector<uint32_t> sample;
  std::vector<float> weight;
  std::vector<uint32_t> first;
  std::vector<uint32_t> surface_first;
  size_t size() const { return sample.size(); }
  size_t surfaces() const { return surface_first.empty() ? 0 : surface_first.size() - 1; }
};
ShadingPoints shading_points(const ViewSamples& vs, ShadingRate rate);

// S = spp sub-samples per pixel, R2-stratified within the pixel with a per-pixel rotation
// from `seed`.
ViewSamples make_view_samples(const RayTracer& rt, int spp, uint64_t seed);

// The light-independent AOVs of every relit frame, averaged over each pixel's sub-samples:
// A (coverage), albedo, N, Z in render_channels() layout; the light channels are zero.
Image first_hit_image(const ViewSamples& vs);

void save_view_samples(const std::filesystem::path& path, const ViewSamples& vs);
ViewSamples load_view_samples(const std::filesystem::path& path);

}  // namespace relight
