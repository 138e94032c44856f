#include "core/display.h"

#include <OpenColorIO/OpenColorIO.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "core/error.h"

namespace OCIO = OCIO_NAMESPACE;

namespace relight {

// Scene-linear Rec.709 in; "Standard" is the piecewise sRGB encoding (IEC 61966-2-1) with
// values clamped to [0, 1]; "Raw" passes data through.
static const char* kBuiltinConfig = R"(ocio_profile_version: 2.1
name: relight-builtin
description: relight's built-in display config (built-in transforms only)
search_path: ""
strictparsing: true
luma: [0.2126, 0.7152, 0.0722]
roles:
  default: Linear Rec.709 (sRGB)
  scene_linear: Linear Rec.709 (sRGB)
  data: Raw
  color_picking: sRGB - Display
  texture_paint: sRGB - Display
  matte_paint: sRGB - Display
  compositing_log: Linear Rec.709 (sRGB)
  color_timing: Linear Rec.709 (sRGB)
file_rules:
  - !<Rule> {name: Default, colorspace: Linear Rec.709 (sRGB)}
displays:
  sRGB:
    - !<View> {name: Standard, colorspace: sRGB - Display}
    - !<View> {name: Raw, colorspace: Raw}
active_displays: [sRGB]
active_views: [Standard, Raw]
colorspaces:
  - !<ColorSpace>
    name: Linear Rec.709 (sRGB)
    family: Scene-linear
    encoding: scene-linear
    isdata: false
    description: scene-referred linear, Rec.709 primaries, D65
  - !<ColorSpace>
    name: sRGB - Display
    family: Display
    encoding: sdr-video
    isdata: false
    description: piecewise sRGB encoding of Rec.709 primaries
    from_scene_reference: !<GroupTransform>
      children:
        - !<RangeTransform> {min_in_value: 0, max_in_value: 1, min_out_value: 0, max_out_value: 1}
        - !<ExponentWithLinearTransform> {gamma: 2.4, offset: 0.055, direction: inverse}
  - !<ColorSpace>
    name: Raw
    family: Utility
    encoding: data
    isdata: true
)";

const char* Display::builtin_config() { return kBuiltinConfig; }

struct Display::Impl {
  OCIO::ConstConfigRcPtr config;
  OCIO::ConstProcessorRcPtr processor;
  OCIO::ConstCPUProcessorRcPtr cpu;
  std::string source, input, display, view;
};

Display::Display(const DisplayOptions& options) : impl_(std::make_unique<Impl>()) {
  try {
    const char* env = std::getenv("OCIO");
    if (!options.config.empty()) {
      impl_->config = OCIO::Config::CreateFromFile(options.config.c_str());
      impl_->source = options.config;
    } else if (env && *env) {
      impl_->config = OCIO::Config::CreateFromEnv();
      impl_->source = std::string("$OCIO=") + env;
    } else {
      std::istringstream in(kBuiltinConfig);
      impl_->config = OCIO::Config::CreateFromStream(in);
      impl_->source = "built-in";
    }
  } catch (const OCIO::Exception& e) {
    fail(options.config.empty() ? "$OCIO" : options.config, "", std::string("OCIO config: ") + e.what());
  }
  const auto& cfg = impl_->config;
  // Our images are linear Rec.709; find that colour space in whatever config is active.
  for (const char* name : {"Linear Rec.709 (sRGB)", "lin_rec709", "Utility - Linear - sRGB",
                           "lin_srgb", "Linear sRGB"}) {
    if (cfg->getColorSpace(name)) {
      impl_->input = cfg->getColorSpace(name)->getName();
      break;
    }
  }
  if (impl_->input.empty())
    fail(impl_->source, "colorspaces",
         "OCIO config has no linear Rec.709 colour space (looked for 'Linear Rec.709 (sRGB)', "
         "'lin_rec709')");
  impl_->display = options.display.empty() ? cfg->getDefaultDisplay() : options.display;
  bool found = false;
  for (int i = 0; i < cfg->getNumDisplays(); ++i)
    if (impl_->display == cfg->getDisplay(i)) found = true;
  if (!found) fail(impl_->source, "display", "no display named '" + impl_->display + "'");
  impl_->view = options.view.empty() ? cfg->getDefaultView(impl_->display.c_str()) : options.view;
  found = false;
  for (int i = 0; i < cfg->getNumViews(impl_->display.c_str()); ++i)
    if (impl_->view == cfg->getView(impl_->display.c_str(), i)) found = true;
  if (!found)
    fail(impl_->source, "view",
         "display '" + impl_->display + "' has no view named '" + impl_->view + "'");
  try {
    auto t = OCIO::DisplayViewTransform::Create();
    t->setSrc(impl_->input.c_str());
    t->setDisplay(impl_->display.c_str());
    t->setView(impl_->view.c_str());
    impl_->processor = cfg->getProcessor(t);
    impl_->cpu = impl_->processor->getDefaultCPUProcessor();
  } catch (const OCIO::Exception& e) {
    fail(impl_->source, "", std::string("OCIO: ") + e.what());
  }
}

Display::~Display() = default;

void Display::apply(std::vector<float>& rgb) const {
  if (rgb.empty()) return;
  // In slices on every core (OCIO's CPU processor is immutable once made: apply is const and
  // keeps no state). One thread took ~15 ms for a 512x512 frame here (a powf a channel), most
  // of the time between the frames `relight view --device cpu` presents.
  const size_t pixels = rgb.size() / 3, slice = 8192;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, (pixels + slice - 1) / slice), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const size_t first = i * slice, n = std::min(slice, pixels - first);
      OCIO::PackedImageDesc desc(rgb.data() + 3 * first, static_cast<long>(n), 1, 3);
      impl_->cpu->apply(desc);
    }
  });
}

std::string Display::gpu_shader(const std::string& function) const {
  try {
    auto desc = OCIO::GpuShaderDesc::CreateShaderDesc();
    desc->setLanguage(OCIO::GPU_LANGUAGE_GLSL_4_0);
    desc->setFunctionName(function.c_str());
    desc->setResourcePrefix("ocio_");
    impl_->processor->getDefaultGPUProcessor()->extractGpuShaderInfo(desc);
    if (desc->getNumTextures() || desc->getNum3DTextures() || desc->getNumUniforms())
      fail(impl_->source, impl_->display + " / " + impl_->view,
           "this display transform needs LUT textures or uniforms, which the GPU display pass does not bind");
    return desc->getShaderText();
  } catch (const OCIO::Exception& e) {
    fail(impl_->source, "", std::string("OCIO GPU shader: ") + e.what());
  }
}

const std::string& Display::input_colorspace() const { return impl_->input; }

const std::string& Display::display_name() const { return impl_->display; }
const std::string& Display::view_name() const { return impl_->view; }

std::vector<std::string> Display::displays() const {
  std::vector<std::string> out;
  for (int i = 0; i < impl_->config->getNumDisplays(); ++i) out.push_back(impl_->config->getDisplay(i));
  return out;
}

std::vector<std::string> Display::views(const std::string& display) const {
  std::vector<std::string> out;
  for (int i = 0; i < impl_->config->getNumViews(display.c_str()); ++i)
    out.push_back(impl_->config->getView(display.c_str(), i));
  return out;
}

std::string Display::description() const {
  return impl_->source + ": " + impl_->display + " / " + impl_->view;
}

}  // namespace relight
