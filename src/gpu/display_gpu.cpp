#include "gpu/display_gpu.h"

#include <glslang/Public/ResourceLimits.h>
#include <glslang/Public/ShaderLang.h>
#include <glslang/SPIRV/GlslangToSpv.h>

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

}  // namespace relight::gpu
