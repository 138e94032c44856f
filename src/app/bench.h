#pragma once
// `relight bench`: frame timings with moving lights, per stage, GPU and CPU, against the
// bandwidth bound.
#include <string>
#include <vector>

#include "app/common.h"
#include "engine/levels.h"

#include "scene/scene.h"
#include "scene/shading.h"
#include "transfer/transfer.h"

namespace relight {

struct BenchOptions {
  int frames = 20;
  int cpu_frames = 5;
  int lights = 4;
  int moving = 0;  // of the lights, how many move every frame (0: all); the others stay put
  bool gpu = true, cpu = true;
  std::string gpu_shadows = "auto";  // auto, maps, rays
  std::string gpu_loads = "auto";    // auto, storage, texels (gpu::Loads)
  std::string shading_rate = "sample";  // sample, pixel (ShadingRate)
  uint32_t shadow_map_size = kDefaultShadowMapSize;  // GPU shadow maps: texels per side
  std::string map_lookups = "surface";  // surface, sample (GpuFrameOptions::surface_lookups)
  std::string f_values = "half";        // half, snorm8 (gpu::FValues: the F tiles' values)
  std::string json;  // also write every figure to this JSON file
  // --interactive: the session's quality levels instead (each level's frame time with `moving`
  // lights dragged, and its error against the full-quality frame of the same rig).
  bool interactive = false;
  std::vector<QualityLevel> levels;  // the cheaper levels (empty: kDefaultInteractiveLevels)
  // --interactive: write each cheaper level's last frame, and the full-quality frame of the same
  // rig, as EXRs into this folder (to look at what a level costs: level<i>-<device>.exr and
  // level<i>-<device>-full.exr); empty: none.
  std::string level_images;
};

// The ladder `bench --interactive` measures when no --level is given, most expensive first
// (those that cut nothing for the transfer at hand are left out, with a note).
extern const std::vector<QualityLevel> kDefaultInteractiveLevels;

// `relight bench --interactive`: see bench.cpp.
int run_interactive_bench(const Scene& scene, const Transfer& transfer, const BenchOptions& options);

// Prints per-frame and per-stage timings; see bench.cpp.
int run_bench(const Scene& scene, Transfer& transfer, const BenchOptions& options);

Command add_bench_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
