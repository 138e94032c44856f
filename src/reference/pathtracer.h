#pragma once
// The reference: an Embree path tracer with the same BRDF and lights as the relighting paths,
// Russian roulette, deterministic for a seed whatever the thread scheduling. Lights are not
// visible to camera or BRDF rays. Two estimators (ReferenceStrategy):
//   pt:    unidirectional. Camera paths with next-event estimation (NEE) of every light at every
//          vertex (each pixel has its own random stream). Light reaching a diffuse surface by way
//          of a glossy one (light -> near-mirror -> floor -> camera) is then found only when a
//          BRDF-sampled ray hits the glossy surface and its NEE falls in the narrow lobe: fireflies.
//   bidir: the camera paths above plus light tracing: per pixel sample one light path (a light
//          picked by power, its emission sampled, continued by BRDF sampling), its surface
//          vertices from the second on connected to the pinhole camera and splatted into the
//          pixel they land in. The two strategies meet on every path of two or more reflections:
//          each full path's contribution is weighted by the power heuristic (Veach 1997) over the
//          area-measure densities the camera strategy (NEE at the last vertex) and the light
//          strategy (connection to the camera) give it, so the weights sum to one and the estimate
//          stays unbiased. Rect lights are also met by the camera paths' BRDF-sampled rays, a
//          third strategy in the same weights. Light after one reflection is the camera paths'
//          alone (NEE, and those rays). bidir.h has the details.
// The environment, if any, is reached both ways by camera paths only: at every surface vertex one
// direction sampled from its map (EnvSampler, shadow ray) and the BRDF-sampled ray that escapes,
// the two combined by multiple importance sampling (power heuristic); camera rays see it directly.
// Light tracing does not start from the environment, so environment paths are the same in both.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"

#include "core/image.h"
#include "scene/env_sampling.h"
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

// The estimator of a reference (see above): "pt" or "bidir" on the command line and in the header.
enum class ReferenceStrategy { PathTracing, Bidirectional };
const char* strategy_name(ReferenceStrategy strategy);
// "pt" or "bidir"; anything else throws Error naming `what` (e.g. "--strategy").
ReferenceStrategy parse_strategy(const std::string& name, const std::string& what);

struct ReferenceOptions {
  int spp = 64;
  // Render only the pixel samples [first_sample, spp) (their mean): a continuation of an
  // earlier render of samples [0, first_sample) with the same seed, which `relight reference
  // --resume` weights in. The low-discrepancy points go on where the earlier render stopped;
  // the random stream of a continuation is its own (seeded by first_sample), so the two halves
  // are independent and together are one (first_sample + n)-spp estimate.
  int first_sample = 0;
  uint64_t seed = 0;
  int max_bounces = 64;  // surface interactions after the first; RR usually stops far earlier
  bool progress = true;
  // Next-event estimation of the environment (with MIS). false: the environment is reached by
  // BRDF sampling alone, unweighted (the tests' comparison; a bright sun then barely converges).
  bool environment_nee = true;
  ReferenceStrategy strategy = ReferenceStrategy::PathTracing;
  // The transfer's model of light instead of the scene's (pt only; a diagnostic): a vertex after
  // the first reflects as a gather sample's stand-in does (f = E(mu_i) E(mu_o) / (pi E-bar): the
  // BRDF's directional albedo towards the light side, spread over the outgoing directions by
  // standin_spread, docs/DESIGN.md "Gather samples' reflectance"), except along a specular chain: a vertex reached
  // through the specular lobe of a near-mirror (roughness below `standin_chain_roughness`, at
  // most kMaxChainDepth of them) keeps its BRDF, as a chain's end does. What relighting can
  // represent at best; the difference to the full reference is what its gather samples cannot
  // carry (docs/DESIGN.md "What the gather samples cannot carry").
  bool standins = false;
  float standin_chain_roughness = 0.06f;
};

struct RadianceSample {
  Vec3 direct;    // light that reached the camera after one reflection (or env seen directly)
  Vec3 indirect;  // everything after two or more reflections
  Vec3 environment;  // the environment's part of direct + indirect (the env.R/G/B AOV)
  bool hit = false;
  // First-hit AOVs (zero on a miss).
  Vec3 albedo, normal;
  float depth = 0;  // along the camera's forward axis
};

// A reference image's channels: render_channels(), then env.R/G/B (the environment's share of
// beauty, as a relit frame's) when the scene has an environment.
std::vector<std::string> reference_channels(const Scene& scene);

class PathTracer {
 public:
  PathTracer(const RayTracer& rt, const ReferenceOptions& options);
  ~PathTracer();
  // One unidirectional path along `ray` (the pt estimator's sample, whatever the strategy).
  // `sample` (with `offsets`) picks low-discrepancy points for the first reflection and the first
  // light samples, so a pixel's paths stratify them; sample < 0: all random.
  RadianceSample radiance(const Ray& ray, Rng& rng, int sample = -1, Vec2 bounce_offset = {},
                          Vec2 light_offset = {}) const;
  // The whole film with the options' strategy, tiles (and for bidir, fixed chunks of light
  // paths) in parallel. Channels: reference_channels(scene).
  Image render() const;
  uint64_t rays_traced() const { return rays_; }

  struct LightTracer;  // bidir's light paths and their weights (bidir.cpp)

 private:
  // radiance(), its NEE contributions weighted against light tracing when `lt` is not null.
  RadianceSample camera_path(const Ray& ray, Rng& rng, int sample, Vec2 bounce_offset, Vec2 light_offset,
                             const LightTracer* lt) const;
  // One environment sample at a surface point, shadowed, MIS-weighted against BRDF sampling
  // unless `brdf_too` is false (the path ends there: no BRDF ray follows).
  // ReferenceOptions::standins: environment NEE at a stand-in (MIS against cosine sampling),
  // and a stand-in's continuation (cosine-weighted; weight E(n.wi)).
  Vec3 environment_nee_standin(const SurfacePoint& sp, const Brdf& brdf, float u0, float u1, bool brdf_too,
                               uint64_t& rays) const;
  static BrdfSample standin_sample(const Brdf& brdf, const Vec3& n, float u1, float u2);
  Vec3 environment_nee(const SurfacePoint& sp, const Vec3& wo, const Brdf& brdf, float u0,
                       float u1, bool brdf_too, uint64_t& rays) const;

  const RayTracer& rt_;
  ReferenceOptions opt_;
  std::optional<EnvSampler> env_;  // built once, when the scene has a (non-black) environment
  std::unique_ptr<LightTracer> lt_;  // bidir only
  mutable std::atomic<uint64_t> rays_{0};
};

}  // namespace relight
