#pragma once
// The reference: an Embree unidirectional path tracer with next-event estimation for every
// light, the same BRDF and lights as the relighting paths, Russian roulette, deterministic for
// a seed (each pixel has its own random stream). Lights are not visible to camera or BRDF rays
// (so every light's contribution is by next-event estimation, as in the relighting method).
// The environment, if any, is reached both ways: at every surface vertex one direction sampled
// from its map (EnvSampler, shadow ray) and the BRDF-sampled ray that escapes, the two combined
// by multiple importance sampling (power heuristic, Veach 1997); camera rays see it directly.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"

#include "core/image.h"
#include "scene/env_sampling.h"
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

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
  // One path along `ray`. `sample` (with `offsets`) picks low-discrepancy points for the first
  // reflection and the first light samples, so a pixel's paths stratify them; sample < 0: all
  // random.
  RadianceSample radiance(const Ray& ray, Rng& rng, int sample = -1, Vec2 bounce_offset = {},
                          Vec2 light_offset = {}) const;
  // The whole film, tiles in parallel. Channels: reference_channels(scene).
  Image render() const;
  uint64_t rays_traced() const { return rays_; }

 private:
  // One environment sample at a surface point, shadowed, MIS-weighted against BRDF sampling
  // unless `brdf_too` is false (the path ends there: no BRDF ray follows).
  Vec3 environment_nee(const SurfacePoint& sp, const Vec3& wo, const Brdf& brdf, float u0,
                       float u1, bool brdf_too, uint64_t& rays) const;

  const RayTracer& rt_;
  ReferenceOptions opt_;
  std::optional<EnvSampler> env_;  // built once, when the scene has a (non-black) environment
  mutable std::atomic<uint64_t> rays_{0};
};

}  // namespace relight
