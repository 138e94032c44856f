#include "app/view_cmd.h"

#include <cstdio>
#include <memory>

#include "app/common.h"
#include "core/error.h"
#include "scene/shading.h"
#include "scene/shot.h"
#include "transfer/coarse_grid.h"
#include "ui/session.h"
#include "ui/view.h"
#include "ui/window.h"

namespace relight {

Command add_view_command(CLI::App& app, const GlobalOptions&) {
  auto args = std::make_shared<ViewArgs>();
  ViewArgs& a = *args;
  auto* v = app.add_subcommand("view", "The interactive lighting session: a window where the lights are moved and "
                                       "edited and the relit frame follows (needs a display; see README)");
  v->add_option("input", a.input, "Scene (.json, .gltf, .glb) or shot file")->required();
  v->add_option("--transfer", a.transfer, "Transfer file (scenes: required; shots: overrides the shot's)");
  v->add_option("--device", a.device, "auto, gpu or cpu: where frames are relit (the window is Vulkan either way)")
      ->capture_default_str();
  v->add_option("--gpu-shadows", a.gpu_shadows, "auto, maps or rays (GPU path)")->capture_default_str();
  v->add_option("--shadow-map-size", a.shadow_map_size, "Shadow-map texels per side (GPU path)")
      ->check(CLI::Range(kMinShadowMapSize, kMaxShadowMapSize))
      ->capture_default_str();
  v->add_option("--frame", a.frame, "Shots: the frame to open at (default: the shot's first)");
  v->add_option("--replay", a.replay, "Run the events of this file (README: the replay format), then exit");
  v->add_option("--save", a.save, "Where saving writes (default: the scene file, or the shot file for a shot)");
  v->add_option("--window", a.window, "Window size WxH (default: the frame and the panels)");
  auto* dc = v->add_option("--drag-coeffs", a.drag_coeffs,
                           "While a light is dragged, frames keep this many of each F and M row's most important "
                           "coefficients (0: all); full quality once the drag stops")
                ->check(CLI::Range(0, 1 << 20))
                ->capture_default_str();
  auto* dr = v->add_option("--drag-rate", a.drag_rate, "The dragging level's shading rate: pixel (once a pixel) or sample")
                ->check(CLI::IsMember({"pixel", "sample"}))
                ->capture_default_str();
  auto* dm = v->add_option("--drag-shadow-map-size", a.drag_map_size,
                           "The dragging level's shadow maps (GPU path; at most --shadow-map-size)")
                ->check(CLI::Range(kMinShadowMapSize, kMaxShadowMapSize))
                ->capture_default_str();
  auto* dg = v->add_option("--drag-grid", a.drag_grid,
                           "The dragging level's indirect light on cells of GxG pixels, upsampled with the view "
                           "samples' depth and normals (1: per pixel)")
                ->check(CLI::Range(1, kMaxCoarseGrid))
                ->capture_default_str();
  auto* drs = v->add_option("--drag-rect-samples", a.drag_rect_samples,
                             "The dragging level's shadow samples a point of each rect light, at most (a square; "
                             "full quality, 16, once the drag stops)")
                  ->check(CLI::Range(1, kMaxRectSamples))
                  ->check(rect_samples_square_check())
                  ->capture_default_str();
  auto* rrs = v->add_option("--refine-rect-samples", a.refine_rect_samples,
                             "Full quality's rect lights refine progressively: each frame adds this many shadow "
                             "samples a point of a rect light that changed (a square whose side divides the full "
                             "count's, 16: 1, 4; else all at once), every frame presented; 0: all at once")
                  ->check(CLI::Range(0, kMaxRectSamples))
                  ->check(rect_samples_square_check(true))
                  ->capture_default_str();
  v->add_flag("--no-progressive", a.no_progressive, "Every frame at full quality, dragging or not")
      ->excludes(rrs)
      ->excludes(drs)
      ->excludes(dg)
      ->excludes(dc)
      ->excludes(dr)
      ->excludes(dm);
  v->add_flag("--host-display", a.host_display,
              "GPU path: read every frame back and make the viewport's pixels on the host (default: on the device)");
  v->add_flag("--stats", a.stats, "On exit, print the dragging and refined frame times (median ms and fps)");
  v->add_flag("--validation", a.validation, "Vulkan validation layers on (any message fails the run)");
  v->add_option("--ocio", a.display.config, "OCIO config (default: $OCIO, else relight's built-in config)");
  v->add_option("--display", a.display.display, "OCIO display (default: the config's)");
  v->add_option("--view", a.display.view, "OCIO view (default: the display's)");
  return {v, [args] { return cmd_view(*args); }};
}

int cmd_view(const ViewArgs& a) {
  ui::ViewOptions o;
  o.device = a.device;
  o.engine.technique = gpu::parse_shadow_technique(a.gpu_shadows);
  o.engine.map_size = a.shadow_map_size;
  o.display = a.display;
  o.validation = a.validation;
  o.replay = a.replay;
  o.stats = a.stats;
  o.device_display = !a.host_display;
  o.progressive = !a.no_progressive;
  o.frame.relight.rect_pass_samples = a.no_progressive ? 0 : a.refine_rect_samples;
  o.drag_level = {a.drag_coeffs, a.drag_coeffs, a.drag_rate == "pixel", a.drag_map_size, a.drag_grid,
                  a.drag_rect_samples};
  if (!a.window.empty()) {
    int w = 0, h = 0;
    char x = 0;
    if (std::sscanf(a.window.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 64 || h < 64 || w > 16384 || h > 16384)
      fail("", "--window", "'" + a.window + "' is not a size WxH (each 64-16384)");
    o.window_width = w, o.window_height = h;
  }
  if (a.device != "auto" && a.device != "gpu" && a.device != "cpu")
    fail("", "--device", "'" + a.device + "' is not one of auto, gpu, cpu");
  Display check(a.display);  // a bad display fails before the window opens
  std::string why;
  if (!ui::Window::available(&why))
    fail("", "", "no display for a window (" + why + "): use `relight render` for frames without one");

  const bool shot_file = is_shot_file(a.input);
  std::optional<Shot> shot;
  std::string scene_path = a.input, transfer = a.transfer;
  if (shot_file) {
    shot = load_shot(a.input);
    scene_path = shot->scene.string();
    if (transfer.empty()) transfer = shot->transfer.string();
    if (transfer.empty()) fail(shot->source, "transfer", "missing (give it in the shot or with --transfer)");
    // The shot's display settings where the command line gave none.
    const bool display_given = !a.display.config.empty() || !a.display.display.empty() || !a.display.view.empty();
    if (!display_given && shot->display) o.display = *shot->display;
  } else {
    if (transfer.empty()) fail(a.input, "", "--transfer is required when viewing a scene");
    if (a.frame != INT_MIN) fail(a.input, "--frame", "is for shot files; this is a scene");
  }
  Scene scene = load_scene(scene_path, relight_film(transfer, 0, 0));
  Transfer t = load_checked_transfer(transfer, scene, 0, 0);
  std::unique_ptr<ui::Session> session;
  if (shot) {
    const int frame = a.frame == INT_MIN ? shot->first : a.frame;
    session = std::make_unique<ui::Session>(*shot, scene, frame);
    o.save_path = a.save.empty() ? shot->source : a.save;
  } else {
    session = std::make_unique<ui::Session>(scene);
    o.save_path = a.save.empty() ? scene.source : a.save;
  }
  return ui::run_view(scene, t, *session, o);
}

}  // namespace relight
