#pragma once
// Shadow maps through the raster pipeline (shaders/shadow.vert, depth only): each light slot
// of the relighter's cache owns a layered depth image holding the views of its light (a cube
// per point light or wide spot, one perspective view per narrower spot, one orthographic view
// per directional light), re-rendered only when the light moves. direct.comp reads them
// (map_visibility) in place of shadow rays. Conventions: shaders/common.h (ShadowView).
#include <memory>
#include <vector>

#include "common.h"
#include "core/math.h"
#include "gpu/relighter_gpu.h"
#include "gpu/vulkan.h"

namespace relight::gpu {

// The views of one light and the depth array they need.
struct ShadowPlan {
  uint32_t size = 0;    // texels per side
  uint32_t faces = 0;   // views per light sample point: 6 (cube) or 1 (orthographic)
  std::vector<ShadowView> views;  // layer i = views[i]
  uint32_t layers() const { return static_cast<uint32_t>(views.size()); }
};

// Scene bounds the maps must cover: all geometry (occluders), and the points that are shaded
// (view and gather samples), which a directional light's map is fitted to.
struct SceneBounds {
  Vec3 lo, hi;
  Vec3 shaded_lo, shaded_hi;
};

// A spot light whose cone is at most 60 degrees off its axis gets one perspective view, wider
// ones a cube.
inline constexpr float kSpotSingleViewCos = 0.5f;
// Rect lights keep ray-traced shadows (their stratified samples, as on the CPU path). Measured
// against that, a cube map per stratum centre (16 cubes of 512^2: 96 layers to rasterize)
// differs by more than 5% on 2-3% of the pixels of the bundled scenes (penumbrae quantized to
// 16 points against jittered samples), over the 1% allowed, and costs more than the rays
// wherever the scene has more than a few hundred triangles.
// The views of a point, spot or directional `light` (as uploaded) at `map_size` (in [kMinShadowMapSize,
// kMaxShadowMapSize], relighter_gpu.h; a directional view at most `max_size`). Empty for rect lights (ray traced).
ShadowPlan plan_shadow_views(const GpuLight& light, const SceneBounds& bounds, uint32_t map_size, uint32_t max_size);

class ShadowRaster {
 public:
  // The scene's triangles (corners uploaded once, device-local).
  ShadowRaster(const Context& ctx, const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices);
  ~ShadowRaster();
  ShadowRaster(const ShadowRaster&) = delete;
  ShadowRaster& operator=(const ShadowRaster&) = delete;
  // Every ShadowView of every slot (RELIGHT_CACHE_SLOTS x RELIGHT_MAX_VIEWS_PER_SLOT), host-visible.
  Buffer& views() { return *views_; }
  // Renders all layers of `target` through views [view_first, view_first + target.layers()),
  // leaving it ready for compute-shader reads.
  void record(VkCommandBuffer cmd, const DepthLayers& target, uint32_t view_first) const;

 private:
  const Context& ctx_;
  std::unique_ptr<Buffer> corners_, views_;
  uint32_t corner_count_ = 0;
  VkShaderModule vert_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

}  // namespace relight::gpu
