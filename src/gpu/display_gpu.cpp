#include "gpu/display_gpu.h"

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>

#include <cmath>
#include <mutex>

#include "common.h"

namespace relight::gpu {

std::vector<uint32_t> compile_compute_glsl(const std::string& source, const std::string& name) {
  static std::once_flag once;
  std::call_once(once, [] { glslang::InitializeProcess(); });
  glslang::TShader shader(EShLangCompute);
  const char* text = source.c_str();
  shader.setStrings(&text, 1);
  shader.setEnvInput(glslang::EShSourceGlsl, EShLangCompute, glslang::EShClientVulkan, 100);
  shader.setEnvClient(glslang::EShClientVulkan, glslang::EShTargetVulkan_1_2);
  shader.setEnvTarget(glslang::EShTargetSpv, glslang::EShTargetSpv_1_5);
  const EShMessages messages = static_cast<EShMessages>(EShMsgSpvRules | EShMsgVulkanRules);
  if (!shader.parse(GetDefaultResources(), 450, false, messages))
    throw Error("glslang: " + name + ": " + shader.getInfoLog());
  glslang::TProgram program;
  program.addShader(&shader);
  if (!program.link(messages)) throw Error("glslang: " + name + ": " + program.getInfoLog());
  std::vector<uint32_t> spirv;
  glslang::GlslangToSpv(*program.getIntermediate(EShLangCompute), spirv);
  return spirv;
}

GpuDisplay::GpuDisplay(const Context& ctx, const Display& display) : ctx_(ctx) {
  std::string src = "#version 450\n#define RELIGHT_WG " + std::to_string(RELIGHT_WG) + R"(
layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = 0) buffer Pixels { float rgb[]; };
layout(push_constant) uniform Push { uint count; } pc;
)" + display.gpu_shader("ocio_display") + R"(
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  vec4 c = ocio_display(vec4(rgb[3u * i], rgb[3u * i + 1u], rgb[3u * i + 2u], 1.0));
  rgb[3u * i] = c.r;
  rgb[3u * i + 1u] = c.g;
  rgb[3u * i + 2u] = c.b;
}
)";
  spirv_ = compile_compute_glsl(src, "OCIO display (" + display.description() + ")");
  pipeline_ = std::make_unique<ComputePipeline>(ctx, spirv_.data(), spirv_.size(), 1, 16, "ocio_display");
}

GpuDisplay::~GpuDisplay() = default;

void GpuDisplay::apply(std::vector<float>& rgb) {
  if (rgb.empty()) return;
  const VkDeviceSize bytes = rgb.size() * 4;
  if (!pixels_ || pixels_->size() < bytes) {
    pixels_ = std::make_unique<Buffer>(ctx_, bytes, true);
    if (set_)
      pipeline_->rebind(set_, {pixels_.get()});
    else
      set_ = pipeline_->bind({pixels_.get()});
  }
  pixels_->upload(rgb.data(), bytes);
  Commands cmd(ctx_, 0);
  VkCommandBuffer cb = cmd.begin();
  uint32_t push[4] = {static_cast<uint32_t>(rgb.size() / 3), 0, 0, 0};
  pipeline_->dispatch(cb, set_, push, static_cast<uint32_t>((rgb.size() / 3 + RELIGHT_WG - 1) / RELIGHT_WG));
  cmd.submit_and_wait();
  pixels_->download(rgb.data(), bytes);
}

