#pragma once
// CPU relighting: the reference implementation the GPU path is tested against. Clear before
// clever. Per frame:
//   direct light at view samples (full BRDF, Embree shadow rays) and at gather samples
//   D_g = rho_g / pi E_g;  D' = D + M D;  indirect = multiplier * F (Haar D');  composite.
#include <vector>

#include "core/image.h"
#include "scene/raytracer.h"
#include "scene/shading.h"
#include "transfer/f_tiles.h"
#include "transfer/haar.h"
#include "transfer/transfer.h"

namespace relight {

struct RelightStats {
  // seconds_f: indirect = F Haar(D') (the truncation probes and a coarse level's upsampling
  // included); seconds_composite: direct + indirect into the frame, and its checks.
  double seconds_direct_view = 0, seconds_direct_gather = 0, seconds_m = 0, seconds_f = 0, seconds_composite = 0;
  uint64_t shadow_rays = 0;
  // Enabled lights shaded this frame, and those whose contribution came from a CpuLightCache.
  size_t lights_shaded = 0, lights_cached = 0;
  // Truncation can make a pixel's indirect negative; such values are clamped to 0 and counted.
  size_t negative_pixels = 0;
  double negative_energy = 0;  // sum of the clamped (negative) luminance
  double indirect_energy = 0;  // sum of the positive indirect luminance
  // A progressive refine (RelightOptions::rect_pass_samples): rect lights with strata not yet
  // accumulated in their cache slots; the same frame again refines them.
  bool refining = false;
};

struct RelightOptions {
  int rect_samples = 16;  // shadow samples per rect light per point (a square number)
  // A progressive refine: rect lights kept in a light cache shade rect_pass_samples of their
  // strata a frame (a square whose side divides rect_samples' and is smaller, else all at once:
  // rect_pass_step), accumulated in their slots, until every stratum is in (RelightStats::
  // refining: the same frame again adds the next pass; a changed light's first pass comes in the
  // frame it changed, later passes one light a frame, the first in order with passes left, as
  // on the GPU path); then the frame is the one shaded at once, to rounding. 0: every stratum
  // every frame.
  int rect_pass_samples = 0;
  bool multibounce = true;  // apply M (D' = D + M D); false: D' = D
  float exposure = 0;       // stops, applied to beauty, direct and indirect
  ShadingRate shading_rate = ShadingRate::Sample;  // where direct light is shaded (scene/shading.h)
  // Direct light at view points eight at a time where the CPU has AVX2 (transfer/direct_lanes.h);
  // false: the scalar text. The same image to the bit either way (relight bench times both).
  bool direct_lanes = true;
};

class CpuRelighter;

// The CPU path's light cache: per light, its direct light at every point a frame shades (the
// view points and chain ends, the gather samples), kept from frame to frame, so that a frame
// shades again only the lights that changed (an artist dragging one light of four pays for one).
// The twin of the GPU path's (gpu/light_cache.h). Slots are keyed by the light's place in the
// frame's list, like the light jitter, so disabling a light does not move the others; a slot
// holds a light as the shading reads it (shaded_light, its radiance included) and its shadows
// flag: any change of those shades it again, and a frame with other rect samples, another
// shading rate or another relighter forgets every slot. The frame is the uncached one to the
// bit: each light's contribution is made as without a cache and the lights are summed in their
// order either way. Memory: 12 bytes per point and cached light (10 MB a light for the Cornell
// box at 640x480, 4 view samples a pixel: 858,733 shading points). One cache serves one sequence
// of frames: two renders at once must not share it (render is const, and safe to call from
// several threads with a cache each, or none).
class CpuLightCache {
 public:
  // Lights 0 to kSlots - 1 are cached; any after them are shaded every frame.
  static constexpr size_t kSlots = 8;
  // Forgets every slot and frees their memory.
  void clear() {
    owner_ = 0;
    for (Slot& s : slots_) s = {};
    spare_ = {}, spare_owner_ = 0;
  }
  // Gives back a frame that render() made with this cache, once it is no longer needed: the
  // next frame is written into its buffer (its AOV channels, the relighter's own, kept) instead
  // of a new copy of the AOVs (a 640x480 frame is 12 MB to allocate, fault in and copy).
  // (It is taken only by the relighter whose frames the cache holds now, the one that made it
  // if it was the last frame; any other frame is copied from the AOVs as without it.)
  void recycle(Image&& frame) {
    spare_ = std::move(frame);
    spare_owner_ = owner_;
  }

