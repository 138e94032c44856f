#pragma once
// The GPU relighter's light cache and change detection, in plain C++ (no Vulkan): which lights
// a frame uploads, whether a frame is the last one again (then only the composite runs), which
// cache slot holds each light, and which lights changed since the last frame and must be
// shaded (and shadowed) again. GpuRelighter (relighter_gpu.cpp) records the passes it decides;
// the slots' GPU resources (contributions, shadow maps) live there, indexed like these slots.
#include <cstdint>
#include <vector>

#include "common.h"  // (shaders/common.h: GpuLight, RELIGHT_CACHE_SLOTS, SHADOW_*)
#include "scene/scene.h"

namespace relight::gpu {

// Lights whose per-light contributions are kept between frames (relighter_gpu.h: kLightCacheSlots).
inline constexpr uint32_t kCacheSlots = RELIGHT_CACHE_SLOTS;

// Whether a light costs anything: enabled, with non-zero radiance (GpuRelighter::lit).
bool lit_light(const Light& light);
// The lit lights of a frame as they are uploaded, in the frame's order; `index` is each one's
// place in `lights` (which keys its cache slot and its shadow-ray jitter).
std::vector<GpuLight> upload_lights(const std::vector<Light>& lights);

// What a light's cached contribution depends on besides the light: the frame settings that
// shape it.
struct SlotSettings {
  uint32_t rect_side = 0;  // rect lights' shadow samples per side
  uint32_t shadows = 0;    // SHADOW_NONE, SHADOW_RAYS or SHADOW_MAPS
  uint32_t map_size = 0;   // GpuFrameOptions::map_size
  bool surface_lookups = false;
  uint32_t rect_step = 1;  // rect lights: a progressive refine's step (rect_pass_step; 1: none)
};

// Everything up to the composite depends only on the uploaded lights and these; a frame whose
// lights and settings equal the last complete frame's needs only the composite.
struct FrameKey {
  uint32_t rect_side = 0, shadows = 0, technique = 0, multibounce = 0, map_size = 0, surface_lookups = 0;
  uint32_t rect_step = 1;
};

class LightCache {
 public:
  // What each slot holds: the light (as uploaded, at unit radiance: scaled = (1, 1, 1)) and the
  // settings its contribution was made with. Slots are keyed by the light's index in the
  // scene's list, so disabling one light does not move the others; a slot not used by a frame
  // keeps its content for when the light returns.
  struct Slot {
    bool valid = false;
    // Whether its cache holds the light's contribution: not where a frame that changed every
    // light left it out (DIRECT_SPEC_UNCACHED); such a light is shaded again when it stays.
    bool cached = false;
    uint64_t changed = 0;  // the last frame in which its light or settings changed
    GpuLight light{};
    SlotSettings settings;
    uint64_t last_used = 0;
    // A rect light: the passes of a progressive refine its contribution holds (of
    // settings.rect_step^2; 1 of 1 without one).
    uint32_t passes = 0;
  };

  // The start of frame `frame()` (counted from 1).
  struct Start {
    bool unchanged = false;  // its lights and key are the last complete frame's: only the composite
    bool reset = false;      // the frame before failed part-way: every slot was forgotten
  };
  // Begins a frame of lights `lights` (upload_lights) and settings `key`. Until end_frame(), the
  // frame is pending: a frame that fails part-way (an exception) leaves it so, and the next one
  // trusts nothing its slots claim (reset: the relighter forgets the slots' shadow-map
  // footprints too).
  Start begin_frame(const std::vector<GpuLight>& lights, const FrameKey& key);
  // The frame completed: it is the one the next frame compares with.
  void end_frame();

  // Where a frame's lights (at most kCacheSlots of them) are cached, and which are shaded again.
  struct Plan {
    std::vector<uint32_t> slot_of;    // per light of the frame, its slot
    std::vector<uint32_t> recompute;  // the slots shaded (and shadowed) again, in the lights' order
    bool fresh[kCacheSlots] = {};     // per slot: in recompute
    // Per recomputed slot: the pass of a progressive refine it shades (rect lights; > 0: blended
    // into the mean the slot holds); 0 for the others. A pass > 0 is shaded only in a frame
    // where no light changed, and then alone (`blend`; kCacheSlots: none): the GPU shades it
    // into the frame's direct-light buffers, which the sum of lights then overwrites, and
    // blends it from there.
    uint32_t pass[kCacheSlots] = {};
    uint32_t blend = kCacheSlots;
    // Some rect light has passes left after this frame: the same frame again shades the next.
    bool refining = false;
    // Every light is shaded again: the fused pass also writes their sum (DIRECT_SPEC_TOTAL) and
    // leaves the lights that changed in this frame and the one before out of the cache.
    bool total = false;
  };
  // Assigns each light its slot: the one that held it, else a free one, else the least recently
  // used. A light whose slot holds it with the same settings and a cached contribution is kept;
  // the others are recomputed. A rect light in a progressive refine (settings.rect_step > 1) that
  // is kept shades its next pass until it has them all, in frames where no light changed (one
  // such light a frame: the first in the frame's order with passes left), and stays cached.
  // Updates the slots
  // (between begin_frame and end_frame).
  Plan assign(const std::vector<GpuLight>& lights, const SlotSettings& settings);

  const Slot& slot(uint32_t s) const { return slots_[s]; }
  uint64_t frame() const { return frame_; }
  // Whether the current (or last) frame ran only the composite.
  bool composited_only() const { return composited_only_; }

 private:
  Slot slots_[kCacheSlots];
  uint64_t frame_ = 0;
  bool pending_ = false;
  bool composited_only_ = false;
  // The last complete frame's key (FrameKey, then its lights as uploaded); empty when none.
  std::vector<uint8_t> last_key_, key_;
};

}  // namespace relight::gpu