GpuViewportDisplay::GpuViewportDisplay(const Context& ctx, const Display& display) : ctx_(ctx) {
  std::string src = "#version 450\n#define RELIGHT_WG " + std::to_string(RELIGHT_WG) + R"(
layout(local_size_x = RELIGHT_WG) in;
layout(std430, binding = 0) readonly buffer Composite { vec4 composite[]; };  // direct, indirect a pixel
layout(std430, binding = 1) writeonly buffer Bgra { uint bgra[]; };
layout(std430, binding = 2) buffer Count { uint non_finite; };
layout(std430, binding = 3) readonly buffer Env { vec4 env[]; };  // per pixel (flags bit 1: present)
layout(push_constant) uniform Push { uint count; uint channel; float scale; uint flags; } pc;  // flags: 1 raw, 2 env
)" + display.gpu_shader("ocio_display") + R"(
// As ui::frame_to_bgra's to_byte: 0 for v <= 0 (and NaN), 255 from 1 on, else round(255 v).
uint to_byte(float v) {
  if (!(v > 0.0)) return 0u;
  if (v >= 1.0) return 255u;
  return uint(floor(v * 255.0 + 0.5));
}
void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  vec3 d = composite[2u * i].rgb, n = composite[2u * i + 1u].rgb;
  vec3 e = (pc.flags & 2u) != 0u ? env[i].rgb : vec3(0.0);
  if (any(isnan(d)) || any(isinf(d)) || any(isnan(n)) || any(isinf(n)) || any(isnan(e)) || any(isinf(e)))
    atomicAdd(non_finite, 1u);
  // (Beauty as the frame engine sums it on the host: direct + indirect, then the environment.)
  vec3 v = (pc.channel == 0u ? (d + n) + e : pc.channel == 1u ? d : pc.channel == 2u ? n : e) * pc.scale;
  if ((pc.flags & 1u) == 0u) v = ocio_display(vec4(v, 1.0)).rgb;
  bgra[i] = to_byte(v.b) | (to_byte(v.g) << 8) | (to_byte(v.r) << 16) | (255u << 24);
}
)";
  spirv_ = compile_compute_glsl(src, "viewport display (" + display.description() + ")");
  pipeline_ = std::make_unique<ComputePipeline>(ctx, spirv_.data(), spirv_.size(), 4, 16, "viewport_display");
  count_ = std::make_unique<Buffer>(ctx, 16, true);
  no_env_ = std::make_unique<Buffer>(ctx, 16, false);
}

GpuViewportDisplay::~GpuViewportDisplay() = default;

uint32_t GpuViewportDisplay::apply(const Buffer& composite, size_t pixels, Channel channel, float exposure, bool raw,
                                   const Buffer* env) {
  if (pixels == 0) return 0;
  if (channel == Channel::Env && !env) throw Error("viewport display: the env AOV needs the frame's environment");
  if (env && env->size() < pixels * 16) throw Error("viewport display: the environment holds fewer than " + std::to_string(pixels) + " pixels");
  const Buffer* env_or = env ? env : no_env_.get();
  if (composite.size() < pixels * 32) throw Error("viewport display: the composite holds fewer than " + std::to_string(pixels) + " pixels");
  if (!bgra_ || bgra_->size() < pixels * 4) {
    bgra_ = std::make_unique<Buffer>(ctx_, pixels * 4, false);
    for (auto& [key, set] : sets_) pipeline_->rebind(set, {key.first, bgra_.get(), count_.get(), key.second});
  }
  VkDescriptorSet set = VK_NULL_HANDLE;
  for (const auto& [key, s] : sets_)
    if (key.first == &composite && key.second == env_or) set = s;
  if (!set) {
    set = pipeline_->bind({&composite, bgra_.get(), count_.get(), env_or});
    sets_.emplace_back(std::make_pair(&composite, env_or), set);
  }
  const uint32_t zero[4] = {0, 0, 0, 0};
  count_->upload(zero, sizeof zero);
  Commands cmd(ctx_, 0);
  VkCommandBuffer cb = cmd.begin();
  struct {
    uint32_t count, channel;
    float scale;
    uint32_t raw;
  } push{static_cast<uint32_t>(pixels), static_cast<uint32_t>(channel), std::exp2(exposure),
         (raw ? 1u : 0u) | (env ? 2u : 0u)};
  pipeline_->dispatch(cb, set, &push, static_cast<uint32_t>((pixels + RELIGHT_WG - 1) / RELIGHT_WG));
  // (The window's copy of bgra() into its image comes in a later submission on this queue.)
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
  cmd.submit_and_wait();
  uint32_t counted[4] = {};
  count_->download(counted, sizeof counted);
  return counted[0];
}

}  // namespace relight::gpu
