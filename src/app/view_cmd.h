#pragma once
// `relight view`: the interactive lighting session (src/ui) on a scene or a shot.
#include <CLI/CLI.hpp>

#include <climits>
#include <cstdint>
#include <string>

#include "app/common.h"
#include "core/display.h"
#include "scene/shading.h"

namespace relight {

struct ViewArgs {
  std::string input;     // a scene, or a shot file
  std::string transfer;  // scenes: required; shots: overrides the shot's
  std::string device = "auto";
  std::string gpu_shadows = "auto";
  uint32_t shadow_map_size = kDefaultShadowMapSize;
  int frame = INT_MIN;   // shots: the frame to open at (default: the first)
  std::string replay;    // events file (README, "relight view")
  std::string save;      // where saving writes (default: the scene, or the shot)
  std::string window;    // "WxH"
  int drag_coeffs = 64;  // F and M coefficients a row while a light is dragged (0: all of them)
  bool no_progressive = false;  // every frame at full quality
  std::string drag_rate = "pixel";  // the dragging level's shading rate: pixel or sample
  uint32_t drag_map_size = 256;     // the dragging level's shadow maps (texels a side)
  int drag_grid = 2;                // the dragging level's indirect on GxG-pixel cells (1: per pixel)
  int drag_rect_samples = 4;        // the dragging level's rect-light shadow samples a point (at most)
  int refine_rect_samples = 4;      // full quality's rect samples come in this many a frame (0: at once)
  bool stats = false, validation = false, host_display = false;
  DisplayOptions display;
};

// Registers `view` on `app` (main runs it when given).
Command add_view_command(CLI::App& app, const GlobalOptions& global);
int cmd_view(const ViewArgs& args);

}  // namespace relight
