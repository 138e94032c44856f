#include "core/image.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cstdio>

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
               const std::string& colorspace, const ExrAttributes& attributes) {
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
    for (const auto& [name, value] : attributes.text) spec.attribute(name, value);
    if (attributes.fps_numerator > 0) {
      int fps[2] = {attributes.fps_numerator, attributes.fps_denominator};
      spec.attribute("FramesPerSecond", OIIO::TypeRational, fps);
    }
    if (!out->open(tmp.string(), spec)) fail(path.string(), "", "cannot write: " + out->geterror());
    if (!out->write_image(OIIO::TypeDesc::FLOAT, image.data.data()))
      fail(path.string(), "", "cannot write: " + out->geterror());
    if (!out->close()) fail(path.string(), "", "cannot write: " + out->geterror());
  });
}

void check_image_fits(const std::string& path, int width, int height, int channels) {
  if (width <= 0 || height <= 0 || channels <= 0)
    fail(path, "", "image of " + std::to_string(width) + "x" + std::to_string(height) + " pixels and " +
                       std::to_string(channels) + " channels");
  const double bytes = double(width) * height * channels * sizeof(float);
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  const double memory = pages > 0 && page > 0 ? double(pages) * double(page) : 0;
  if (memory > 0 && bytes > memory) {
    char what[200];
    std::snprintf(what, sizeof what, "a %dx%d image of %d channels needs %.1f GiB as floats, more than this machine's %.1f GiB",
                  width, height, channels, bytes / 1073741824.0, memory / 1073741824.0);
    fail(path, "", what);
  }
}

Image read_exr(const std::filesystem::path& path, bool* integer_pixels) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) fail(path.string(), "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  check_image_fits(path.string(), spec.width, spec.height, spec.nchannels);
  if (integer_pixels) {
    const auto t = spec.format.basetype;
    *integer_pixels = t != OIIO::TypeDesc::FLOAT && t != OIIO::TypeDesc::HALF && t != OIIO::TypeDesc::DOUBLE;
  }
  Image img(spec.width, spec.height, spec.channelnames);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.data.data()))
    fail(path.string(), "", "cannot read image: " + in->geterror());
  in->close();
  return img;
}

std::string read_image_attribute(const std::filesystem::path& path, const std::string& name) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) {
    OIIO::geterror();  // clear the error state
    return {};
  }
  std::string v = in->spec().get_string_attribute(name);
  in->close();
  return v;
}

Image select_channels(const Image& image, const std::vector<std::string>& names) {
  std::vector<int> src;
  for (const auto& n : names) {
    int c = image.channel(n);
    if (c < 0) throw Error("image has no channel '" + n + "'");
    src.push_back(c);
  }
  Image out(image.width, image.height, names);
  size_t n = static_cast<size_t>(image.width) * image.height;
  for (size_t p = 0; p < n; ++p)
    for (size_t k = 0; k < src.size(); ++k)
      out.data[p * src.size() + k] = image.data[p * image.nc() + static_cast<size_t>(src[k])];
  return out;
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
