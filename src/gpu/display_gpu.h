#pragma once
// The OCIO display transform on the GPU: OCIO's generated GLSL for the active display/view,
// wrapped in a compute shader and compiled at run time with glslang. Checked against OCIO's
// CPU processor in tests.
#include <memory>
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

}  // namespace relight::gpu
