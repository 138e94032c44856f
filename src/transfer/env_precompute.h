#pragma once
// The environment's transfer (EnvTransfer, transfer/transfer.h) by Embree path tracing from the
// view samples: each path leaves a view sample by sampling its BRDF (towards the fixed camera),
// bounces on by BRDF sampling with Russian roulette, and where it escapes adds its throughput
// times the SH basis at the escape direction to the pixel's vector (docs/DESIGN.md,
// "Environment lighting"). Every pixel has its own random stream, so a slice computes exactly
// what the whole precompute computes for its pixels.
#include <cstdint>

#include "scene/raytracer.h"
#include "transfer/transfer.h"

namespace relight {

// Pixels [pixel_begin, pixel_end) of `view` (made for rt's scene). `env.bounces` < 0 takes
// `bounces`. Throws Error for an order outside 1 … 16 or paths < 1. `rays`: traced, added.
EnvTransfer precompute_env(const RayTracer& rt, const ViewSamples& view, const EnvSettings& env, int bounces,
                           uint32_t seed, uint32_t pixel_begin, uint32_t pixel_end, bool progress,
                           uint64_t* rays = nullptr);

}  // namespace relight