 private:
  friend class CpuRelighter;
  struct Slot {
    bool valid = false;  // holds `light`'s contribution (false while a frame writes it)
    ShadedLight light;
    bool shadows = false;
    // Rect lights: the passes of step x step (rect_pass_step) accumulated in the values; the
    // light is complete at step^2 (1 pass of all the strata without a progressive refine).
    int step = 1, passes = 0;
    std::vector<Vec3> view, gather;  // per shading point (chain ends included), per gather sample
  };
  uint64_t owner_ = 0;  // the relighter whose points the slots hold (CpuRelighter::id_; 0: none)
  ShadingRate rate_ = ShadingRate::Sample;
  int rect_samples_ = 0;
  Slot slots_[kSlots];
  Image spare_;               // a recycled frame (forgotten with the slots)
  uint64_t spare_owner_ = 0;  // the relighter the cache held when it was given back
};

class CpuRelighter {
 public:
  // `rt` must be built over the scene the transfer was made for (check_transfer_for).
  CpuRelighter(const RayTracer& rt, const Transfer& transfer);
  // One frame for a light setup; channels: render_channels(). With a cache, the lights it
  // holds unchanged are not shaded again (and the cache is brought up to this frame).
  Image render(const std::vector<Light>& lights, const RelightOptions& options = {},
               RelightStats* stats = nullptr, CpuLightCache* cache = nullptr) const;

  // The stages, exposed for tests. Direct radiance D (RGB, gather order).
  std::vector<Vec3> gather_direct(const std::vector<Light>& lights, const RelightOptions& o,
                                  uint64_t& rays) const;
  // D' = D + M D.
  std::vector<Vec3> multibounce(const std::vector<Vec3>& D) const;
  // Indirect radiance per pixel (before clamping) from D'. On a coarse-grid level's transfer
  // (Transfer::f_grid) the corners' values are clamped, then upsampled to every pixel. F is
  // multiplied through its pixel tiles where it has them (f_tiles()), else row by row.
  std::vector<Vec3> indirect(const std::vector<Vec3>& Dp) const;
  // F's tiles (none where F could not be tiled).
  const FTiles& f_tiles() const { return f_tiles_; }
  bool f_tiled() const { return f_tiles_.kind[0].tiles() + f_tiles_.kind[1].tiles() > 0; }
  // The view points whose direct light render() shades at `rate` (shading_points()).
  size_t view_points(ShadingRate rate) const { return points(rate).size(); }
  // Per F row (before the multiplier): sum_g F[row, g] D'_g for the row's first channel.
  std::vector<float> apply_f_rows(const std::vector<Vec3>& Dp) const;

 private:
  // Per light of a frame: whether it is lit this frame (its strata per side, 0 if disabled),
  // whether it is shaded again, and the cache slot it is kept in (null: shaded every frame).
  struct LightPlan {
    std::vector<int> sides;
    // Rect lights shaded in a progressive refine: the step of their passes and the pass shaded
    // (blended into the slot's mean of the earlier ones); 1 and 0 for the others.
    std::vector<int> steps, pass;
    bool refining = false;  // some rect light still has passes to shade after this frame
    std::vector<char> shade;
    std::vector<CpuLightCache::Slot*> slot;
    // Where each lit light's values at a batch of n points are: src[li] = its slot's
    // (slot->*values)[offset ...], else n values of `scratch`; dest[li] = src[li] for the lights
    // shaded this frame, else null (src and dest: one entry a light).
    void place(size_t n, std::vector<Vec3> CpuLightCache::Slot::*values, size_t offset, std::vector<Vec3>& scratch,
               Vec3** src, Vec3** dest) const;
  };
  LightPlan plan(const std::vector<Light>& lights, const RelightOptions& o, CpuLightCache* cache) const;
  std::vector<Vec3> gather_direct_planned(const std::vector<Light>& lights, const LightPlan& plan, uint64_t& rays) const;
  // Haar transform of each channel of D: coefficients in channel-major order (3 x N).
  std::vector<float> haar3(const std::vector<Vec3>& D) const;
  const RayTracer& rt_;
  const Transfer& t_;
  uint64_t id_;  // unique among the process's relighters (a cache made for another is forgotten)
  HaarBasis haar_;
  Image aovs_;  // first_hit_image(): light-independent, made once
  ShadingPoints points_[2];  // shading_points() per ShadingRate
  // F in pixel tiles (transfer/f_tiles.h), which indirect() multiplies; empty where F cannot be
  // tiled (a pixel with more rows than a tile has slots): then its rows.
  FTiles f_tiles_;
  const ShadingPoints& points(ShadingRate rate) const { return points_[rate == ShadingRate::Pixel ? 1 : 0]; }
};

}  // namespace relight
