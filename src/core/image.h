#pragma once
// Multi-channel float images and their files. EXR is always linear Rec.709 (scene-referred);
// PNG previews go through an OCIO display transform (see display.h).
#include <filesystem>
#include <string>
#include <vector>

#include "core/math.h"

namespace relight {

// Planar-interleaved float image: pixel (x, y) channel c at data[(y * width + x) * nc + c],
// row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;
  std::vector<float> data;

  Image() = default;
  Image(int w, int h, std::vector<std::string> names);
  int nc() const { return static_cast<int>(channels.size()); }
  int channel(const std::string& name) const;  // -1 when absent
  float& at(int x, int y, int c) { return data[(static_cast<size_t>(y) * width + x) * nc() + c]; }
  float at(int x, int y, int c) const {
    return data[(static_cast<size_t>(y) * width + x) * nc() + c];
  }
};

// The AOV layout of every image relight renders (docs/DESIGN.md, "EXR output channels").
std::vector<std::string> render_channels();
// render_channels() begins with the channels that the lights change (R, G, B, A, direct,
// indirect: the first kLitChannels); the AOVs after them (albedo, N, Z) are a view's alone.
inline constexpr size_t kLitChannels = 10;

// Extra EXR header attributes: strings (e.g. relight:frameHash) and the frame rate.
struct ExrAttributes {
  std::vector<std::pair<std::string, std::string>> text;
  int fps_numerator = 0, fps_denominator = 1;  // 0: no framesPerSecond attribute
};

// Writes an EXR (half-float-free: full float, ZIP compressed) atomically. `colorspace` names the
// OCIO colour space of the colour channels in the header.
void write_exr(const std::filesystem::path& path, const Image& image, const std::string& colorspace,
               const ExrAttributes& attributes = {});
// (Any format OIIO reads, as float. `integer_pixels`, where given, says whether the file stores
// integer pixels, an 8- or 16-bit PNG, JPEG, TIFF...: display-referred values in [0, 1], by
// convention sRGB-encoded, not scene-linear radiance.)
Image read_exr(const std::filesystem::path& path, bool* integer_pixels = nullptr);
// Throws Error naming `path` where a width x height image of `channels` floats would not fit in
// this machine's memory (its header may say anything: a corrupt or hostile file), so that such a
// file is one error line about it, not an allocation failure blamed on something else.
void check_image_fits(const std::string& path, int width, int height, int channels);
// A string attribute of an image's header; empty when the file, or the attribute, is absent or
// unreadable (never throws: used to decide whether a frame is already complete).
std::string read_image_attribute(const std::filesystem::path& path, const std::string& name);
// The channels `names` of `image`, in that order. Throws Error naming a missing channel.
Image select_channels(const Image& image, const std::vector<std::string>& names);

// Writes an 8-bit RGB(A) PNG atomically from display-referred values in [0, 1].
void write_png(const std::filesystem::path& path, int width, int height,
               const std::vector<float>& rgb);

}  // namespace relight
