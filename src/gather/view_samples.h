#pragma once
// View samples: the deep framebuffer. For every pixel S stratified sub-samples, each the
// primary hit of a camera ray with everything later stages need to shade it for a fixed view.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/fileio.h"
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

// Specular chains (docs/DESIGN.md "Specular chains"): a sub-sample on a near-specular surface
// (GGX alpha below chain_roughness^2, with a specular lobe) sees the room through its lobe
// sharply, not through the gather samples' kernel. Its specular lobe is sampled once (GGX
// visible normals) and followed to the surface it reflects, the chain's end: a view sample of its
// own whose BRDF is that surface's times the lobe's throughput F G2 / G1 (its diffuse and f0
// per channel, f90 by the throughput's luminance), looking back along the chain. Every frame
// the ends are shaded like view samples (their direct light is the pixel's indirect: light that
// reached the camera by way of a reflection), and F gathers at them (their indirect), while the
// chained sub-sample's own F gathers its diffuse layer only; its direct light keeps the whole
// BRDF (the small lights' highlights: nothing but next-event estimation finds a delta light).
// An end that is itself near-specular is continued in turn, up to kMaxChainDepth reflections
// (near_specular and the constants: scene/shading.h, shared with the reference's stand-in mode).

// Dense samples (docs/DESIGN.md "Highlights smaller than a pixel"): a pixel where the lobe
// filtered over its sub-samples (ViewSample::alpha) is wider than the surface's own by more than
// alpha'^2 / alpha^2 = kDenseRatio gets S alpha'^2 / alpha^2 more camera rays (at least 2 S, at
// most kMaxDenseSamples), shaded for its direct light at the sample rate in place of its S
// sub-samples, each with its lobe filtered over twice its share of the pixel only. So a small
// light's highlight on a curved near-mirror lands in the pixels that see it, not spread by the
// filter to their neighbours. F and the environment keep the S sub-samples.
// In all at most kDenseBudget times the primary samples (memory: a frame that is mostly curved
// near-mirror scales its pixels' counts down, each keeping at least 2 S).
inline constexpr float kDenseRatio = 2.0f;
inline constexpr int kMaxDenseSamples = 64;
inline constexpr double kDenseBudget = 2.0;

struct ViewSamples {
  int width = 0, height = 0, spp = 0;  // sample (x, y, s) at index (y * width + x) * spp + s
  // The primary samples (width * height * spp, indexed as above), then the chains' ends.
  std::vector<ViewSample> samples;
  // The film positions of the primary samples (pixel units); kept so results are reproducible.
  std::vector<Vec2> film;
  // Chain end k is samples[primaries() + k]; it continues the specular lobe of sample
  // chain_source[k] (a primary, or an earlier end: a lower index).
  std::vector<uint32_t> chain_source;
  // Dense sample k is samples[primaries() + chains() + k], of pixel dense_pixel[k] (ascending).
  std::vector<uint32_t> dense_pixel;
  size_t primaries() const { return static_cast<size_t>(width) * height * spp; }
  size_t chains() const { return chain_source.size(); }
  size_t dense() const { return dense_pixel.size(); }
  size_t background_count() const;
  // Per chain end, the pixel it belongs to (its primary's).
  std::vector<uint32_t> chain_pixels() const;
  // The chains' ends by pixel: pixel p's are the samples end[first[p]] .. end[first[p + 1] - 1]
  // (sample indices, in their order).
  struct ChainIndex {
    std::vector<uint32_t> first, end;
  };
  ChainIndex chains_by_pixel() const;
  // Per sample, 1 where a chain carries its specular lobe (F gathers its diffuse layer only).
  std::vector<uint8_t> continued() const;
  // Throws Error naming `file` where the chains and dense samples do not fit the samples (sizes,
  // sources, pixels).
  void check_chains(const std::string& file) const;
};

// The shaded points of a frame at a ShadingRate (scene/shading.h), pixel by pixel: pixel p's
// are [first[p], first[p + 1]); point k is view sample sample[k] (never background), standing
// for weight[k] of the pixel's S sub-samples (its direct light: sum of weight * radiance, / S).
// The points come in surfaces, each a pixel's points on one triangle, consecutive (at the
// sample rate a pixel's points are ordered by the triangle, in the order their triangles first
// appear; at the pixel rate each point is a surface): surface g's points are
// [surface_first[g], surface_first[g + 1]). The GPU looks up shadow maps once per surface.
// At the sample rate a pixel with dense samples has those as its points, each standing for S / n
// sub-samples (its weight), in place of its S sub-samples. The chains' ends come after every
// primary point, pixel by pixel in the same way: pixel p's are [chain_first[p], chain_first[p + 1])
// (chain_first[0] = first[pixels]); their direct light is the pixel's indirect.
struct ShadingPoints {
  std::vector<uint32_t> sample;
  std::vector<float> weight;
  std::vector<uint32_t> first;
  std::vector<uint32_t> chain_first;
  std::vector<uint32_t> surface_first;
  size_t size() const { return sample.size(); }
  size_t surfaces() const { return surface_first.empty() ? 0 : surface_first.size() - 1; }
};
ShadingPoints shading_points(const ViewSamples& vs, ShadingRate rate);

// S = spp sub-samples per pixel, R2-stratified within the pixel with a per-pixel rotation
// from `seed`; specular chains from surfaces with roughness below `chain_roughness` (0: none).
ViewSamples make_view_samples(const RayTracer& rt, int spp, uint64_t seed, float chain_roughness = 0);

// The light-independent AOVs of every relit frame, averaged over each pixel's sub-samples:
// A (coverage), albedo, N, Z in render_channels() layout; the light channels are zero.
Image first_hit_image(const ViewSamples& vs);

// The view samples as the sample file and the transfer file's view section hold them (width,
// height, spp, samples, film, chain sources, dense pixels); get_view_samples checks them
// (film size, chains, dense samples), failing naming `file`.
void put_view_samples(ByteWriter& w, const ViewSamples& vs);
ViewSamples get_view_samples(ByteReader& r, const std::string& file);

void save_view_samples(const std::filesystem::path& path, const ViewSamples& vs);
ViewSamples load_view_samples(const std::filesystem::path& path);

}  // namespace relight
