#pragma once
// Progressive refinement: one frame engine per quality level, on one device. Level 0 relights
// with the transfer as loaded (full quality); each further level with a copy whose F and M rows
// are cut to a shorter prefix (rows are stored most important coefficient first, so a prefix of
// K is the truncation at K: the F multiply streams K / K_full of the bytes). The interactive
// session renders a cheaper level while a light is dragged and level 0 once it stops
// (docs/DESIGN.md, "The session"); `relight view --stats` measures each level's frame time and
// its error against the refined frame of the same rig.
#include <memory>
#include <string>
#include <vector>

#include "engine/frame_engine.h"

namespace relight {

struct QualityLevel {
  int coeffs = 0, coeffs_m = 0;  // F and M coefficients kept per row (0: as the transfer has them)
  bool pixel_rate = false;       // direct light shaded once a pixel (ShadingRate::Pixel)
  uint32_t map_size = 0;         // shadow-map texels a side (0: the engine's)
  // Indirect light on cells of grid x grid pixels, upsampled (transfer/coarse_grid.h); 1: per pixel.
  int grid = 1;
  // Shadow samples a point of each rect light, at most (0: the frame's, RelightOptions::rect_samples;
  // a square, 1-kMaxRectSamples): the one cost of a rect light that grows with its samples (16 by
  // default).
  int rect_samples = 0;
  std::string name() const;      // "full", "K=64/64, pixel rate, 512 maps, 2x2 indirect, 4 rect samples"
};

// A level from its command-line form: "full", or comma-separated keys f=K (F coefficients),
// m=K (M coefficients), rate=pixel|sample, maps=N (shadow-map texels a side), grid=G (indirect
// on G x G cells, 1-8), rect=N (rect lights' shadow samples a point, at most; a square, 1-4096), e.g.
// "f=64,m=64,rate=pixel,maps=256,grid=2,rect=4". Throws Error naming `option` and the key or value at fault.
QualityLevel parse_quality_level(const std::string& spec, const std::string& option);

// Whether `level` is cheaper than full quality for `transfer` and `options`: fewer
// coefficients than some F or M row has, the pixel rate where the engine shades samples,
// smaller shadow maps, indirect on a coarser grid, or fewer rect-light samples than the default
// (a grid of fewer strata: rect_side) where `lights` have an enabled rect light (null: lights
// not known yet, as a session's, which may gain one: the rect cap counts as a cut).
bool level_cuts(const Transfer& transfer, const QualityLevel& level, const EngineOptions& options,
                const std::vector<Light>* lights);
// Whether the level's rect cap shades fewer samples of some enabled rect light of `lights`.
bool rect_samples_cut(const QualityLevel& level, const std::vector<Light>& lights);

class LeveledEngine {
 public:
  // `cheaper`: the levels after level 0, in order of falling cost; a level that would keep as
  // many coefficients as the transfer has is refused (Error naming it).
  LeveledEngine(const Scene& scene, const Transfer& transfer, bool use_gpu, const EngineOptions& options,
                gpu::Context* shared, const std::vector<QualityLevel>& cheaper);
  ~LeveledEngine();
  size_t levels() const { return engines_.size(); }
  const QualityLevel& level(size_t i) const { return levels_.at(i); }
  FrameEngine& engine(size_t i) { return *engines_.at(i); }
  const FrameEngine& engine(size_t i) const { return *engines_.at(i); }
  // The frame at level `i` (clamped to the last level), with level_settings: a progressive
  // refine of rect lights (settings.relight.rect_pass_samples) is level 0's, the others shade
  // at once.
  const Image& render(size_t i, const std::vector<Light>& lights, const FrameSettings& settings,
                      std::string* stats = nullptr);
  // The settings level `level` renders a frame of `settings` with (for a caller that drives
  // engine(level) itself, as the viewer does on the device).
  static FrameSettings level_settings(size_t level, const FrameSettings& settings);

 private:
  std::vector<QualityLevel> levels_;
  std::vector<std::unique_ptr<Transfer>> cut_;  // the truncated transfers (the engines refer to them)
  std::vector<std::unique_ptr<FrameEngine>> engines_;
};

}  // namespace relight
