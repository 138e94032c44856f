#pragma once
// `relight view`: the interactive lighting session. A window (ui/window.h) over a Session
// (ui/session.h) and the frame engine (engine/frame_engine.h): the artist's edits change the
// session's rig, the engine relights the frame, the viewport shows it through the display
// transform with the lights' gizmos over it and the panels beside it. Every input is an event,
// so a replayed event file (ui/replay.h) drives the same code under Xvfb in tests.
#include <string>

#include "core/display.h"
#include "engine/frame_engine.h"
#include "engine/levels.h"
#include "scene/scene.h"
#include "transfer/transfer.h"
#include "ui/session.h"

namespace relight::ui {

// The viewport's layout: the panel on the left, the status bar at the bottom; at 1:1 (the
// default, and key "1") the frame's top-left pixel is at window pixel (kFrameLeft, kFrameTop).
inline constexpr int kPanelWidth = 340, kStatusHeight = 26;
inline constexpr int kFrameLeft = kPanelWidth + 8, kFrameTop = 8;

struct ViewOptions {
  std::string device = "auto";  // the frame engine's (auto, gpu, cpu)
  EngineOptions engine;
  // While a light is dragged: frames at this cheaper level (F and M rows cut to a prefix);
  // when it stops, full quality. Ignored where it would cut nothing (a note says so).
  QualityLevel drag_level{64, 64, true, 256, 1, 4};
  bool progressive = true;
  // The GPU path's frames stay on the device: the viewport's pixels (AOV, exposure, OCIO) are
  // made there, the host frame is read back only when asked for (inspector, snapshot, compare).
  // false: every frame read back and displayed on the host (as the CPU path is).
  bool device_display = true;
  // The frames' settings. With relight.rect_pass_samples, full quality's rect lights refine
  // progressively (FrameEngine::refining): the session renders the same rig again, frame after
  // frame, each presented and the events handled between them, until every stratum is in.
  FrameSettings frame;
  DisplayOptions display;
  bool validation = false;  // Vulkan validation layers (messages printed on exit; any fails it)
  std::string replay;       // events file: run them, then exit
  bool stats = false;       // print drag and refined frame times on exit
  int window_width = 0, window_height = 0;  // 0: the frame's size plus the panels
  std::string save_path;    // where "save" writes by default (the scene, or the shot)
};

// Runs the session until the window is closed (or the replay ends). Returns the exit status:
// 0, or 1 when a replayed event failed or validation reported anything.
int run_view(const Scene& scene, const Transfer& transfer, Session& session, const ViewOptions& options);

}  // namespace relight::ui
