#pragma once
// Gather samples: points spread over every surface with density proportional to area and
// blue-noise spacing (weighted sample elimination, Yuksel 2015), each standing for the
// surface area nearest to it; ordered by a binary hierarchy over position and normal, the
// tree on which the transfer's Haar basis is built.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

struct GatherSample {
  Vec3 p;          // world position on the surface
  Vec3 n;          // unit shading normal (front side by winding: gather samples are one-sided)
  float area = 0;  // surface area this sample stands for (scene units^2); they sum to the total
  uint32_t prim = 0;
  // The surface's BRDF at p. A gather sample reflects as a Lambertian stand-in of albedo
  // directional_albedo(brdf, mu) at each incidence mu (scene/shading_common.h).
  Brdf brdf;
};
static_assert(sizeof(GatherSample) == 68);

// Node of the hierarchy. Samples [first, first + count) lie under it; leaves hold one sample.
// Node 0 is the root; children are -1 for leaves. Every internal node has two children.
struct GatherNode {
  uint32_t first = 0, count = 0;
  int32_t left = -1, right = -1;
  bool leaf() const { return left < 0; }
};
static_assert(sizeof(GatherNode) == 16);

struct GatherSamples {
  std::vector<GatherSample> samples;  // in hierarchy (leaf) order
  std::vector<GatherNode> nodes;
  float spacing = 0;  // target Poisson-disk radius r_max of the elimination
  double total_area() const;
};

struct GatherOptions {
  int count = 16384;          // N
  int oversampling = 6;       // elimination candidates per kept sample
  int area_probes = 128;      // area-estimation points per kept sample
  uint64_t seed = 0;
};

GatherSamples make_gather_samples(const RayTracer& rt, const GatherOptions& options);

void save_gather_samples(const std::filesystem::path& path, const GatherSamples& gs);
GatherSamples load_gather_samples(const std::filesystem::path& path);
// ASCII PLY with position, normal, colour (the stand-in's hemispherical albedo) and area, for inspection in any viewer.
void write_gather_ply(const std::filesystem::path& path, const GatherSamples& gs);

}  // namespace relight
