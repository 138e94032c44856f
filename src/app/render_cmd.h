#pragma once
// `relight render`: one frame of a scene, or every frame of a shot, from a transfer file.
#include <string>

#include "app/common.h"
#include "env/env_lighting.h"
#include "scene/shading.h"
#include "transfer/relight_cpu.h"

namespace relight {

struct RenderArgs {
  std::string input;     // a scene, or a shot file (a JSON file whose top level names a scene)
  std::string transfer;  // scenes: required; shots: overrides the shot's
  std::string output;    // scenes: required; shots: overrides the shot's pattern (needs '#')
  std::string device = "auto";
  std::string gpu_shadows = "auto";  // auto, maps, rays (GPU path)
  RelightOptions relight;
  bool shading_rate_given = false;  // --shading-rate was given (it overrides a shot's shadingRate)
  uint32_t shadow_map_size = kDefaultShadowMapSize;  // GPU shadow maps (GpuFrameOptions::map_size)
  bool shadow_map_size_given = false;  // --shadow-map-size was given (it overrides a shot's shadowMapSize)
  bool surface_lookups = true;  // --map-lookups surface (GpuFrameOptions::surface_lookups); sample: false
  int coeffs = 0, coeffs_m = 0;
  bool shadows = true, stats = false, quiet = false;
  EnvMode env_mode = EnvMode::Prt;  // --env-mode: PRT, or the unshadowed irradiance preview
  ImageOptions io;
  // Shots only.
  std::string frames;          // "1-48", "1-48x2", "1,5,9" (frames_given); else the shot's whole range
  bool frames_given = false;   // --frames was given (an empty one is an error, not the whole range)
  bool force = false;          // re-render frames that are already complete
  bool progress_json = false;  // one JSON object per event on stdout, for farm managers
};

// Exit status: 0 when every frame was written (or already complete), 1 when any failed.
int cmd_render(const RenderArgs& args);

Command add_render_command(CLI::App& app, const GlobalOptions& global);

}  // namespace relight
