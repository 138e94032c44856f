// black_exr FILE.exr...: overwrites each EXR with an all-black image of the same size, channels
// and header (every pixel value 0), through a temporary renamed over it. The "black" fake relight
// (tests/fake_relight/black_relight.sh) runs the real binary and then blackens its outputs, to
// prove that each harness fails on a relight that writes black images.
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: black_exr FILE.exr...\n");
    return 2;
  }
  for (int i = 1; i < argc; ++i) {
    std::string path = argv[i];
    OIIO::ImageSpec spec;
    {
      auto in = OIIO::ImageInput::open(path);
      if (!in) {
        std::fprintf(stderr, "black_exr: %s: %s\n", path.c_str(), OIIO::geterror().c_str());
        return 2;
      }
      spec = in->spec();
      in->close();
    }
    spec.tile_width = spec.tile_height = spec.tile_depth = 0;  // write scanlines
    std::vector<float> zeros(static_cast<size_t>(spec.width) * spec.height * spec.nchannels, 0.0f);
    std::string tmp = path + ".black.tmp.exr";
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out || !out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, zeros.data()) || !out->close()) {
      std::fprintf(stderr, "black_exr: %s: cannot write %s\n", path.c_str(), tmp.c_str());
      std::remove(tmp.c_str());
      return 2;
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
      std::fprintf(stderr, "black_exr: %s: cannot replace it\n", path.c_str());
      return 2;
    }
  }
  return 0;
}
