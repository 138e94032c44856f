#pragma once
// The OCIO display transform for PNG previews. The project ships its own small config
// (built-in transforms only, no LUT files, compiled into the binary); `$OCIO` is honoured.
#include <memory>
#include <string>
#include <vector>

namespace relight {

struct DisplayOptions {
  std::string config;  // path to an .ocio file; empty: $OCIO, else the built-in config
  std::string display;  // empty: the config's default display
  std::string view;     // empty: the display's default view
};

class Display {
 public:
  explicit Display(const DisplayOptions& options = {});
  ~Display();
  Display(const Display&) = delete;
  Display& operator=(const Display&) = delete;

  // Converts interleaved linear Rec.709 RGB (scene-referred) to display RGB in place.
  void apply(std::vector<float>& rgb) const;
  // Name of the colour space in the active config that our linear Rec.709 data is tagged with.
  const std::string& input_colorspace() const;
  std::string description() const;  // "config: display / view"
  const std::string& display_name() const;
  const std::string& view_name() const;
  // The active config's displays, and each display's views (for a viewer's menus).
  std::vector<std::string> displays() const;
  std::vector<std::string> views(const std::string& display) const;

  // OCIO's own GPU shader for this display transform: GLSL 4.0 source defining
  // `vec4 <function>(vec4)`. Fails (naming the config) if the transform needs LUT textures or
  // uniforms, which relight's compute path does not bind.
  std::string gpu_shader(const std::string& function) const;

  // The built-in config text (for tests and `relight` users who want to extend it).
  static const char* builtin_config();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relight
