#pragma once
// The OCIO display transform on the GPU: OCIO's generated GLSL for the active display/view,
// wrapped in a compute shader and compiled at run time with glslang. Checked against OCIO's
// CPU processor in tests.
#include <memory>
#include <utility>
#include <vector>

#include "core/display.h"
#include "gpu/vulkan.h"

namespace relight::gpu {

// GLSL (Vulkan) -> SPIR-V; throws Error with glslang's log.
std::vector<uint32_t> compile_compute_glsl(const std::string& source, const std::string& name);

class GpuDisplay {
 public:
  GpuDisplay(const Context& ctx, const Display& display);
  ~GpuDisplay();
  // Interleaved linear Rec.709 RGB -> display RGB, in place, on the device. Any number of
  // calls: one buffer and one descriptor set, grown (rebound) when an image is larger.
  void apply(std::vector<float>& rgb);

 private:
  const Context& ctx_;
  std::unique_ptr<ComputePipeline> pipeline_;
  std::vector<uint32_t> spirv_;
  std::unique_ptr<Buffer> pixels_;  // host-visible, at least the largest image so far
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

// The viewport's frame without a host round trip: a relighter's composite (two vec4 a pixel:
// direct, indirect; GpuRelighter::composite()) to the 8-bit B, G, R, A pixels the window copies
// into its image, on the device. One AOV (beauty = direct + indirect, direct or indirect) times
// 2^exposure, then OCIO's shader for `display` (or none: "Raw", clamped), rounded to bytes as
// ui::frame_to_bgra does on the host (tests hold them to each other). Counts the pixels whose
// values are not finite (the frame engine's check, kept on the device).
class GpuViewportDisplay {
 public:
  enum class Channel : uint32_t { Beauty = 0, Direct = 1, Indirect = 2, Env = 3 };
  GpuViewportDisplay(const Context& ctx, const Display& display);
  ~GpuViewportDisplay();
  // Writes bgra() (`pixels` of them, grown as needed) from `composite` and, where given, the
  // frame's environment radiance `env` (vec4 a pixel: GpuEnvPrt::env(); added to beauty);
  // returns the count of non-finite pixels. Blocking (submitted and waited for).
  uint32_t apply(const Buffer& composite, size_t pixels, Channel channel, float exposure, bool raw,
                 const Buffer* env = nullptr);
  // Device-local; the last apply's pixels. Its writes are made visible to transfers.
  const Buffer& bgra() const { return *bgra_; }

 private:
  const Context& ctx_;
  std::vector<uint32_t> spirv_;
  std::unique_ptr<ComputePipeline> pipeline_;
  std::unique_ptr<Buffer> bgra_, count_, no_env_;
  // One set per (composite, environment) pair seen.
  std::vector<std::pair<std::pair<const Buffer*, const Buffer*>, VkDescriptorSet>> sets_;
};

}  // namespace relight::gpu
