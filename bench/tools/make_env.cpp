// relight_make_env: the environment benchmark's known-answer maps, and block means of images.
//
//   relight_make_env constant OUT.exr [W H]   L = 1 everywhere
//   relight_make_env sky OUT.exr [W H]        a linear sky: ground 0.05, zenith (0.35, 0.55, 1.0)
//   relight_make_env sun OUT.exr [W H]        that sky plus a 3° sun disc of radiance 400 (warm
//                                             white) at 40° elevation, towards -Z and +X
//   relight_make_env clean IN.exr OUT.exr     IN's R, G, B with negative and non-finite values set
//                                             to 0 (some of blender-data's maps hold a few, which
//                                             relight refuses), what was changed printed on stdout
//   relight_make_env blocks IN.exr N...       for each N, IN_bN.exr beside IN: every channel of IN
//                                             averaged over N×N blocks (the film cut to multiples
//                                             of N), so that a comparison of two renders measures
//                                             less of the reference's per-pixel noise
//
// W H default to 512 256. Maps are lat-long EXRs in the layout scene/scene.h's Environment
// reads (sh/known_envs.h); only bench/env.sh uses this tool.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <numbers>
#include <string>

#include <Eigen/Core>

#include "core/image.h"
#include "sh/known_envs.h"

namespace {

using relight::Image;
using relight::Vec3;

const Vec3 kGround(0.05f, 0.05f, 0.05f);
const Vec3 kZenith(0.35f, 0.55f, 1.0f);

Image sun_environment(int w, int h) {
  const double elevation = 40.0 * std::numbers::pi / 180.0;
  const double radius = 3.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d dir =
      Eigen::Vector3d(0.6, std::tan(elevation), -0.8).normalized();  // |xz| = 1 before normalising
  const Vec3 sun(400.0f, 380.0f, 340.0f);
  const Image sky = relight::sh::sky_gradient_environment(w, h, kGround, kZenith);
  Image disc = relight::sh::disc_environment(w, h, dir, radius, sun);
  for (size_t i = 0; i < disc.data.size(); ++i) disc.data[i] += sky.data[i];
  return disc;
}

Image blocks(const Image& in, int n) {
  const int w = in.width / n, h = in.height / n, nc = in.nc();
  if (w == 0 || h == 0) throw std::runtime_error("blocks: the image is smaller than one block");
  Image out(w, h, in.channels);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < nc; ++c) {
        double sum = 0;
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) sum += in.at(x * n + i, y * n + j, c);
        out.at(x, y, c) = static_cast<float>(sum / (n * n));
      }
  return out;
}

// IN's R, G and B with every negative or non-finite value set to 0, and what was changed.
struct Cleaned {
  Image map;
  size_t negative = 0, non_finite = 0;
  float lowest = 0, highest = 0;  // the most negative value, the largest
};
Cleaned clean(const Image& in) {
  Cleaned c{relight::select_channels(in, {"R", "G", "B"})};
  for (float& v : c.map.data) {
    if (!std::isfinite(v))
      v = 0, ++c.non_finite;
    else if (v < 0)
      c.lowest = std::min(c.lowest, v), v = 0, ++c.negative;
    c.highest = std::max(c.highest, v);
  }
  return c;
}

int usage() {
  std::fprintf(stderr,
               "usage: relight_make_env constant|sky|sun OUT.exr [W H]\n"
               "       relight_make_env clean IN.exr OUT.exr\n"
               "       relight_make_env blocks IN.exr N...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return usage();
  const std::string what = argv[1];
  try {
    if (what == "blocks") {
      const std::string in = argv[2];
      if (argc < 4 || in.size() < 5 || in.substr(in.size() - 4) != ".exr") return usage();
      const Image image = relight::read_exr(in);
      for (int i = 3; i < argc; ++i) {
        const int n = std::atoi(argv[i]);
        if (n < 1) return usage();
        const std::string out = in.substr(0, in.size() - 4) + "_b" + std::to_string(n) + ".exr";
        relight::write_exr(out, blocks(image, n), "lin_rec709");
      }
      return 0;
    }
    if (what == "clean") {
      if (argc != 4) return usage();
      const Cleaned c = clean(relight::read_exr(argv[2]));
      relight::write_exr(argv[3], c.map, "lin_rec709");
      std::printf("%dx%d, largest value %g; %zu negative values (lowest %g), %zu non-finite: set to 0\n",
                  c.map.width, c.map.height, c.highest, c.negative, c.lowest, c.non_finite);
      return 0;
    }
    if (argc != 3 && argc != 5) return usage();
    const int w = argc == 5 ? std::atoi(argv[3]) : 512, h = argc == 5 ? std::atoi(argv[4]) : 256;
    if (w < 2 || h < 1) return usage();
    Image map;
    if (what == "constant")
      map = relight::sh::constant_environment(w, h, Vec3(1.0f));
    else if (what == "sky")
      map = relight::sh::sky_gradient_environment(w, h, kGround, kZenith);
    else if (what == "sun")
      map = sun_environment(w, h);
    else
      return usage();
    relight::write_exr(argv[2], map, "lin_rec709");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relight_make_env: %s\n", e.what());
    return 1;
  }
  return 0;
}
