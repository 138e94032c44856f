#pragma once
// Precompute: view samples, gather samples, then the rows of F and M by Embree path tracing,
// each row wavelet-transformed and truncated to its K most important coefficients.
// Every row has its own random stream (seeded by the row's identity), so any slice of rows
// computes exactly what the one-shot precompute computes for them.
#include <string>

#include "scene/raytracer.h"
#include "transfer/transfer.h"

namespace relight {

// One F row's receivers: sub-samples of one pixel that share a row.
struct PixelGroup {
  uint32_t pixel = 0;
  uint32_t channels = 1;  // 1: diffuse, albedo factored out; 3: RGB (glossy or mixed)
  Vec3 multiplier;
  std::vector<uint32_t> samples;  // view sample indices
};
// Deterministic from the view samples: per pixel, its diffuse sub-samples that share one
// albedo form a scalar row; every other hit sub-sample goes into one RGB row.
std::vector<PixelGroup> make_pixel_groups(const ViewSamples& view);

struct PrecomputeStats {
  double seconds_samples = 0, seconds_f = 0, seconds_m = 0, seconds_env = 0;
  uint64_t rays_f = 0, rays_m = 0, rays_env = 0;
};

// Rows [row_begin, row_end) of F, then M, then (env.order > 0) the environment's pixels;
// row_end = UINT32_MAX for all.
Transfer precompute(const RayTracer& rt, const PrecomputeSettings& settings, uint32_t row_begin,
                    uint32_t row_end, bool progress, PrecomputeStats* stats = nullptr, const EnvSettings& env = {});

}  // namespace relight
