#include "gpu/env_gpu.h"

#include "common.h"
#include "core/error.h"
#include "env_cpca.spv.h"
#include "env_cpca_texel.spv.h"
#include "env_prt.spv.h"
#include "env_prt_texel.spv.h"

namespace relight::gpu {

GpuEnvPrt::GpuEnvPrt(const Context& ctx, const EnvTransfer& t, size_t pixels)
    : ctx_(ctx), pixels_(pixels), stride_(t.stride()) {
  if (!t.present() || t.pixel_begin != 0 || t.pixel_end != pixels)
    throw Error("GPU environment PRT: the transfer's environment part must cover every pixel");
  const size_t n2 = size_t(t.order) * t.order;
  planes_ = (n2 + 3) / 4;
  texels_ = ctx.texel_loads() && pixels * 3 * planes_ <= ctx.max_texel_elements() && 3 * planes_ <= 192;
  if (texels_) {
    // Per pixel the R, G and B planes, each n² coefficients padded with zeros to whole texels.
    pipeline_ = std::make_unique<ComputePipeline>(ctx, kEnvPrtTexelSpv, sizeof(kEnvPrtTexelSpv) / 4, 3, 16,
                                                  "env_prt (texels)", 0,
                                                  std::vector<VkFormat>{VK_FORMAT_R32G32B32A32_SFLOAT}, 1u << 1);
    const size_t per = 3 * planes_ * 4;
    transfer_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, pixels * per * 4), false);
    transfer_->upload_fill(pixels * per * 4, [&](void* dst) {
      float* out = static_cast<float*>(dst);
      for (size_t p = 0; p < pixels; ++p)
        for (size_t c = 0; c < 3; ++c)
          for (size_t k = 0; k < planes_ * 4; ++k)
            out[p * per + c * planes_ * 4 + k] = k < n2 ? t.coeffs[p * stride_ + k * 3 + c] : 0.0f;
    });
    lighting_ = std::make_unique<Buffer>(ctx, 192 * 16, true);
  } else {
    pipeline_ = std::make_unique<ComputePipeline>(ctx, kEnvPrtSpv, sizeof(kEnvPrtSpv) / 4, 3, 16, "env_prt");
    transfer_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, t.bytes()), false);
    transfer_->upload(t.coeffs.data(), t.bytes());
    lighting_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, stride_ * 4), true);
  }
  env_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, pixels * 16), true);
  set_ = pipeline_->bind({transfer_.get(), lighting_.get(), env_.get()});
}

GpuEnvPrt::GpuEnvPrt(const Context& ctx, const CpcaTransfer& c, size_t pixels)
    : ctx_(ctx), pixels_(pixels), stride_(c.clusters() * (size_t(c.vectors) + 1) * 3), cpca_(true),
      vectors_(static_cast<uint32_t>(c.vectors)) {
  if (!c.present() || c.pixel_begin != 0 || c.pixel_end != pixels)
    throw Error("GPU environment PRT: the compressed transfer must cover every pixel");
  std::vector<uint32_t> ids(c.cluster.begin(), c.cluster.end());
  transfer_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, ids.size() * 4), false);
  transfer_->upload(ids.data(), ids.size() * 4);
  quads_ = (size_t(c.vectors) + 3) / 4;
  const size_t columns = c.clusters() * (size_t(c.vectors) + 1);
  texels_ = ctx.texel_loads() && columns <= 4096 && pixels * std::max<size_t>(1, quads_) <= ctx.max_texel_elements();
  if (texels_) {
    // The weights four to a texel (zero padded), the projections as RGB0 texels.
    pipeline_ = std::make_unique<ComputePipeline>(
        ctx, kEnvCpcaTexelSpv, sizeof(kEnvCpcaTexelSpv) / 4, 4, 16, "env_cpca (texels)", 0,
        std::vector<VkFormat>{VK_FORMAT_R32_UINT, VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT});
    const size_t per = std::max<size_t>(1, quads_) * 4;
    weights_ = std::make_unique<Buffer>(ctx, pixels * per * 4, false);
    weights_->upload_fill(pixels * per * 4, [&](void* dst) {
      float* out = static_cast<float*>(dst);
      for (size_t p = 0; p < pixels; ++p)
        for (size_t j = 0; j < per; ++j) out[p * per + j] = j < size_t(c.vectors) ? c.weights[p * c.vectors + j] : 0.0f;
    });
    lighting_ = std::make_unique<Buffer>(ctx, 4096 * 16, true);
  } else {
    pipeline_ = std::make_unique<ComputePipeline>(ctx, kEnvCpcaSpv, sizeof(kEnvCpcaSpv) / 4, 4, 16, "env_cpca");
    weights_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, c.weights.size() * 4), false);
    if (!c.weights.empty()) weights_->upload(c.weights.data(), c.weights.size() * 4);
    lighting_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, stride_ * 4), true);
  }
  env_ = std::make_unique<Buffer>(ctx, std::max<size_t>(16, pixels * 16), true);
  set_ = pipeline_->bind({transfer_.get(), weights_.get(), lighting_.get(), env_.get()});
}

GpuEnvPrt::~GpuEnvPrt() = default;

void GpuEnvPrt::apply(const std::vector<float>& lighting) {  // (lighting or projections)
  if (lighting.size() != stride_)
    throw Error("GPU environment PRT: " + std::to_string(lighting.size()) + " values, the transfer takes " +
                std::to_string(stride_));
  if (texels_ && cpca_) {  // (RGB0 texels)
    const size_t columns = lighting.size() / 3;
    planar_.assign(4096 * 4, 0.0f);
    for (size_t v = 0; v < columns; ++v)
      for (size_t c = 0; c < 3; ++c) planar_[v * 4 + c] = lighting[v * 3 + c];
    lighting_->upload(planar_.data(), planar_.size() * 4);
  } else if (texels_) {  // (the planes of the uniform block: R, G, B, each padded)
    const size_t n2 = stride_ / 3;
    planar_.assign(192 * 4, 0.0f);
    for (size_t c = 0; c < 3; ++c)
      for (size_t k = 0; k < n2; ++k) planar_[c * planes_ * 4 + k] = lighting[k * 3 + c];
    lighting_->upload(planar_.data(), planar_.size() * 4);
  } else {
    lighting_->upload(lighting.data(), lighting.size() * 4);
  }
  Commands cmd(ctx_, 0);
  VkCommandBuffer cb = cmd.begin();
  const uint32_t push[4] = {static_cast<uint32_t>(pixels_), cpca_ ? vectors_ : static_cast<uint32_t>(stride_),
                            static_cast<uint32_t>(cpca_ ? quads_ : planes_), 0};
  pipeline_->dispatch(cb, set_, push, static_cast<uint32_t>((pixels_ + RELIGHT_WG - 1) / RELIGHT_WG));
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT, 0,
                       1, &mb, 0, nullptr, 0, nullptr);
  cmd.submit_and_wait();
}

void GpuEnvPrt::read(std::vector<float>& rgb) const {
  rgb.resize(pixels_ * 3);
  env_->read(pixels_ * 16, [&](const void* data) {
    const float* v = static_cast<const float*>(data);
    for (size_t p = 0; p < pixels_; ++p)
      for (int c = 0; c < 3; ++c) rgb[p * 3 + c] = v[p * 4 + c];
  });
}

}  // namespace relight::gpu
