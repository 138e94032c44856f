// relight_env_frames: times environment frames through the frame engine (what render, shots and
// the window use), since `relight bench` times the local lights only.
//
//   relight_env_frames SCENE XFER [--device cpu|gpu] [--mode prt|irradiance] [--frames N]
//                      [--out FRAME.exr]
//
// The scene is loaded at the transfer's film. Each frame turns the environment by another 7°
// about +Y (so its coefficients are rotated and every pixel relit: nothing is cached), with the
// scene's lights as they are (bench/env.sh's scenes have none). One frame is rendered first and
// not counted (pipelines, first-touch allocations). Prints one line:
//   env frames: DEVICE, MODE, WxH, N frames, median X ms, min Y ms, max Z ms
// --out writes the frame at the scene's own rotation (all its channels, env.R/G/B among them),
// so the irradiance preview, which `relight render` has no option for, can be compared too.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/image.h"
#include "engine/frame_engine.h"
#include "env/env_lighting.h"
#include "gpu/relighter_gpu.h"
#include "scene/scene.h"
#include "transfer/transfer.h"

namespace {

int usage() {
  std::fprintf(stderr,
               "usage: relight_env_frames SCENE XFER [--device cpu|gpu] [--mode prt|irradiance] [--frames N] "
               "[--out FRAME.exr]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace relight;
  if (argc < 3) return usage();
  const std::string scene_path = argv[1], xfer_path = argv[2];
  std::string device = "cpu", mode = "prt", out;
  int frames = 20;
  for (int i = 3; i < argc; i += 2) {
    const std::string o = argv[i];
    if (i + 1 >= argc) return usage();
    const std::string v = argv[i + 1];
    if (o == "--device" && (v == "cpu" || v == "gpu"))
      device = v;
    else if (o == "--mode" && (v == "prt" || v == "irradiance"))
      mode = v;
    else if (o == "--frames" && std::atoi(v.c_str()) > 0)
      frames = std::atoi(v.c_str());
    else if (o == "--out")
      out = v;
    else
      return usage();
  }
  try {
    const auto [w, h] = transfer_film_size(xfer_path);
    const Scene scene = load_scene(scene_path, {w, h, 0});
    if (!scene.environment) throw std::runtime_error(scene_path + ": the scene has no environment");
    const Transfer t = load_transfer(xfer_path);
    check_transfer_for(t, scene, xfer_path);
    const bool gpu = choose_device(device, gpu::GpuRelighter::lit_lights(scene.lights), scene.source);
    FrameEngine engine(scene, t, gpu, EngineOptions{});
    FrameSettings settings;
    settings.env_mode = mode == "prt" ? EnvMode::Prt : EnvMode::Irradiance;
    if (settings.env_mode == EnvMode::Prt && !engine.has_environment())
      throw std::runtime_error(xfer_path + ": the transfer has no environment part");
    const EnvLook look = env_look(*scene.environment);
    settings.env = look;
    const Image& first = engine.render(scene.lights, settings);
    if (!out.empty()) write_exr(out, first, "lin_rec709");
    std::vector<double> ms;
    for (int f = 1; f <= frames; ++f) {
      settings.env->rotation =
          look.rotation * Eigen::AngleAxisd(7.0 * f * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY()).matrix();
      const auto t0 = std::chrono::steady_clock::now();
      engine.render(scene.lights, settings);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    const double median = ms.size() % 2 ? ms[ms.size() / 2] : 0.5 * (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]);
    std::printf("env frames: %s, %s, %dx%d, %d frames, median %.3f ms, min %.3f ms, max %.3f ms\n",
                engine.where().c_str(), mode.c_str(), w, h, frames, median, ms.front(), ms.back());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relight_env_frames: %s\n", e.what());
    return 1;
  }
  return 0;
}
