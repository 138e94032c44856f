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
  // From a CPCA-compressed transfer (shaders/env_cpca.comp: per pixel a cluster id and N
  // weights are read, not the whole vector).
  GpuEnvPrt(const Context& ctx, const CpcaTransfer& c, size_t pixels);
  ~GpuEnvPrt();
  bool cpca() const { return cpca_; }
  // Uncompressed: `values` = the lighting, order² x 3 floats (R, G, B innermost), the frame's
  // coefficients. CPCA: `values` = cpca_project of the lighting (clusters x (N + 1) x 3).
  // Blocking.
  void apply(const std::vector<float>& values);
  // Per pixel vec4 (RGB, 0) of the last apply; host-visible. Its writes are made visible to
  // later shaders, transfers and the host.
  const Buffer& env() const { return *env_; }
  // The last apply's radiance as interleaved RGB (3 floats a pixel).
  void read(std::vector<float>& rgb) const;
  size_t pixels() const { return pixels_; }

 private:
  const Context& ctx_;
  size_t pixels_, stride_;  // stride_: floats of `values` apply() takes
  bool cpca_ = false;
  bool texels_ = false;  // read through texel buffers (CPU devices): planar layout, or CPCA's quads
  size_t planes_ = 0;    // texels a channel plane (n² / 4, rounded up)
  size_t quads_ = 0;     // CPCA: weight texels a pixel (N / 4, rounded up)
  std::vector<float> planar_;
  uint32_t vectors_ = 0;
  std::unique_ptr<ComputePipeline> pipeline_;
  std::unique_ptr<Buffer> transfer_, weights_, lighting_, env_;  // (CPCA: transfer_ holds the cluster ids)
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

}  // namespace relight::gpu
