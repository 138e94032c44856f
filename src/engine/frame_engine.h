#pragma once
// The frame engine: the one relighting object that `render`, shots, `bench` and `view` drive.
// It owns the device choice (GPU through Vulkan, else the CPU reference path), the relighter
// (whose light cache keeps unchanged lights' shadowed contributions between frames) and the
// frame's storage; a caller hands it the frame's lights and settings and gets the frame.
//
// Quality levels (progressive refinement) are a property of the engine, not of a window:
// a frame is made at a level; the interactive session asks for a cheap level while a light is
// dragged and for full quality when idle (docs/DESIGN.md, "The session").
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"
#include "gpu/relighter_gpu.h"
#include "scene/scene.h"
#include "scene/shading.h"
#include "transfer/relight_cpu.h"
#include "transfer/transfer.h"
#include "env/env_lighting.h"

namespace relight {

class RayTracer;

// What the relighter is built with (the device: choose_device, then FrameEngine's `use_gpu`).
struct EngineOptions {
  gpu::ShadowTechnique technique = gpu::ShadowTechnique::Auto;  // GPU path
  uint32_t map_size = kDefaultShadowMapSize;                     // GPU shadow maps
  bool surface_lookups = true;                                   // GpuFrameOptions::surface_lookups
  ShadingRate rate = ShadingRate::Sample;                        // fixed for the engine's life
  gpu::FValues f_values = gpu::FValues::Half;                    // GPU path: the F tiles' values
  // Rect lights' shadow samples a point, at most (0: as each frame asks, FrameSettings): a
  // quality level's cap (QualityLevel::rect_samples).
  int max_rect_samples = 0;
};

// What a frame depends on besides its lights.
struct FrameSettings {
  RelightOptions relight;  // rect samples, multibounce, exposure (shading_rate: EngineOptions)
  bool shadows = true;     // false: no light casts shadows
  // The environment (where the engine has one: has_environment()): its look this frame; none:
  // the scene's (its intensity and rotation). The frame's exposure (relight.exposure) applies
  // to it too.
  std::optional<EnvLook> env;
  // PRT (the transfer's environment part) or the irradiance preview (needs no precompute).
  EnvMode env_mode = EnvMode::Prt;
};

// A frame's per-stage times as numbers (for benchmarks; `stats` gives them as text).
struct FrameTimings {
  std::vector<std::pair<std::string, double>> gpu;  // GPU path: (stage, ms) from GPU timestamps
  RelightStats cpu;                                  // CPU path: its stages (seconds) and counts
  double env_ms = 0;  // the environment's part (PRT or the preview, and adding it), host wall time
};

// `device`: auto, gpu or cpu (else an Error naming --device); `lights`: the most lit lights of
// any frame to render (GpuRelighter::lit_lights), `source` the file they come from. Past the
// GPU path's light limit auto takes the CPU path (with a note on stderr) and gpu is refused;
// auto without a usable Vulkan device takes the CPU path with a note. True: the GPU path.
bool choose_device(const std::string& device, uint32_t lights, const std::string& source);

class FrameEngine {
 public:
  // Builds the relighter once. `use_gpu` (choose_device's answer): on `shared` when given (a
  // context the caller owns, e.g. the window's, which must outlive the engine), else on a
  // context of its own. (`shared` is not used on the CPU path.)
  FrameEngine(const Scene& scene, const Transfer& transfer, bool use_gpu, const EngineOptions& options,
              gpu::Context* shared = nullptr);
  ~FrameEngine();
  FrameEngine(const FrameEngine&) = delete;
  FrameEngine& operator=(const FrameEngine&) = delete;

  const gpu::Context* context() const;  // null on the CPU path
  bool on_gpu() const;
  const std::string& where() const;  // "gpu: <device name>" or "cpu"
  double setup_seconds() const;      // building the relighter (uploads included)
  const EngineOptions& options() const;
  // The view points whose direct light a frame shades (at the engine's shading rate).
  size_t view_points() const;
  // A progressive refine (FrameSettings::relight.rect_pass_samples): the last frame left rect
  // lights with strata to accumulate; the same lights and settings again shade the next pass,
  // and the frame once this is false is the one shaded at once, to rounding. Either path.
  bool refining() const;
  // The GPU relighter (null on the CPU path), for what a benchmark reports of the last frame
  // (lights re-shadowed, shadow-map triangles and texels, the transfer's layout).
  const gpu::GpuRelighter* gpu_relighter() const;
  // The CPU path's relighter (null on the GPU path).
  const CpuRelighter* cpu_relighter() const;
  // Whether frames add environment PRT: the scene has an environment and the transfer its
  // environment part. Then beauty = direct + indirect + env and the frame has env.R, env.G,
  // env.B after render_channels() (made on the host on either path, from the read-back frame).
  bool has_environment() const;
  // Whether the irradiance preview can light frames (the scene has an environment).
  bool can_preview_environment() const;
  // `environment` replaces the scene's map (a swap: no new precompute); its look comes with
  // each frame's settings.
  void set_environment_map(const Image& map);
  // The GPU path's environment radiance of the last frame on the device (vec4 a pixel), for a
  // viewer that displays frames there; null on the CPU path or without an environment.
  const gpu::Buffer* env_buffer() const;

  // One frame (valid until the next render; the GPU path reuses its storage). Throws Error if
  // the frame holds a non-finite value. `stats`: per-stage times appended as text lines;
  // `timings`: the same as numbers.
  const Image& render(const std::vector<Light>& lights, const FrameSettings& settings, std::string* stats = nullptr,
                      FrameTimings* timings = nullptr);
  // The same frame left on the device (the GPU path: gpu_relighter()->composite()), for a viewer
  // that displays it there without a host round trip; host_frame() reads it back when the host
  // needs it (an inspector, a snapshot). On the CPU path: render().
  void render_on_device(const std::vector<Light>& lights, const FrameSettings& settings);
  // The last frame on the host: after render_on_device, read back (and checked finite) on the
  // first call; else the frame render() returned.
  const Image& host_frame();
  // GPU path: compiles up to `budget` of the shader variants a frame of `lights` needs when one
  // of them changes alone (GpuRelighter::warm_variants), for a viewer to call while idle; returns
  // how many are left. The CPU path compiles nothing: 0.
  size_t warm(const std::vector<Light>& lights, const FrameSettings& settings, size_t budget);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relight
