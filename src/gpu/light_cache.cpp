#include "gpu/light_cache.h"

#include <cmath>
#include <cstring>

namespace relight::gpu {

static_assert(sizeof(FrameKey) == 7 * sizeof(uint32_t));

namespace {
void put3(float* dst, const Vec3& v) { dst[0] = v.x, dst[1] = v.y, dst[2] = v.z; }
}  // namespace

bool lit_light(const Light& l) {
  const Vec3 scaled = l.scaled();
  return l.enabled && !(scaled.x == 0 && scaled.y == 0 && scaled.z == 0);
}

std::vector<GpuLight> upload_lights(const std::vector<Light>& lights) {
  std::vector<GpuLight> gl;
  for (uint32_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    if (!lit_light(l)) continue;
    GpuLight g;
    std::memset(&g, 0, sizeof g);
    put3(g.position, l.position), put3(g.direction, l.direction), put3(g.scaled, l.scaled());
    put3(g.rect_u, l.rect_u), put3(g.rect_v, l.rect_v);
    g.type = static_cast<uint32_t>(l.type);
    g.shadows = l.shadows ? 1u : 0u;
    g.cos_outer = std::cos(l.cone_angle);
    g.cos_inner = std::cos(l.cone_angle * (1 - l.softness));
    g.index = i;
    gl.push_back(g);
  }
  return gl;
}

LightCache::Start LightCache::begin_frame(const std::vector<GpuLight>& lights, const FrameKey& key) {
  ++frame_;
  key_.resize(sizeof key + lights.size() * sizeof(GpuLight));
  std::memcpy(key_.data(), &key, sizeof key);
  if (!lights.empty()) std::memcpy(key_.data() + sizeof key, lights.data(), lights.size() * sizeof(GpuLight));
  Start start;
  start.unchanged = !last_key_.empty() && key_ == last_key_;
  last_key_.clear();  // until this frame completes
  start.reset = pending_;
  if (pending_)
    for (Slot& slot : slots_) slot.valid = false, slot.cached = false;
  pending_ = true;
  composited_only_ = start.unchanged;
  return start;
}

void LightCache::end_frame() {
  pending_ = false;
  last_key_.swap(key_);
}

LightCache::Plan LightCache::assign(const std::vector<GpuLight>& lights, const SlotSettings& settings) {
  const uint32_t nl = static_cast<uint32_t>(lights.size());
  Plan plan;
  plan.slot_of.assign(nl, kCacheSlots);
  // Each light's slot: the one that held it, else a free one, else the least recently used.
  bool taken[kCacheSlots] = {};
  for (uint32_t k = 0; k < nl; ++k)
    for (uint32_t s = 0; s < kCacheSlots; ++s)
      if (slots_[s].valid && slots_[s].light.index == lights[k].index && !taken[s]) {
        plan.slot_of[k] = s;
        taken[s] = true;
        break;
      }
  for (uint32_t k = 0; k < nl; ++k) {
    if (plan.slot_of[k] < kCacheSlots) continue;
    uint32_t best = kCacheSlots;
    for (uint32_t s = 0; s < kCacheSlots; ++s) {
      if (taken[s]) continue;
      if (best == kCacheSlots || !slots_[s].valid ||
          (slots_[best].valid && slots_[s].last_used < slots_[best].last_used))
        best = s;
      if (!slots_[s].valid) break;
    }
    plan.slot_of[k] = best;
    taken[best] = true;
    slots_[best].valid = false;
  }
  // Shaded at unit radiance (the frame scales each light's contribution): a light is shaded again
  // only where it or the settings changed, or its slot does not hold its contribution.
  bool moving[kCacheSlots] = {};
  uint32_t next_pass = kCacheSlots;  // the first kept rect light with a refine's passes left
  for (uint32_t k = 0; k < nl; ++k) {
    const uint32_t s = plan.slot_of[k];
    GpuLight unit = lights[k];
    put3(unit.scaled, Vec3(1));
    Slot& slot = slots_[s];
    // (A progressive refine's step matters to rect lights only.)
    const bool rect = lights[k].type == LIGHT_RECT;
    const uint32_t step = rect ? settings.rect_step : 1u;
    const bool same = slot.valid && slot.settings.rect_side == settings.rect_side &&
                      slot.settings.shadows == settings.shadows && slot.settings.map_size == settings.map_size &&
                      slot.settings.surface_lookups == settings.surface_lookups &&
                      (!rect || slot.settings.rect_step == step) &&
                      std::memcmp(&slot.light, &unit, sizeof(GpuLight)) == 0;
    if (!same || !slot.cached) {
      plan.recompute.push_back(s), plan.fresh[s] = true;
      slot.passes = 1;
    } else if (slot.passes < step * step && next_pass == kCacheSlots) {
      next_pass = s;
    }
    // Changed in this frame and in the one before: most likely to change in the next too.
    moving[s] = !same && slot.valid && slot.changed + 1 == frame_;
    if (!same) slot.changed = frame_;
    slot.valid = true;
    slot.light = unit;
    slot.settings = settings;
    slot.last_used = frame_;
  }
  // A progressive refine's next pass, in a frame where no light changed: one light's.
  if (plan.recompute.empty() && next_pass < kCacheSlots) {
    plan.recompute.push_back(next_pass), plan.fresh[next_pass] = true;
    plan.pass[next_pass] = slots_[next_pass].passes++;
    plan.blend = next_pass;
  }
  for (uint32_t k = 0; k < nl; ++k) {
    const Slot& slot = slots_[plan.slot_of[k]];
    const uint32_t step = slot.light.type == LIGHT_RECT ? settings.rect_step : 1u;
    plan.refining |= slot.passes < step * step;
  }
  // Where the fused pass writes the total, the moving lights' contributions are not cached
  // (their stores cost lavapipe a fifth to a quarter of the pass); in a frame that finds one of
  // them unchanged it is shaded again, the same bits (so an image never depends on what was
  // cached, without a progressive refine). A refine's rect lights are kept: their next pass
  // blends into what they hold.
  plan.total = plan.recompute.size() == nl && plan.blend == kCacheSlots;
  for (uint32_t s : plan.recompute)
    slots_[s].cached = !(plan.total && moving[s]) || (slots_[s].light.type == LIGHT_RECT && settings.rect_step > 1);
  return plan;
}

}  // namespace relight::gpu
