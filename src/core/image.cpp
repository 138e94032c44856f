#include "core/image.h"

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "core/fileio.h"

namespace relight {

Image::Image(int w, int h, std::vector<std::string> names)
    : width(w), height(h), channels(std::move(names)) {
  data.assign(static_cast<size_t>(w) * h * channels.size(), 0.0f);
}

int Image::channel(const std::string& name) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == name) return static_cast<int>(i);
  return -1;
}

std::vector<std::string> render_channels() {
  return {"R",          "G",          "B",          "A",       "direct.R", "direct.G",
          "direct.B",   "indirect.R", "indirect.G", "indirect.B", "albedo.R", "albedo.G",
          "albedo.B",   "N.X",        "N.Y",        "N.Z",       "Z"};
}

void write_exr(const std::filesystem::path& path, const Image& image,
               const std::string& colorspace) {
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    auto out = OIIO::ImageOutput::create(tmp.string());
    if (!out) fail(path.string(), "", "cannot create EXR writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(image.width, image.height, image.nc(), OIIO::TypeDesc::FLOAT);
    spec.channelnames = image.channels;
    spec.alpha_channel = image.channel("A");
    spec.z_channel = image.channel("Z");
    spec.attribute("compression", "zip");
    spec.attribute("oiio:ColorSpace", colorspace);
    spec.attribute("Software", "relight");
    if (!out->open(tmp.string(), spec)) fail(path.string(), "", "cannot write: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, image.data.data()))
      fail(path.string(), "", "cannot write: " + out->geterror());
    if (!out->close()) fail(path.string(), "", "cannot write: " + out->geterror());
  });
}

Image read_exr(const std::filesystem::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path.string(), "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image img(spec.width, spec.height, spec.channelnames);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.data.data()))
    fail(path.string(), "", "cannot read image: " + in->geterror());
  in->close();
  return img;
}

void write_png(const std::filesystem::path& path, int width, int height,
               const std::vector<float>& rgb) {
  std::vector<uint8_t> bytes(rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i)
    bytes[i] = static_cast<uint8_t>(clamp01(std::isfinite(rgb[i]) ? rgb[i] : 0.0f) * 255.0f + 0.5f);
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    auto out = OIIO::ImageOutput::create(tmp.string());
    if (!out) fail(path.string(), "", "cannot create PNG writer: " + OIIO::geterror());
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::UINT8, bytes.data()) ||
        !out->close())
      fail(path.string(), "", "cannot write: " + out->geterror());
  });
}

}  // namespace relight
