#pragma once
// Environment PRT on the device: the transfer's per-pixel SH vectors (EnvTransfer) uploaded
// once, each frame's lighting coefficients (a few hundred floats) uploaded and one dispatch makes
// every pixel's environment radiance (shaders/env_prt.comp). Tested against env_radiance.
#include <memory>
#include <vector>

#include "gpu/vulkan.h"
#include "transfer/transfer.h"

namespace relight::gpu {

class GpuEnvPrt {
 public:
  // `t` must be complete (pixels [0, pixels)); throws Error otherwise.
  GpuEnvPrt(const Context& ctx, const EnvTransfer& t, size_t pixels);
  ~GpuEnvPrt();
  // `lighting`: order² x 3 floats (R, G, B innermost), the frame's coefficients. Blocking.
  void apply(const std::vector<float>& lighting);
  // Per pixel vec4 (RGB, 0) of the last apply; host-visible. Its writes are made visible to
  // later shaders, transfers and the host.
  const Buffer& env() const { return *env_; }
  // The last apply's radiance as interleaved RGB (3 floats a pixel).
  void read(std::vector<float>& rgb) const;
  size_t pixels() const { return pixels_; }

 private:
  const Context& ctx_;
  size_t pixels_, stride_;
  std::unique_ptr<ComputePipeline> pipeline_;
  std::unique_ptr<Buffer> transfer_, lighting_, env_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

}  // namespace relight::gpu
