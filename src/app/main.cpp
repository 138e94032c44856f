// relight: one binary, one subcommand per use. Each subcommand reads as its pipeline.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "core/display.h"
#include "core/error.h"
#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "reference/pathtracer.h"
#include "scene/raytracer.h"
#include "scene/scene.h"

using namespace relight;
namespace fs = std::filesystem;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Options every image-producing subcommand shares.
struct ImageOptions {
  int width = 0, height = 0;
  std::string png;  // empty: beside the EXR; "-": none
  bool no_png = false;
  DisplayOptions display;
  void add(CLI::App* app) {
    app->add_option("--width", width, "Override the film width (keeps the vertical fov)")
        ->check(CLI::Range(1, 32768));
    app->add_option("--height", height, "Override the film height")->check(CLI::Range(1, 32768));
    app->add_option("--png", png, "Display-referred PNG preview (default: beside the EXR)");
    app->add_flag("--no-png", no_png, "Write no PNG preview");
    app->add_option("--ocio", display.config, "OCIO config for the preview (default: $OCIO, else built-in)");
    app->add_option("--display", display.display, "OCIO display (default: the config's default)");
    app->add_option("--view", display.view, "OCIO view (default: the display's default)");
  }
};

void check_exr_path(const std::string& out) {
  std::string ext = fs::path(out).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(c));
  if (ext != ".exr") fail(out, "", "output must be an .exr file");
}

// EXR with all AOVs, then the PNG preview of the beauty through the display transform.
void write_outputs(const Image& img, const std::string& out, const ImageOptions& io, bool quiet) {
  Display display(io.display);  // validate the display before spending time writing
  write_exr(out, img, display.input_colorspace());
  if (io.no_png) return;
  std::string png = io.png.empty() ? fs::path(out).replace_extension(".png").string() : io.png;
  std::vector<float> rgb(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t i = 0; i < rgb.size() / 3; ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = img.data[i * img.nc() + c];
  display.apply(rgb);
  write_png(png, img.width, img.height, rgb);
  if (!quiet) std::fprintf(stderr, "wrote %s and %s (%s)\n", out.c_str(), png.c_str(), display.description().c_str());
}

int cmd_reference(const std::string& scene_path, const std::string& out, int spp, uint64_t seed,
                  int max_bounces, const ImageOptions& io, bool quiet) {
  check_exr_path(out);
  Display check_display(io.display);
  LoadOptions lo{io.width, io.height, 0};
  Scene scene = load_scene(scene_path, lo);
  RayTracer rt(scene);
  ReferenceOptions opt;
  opt.spp = spp > 0 ? spp : scene.film.spp;
  opt.seed = seed;
  opt.max_bounces = max_bounces;
  opt.progress = !quiet;
  PathTracer pt(rt, opt);
  auto t0 = std::chrono::steady_clock::now();
  Image img = pt.render();
  double t = seconds_since(t0);
  write_outputs(img, out, io, quiet);
  std::fprintf(stderr, "reference: %dx%d, %d spp, %.2f s, %.3g rays, %.2f Mrays/s\n",
               scene.film.width, scene.film.height, opt.spp, t, double(pt.rays_traced()),
               pt.rays_traced() / t * 1e-6);
  return 0;
}

int cmd_samples(const std::string& scene_path, int view_spp, int gather_count, uint64_t seed,
                const std::string& view_out, const std::string& gather_out, const std::string& ply,
                int width, int height) {
  Scene scene = load_scene(scene_path, {width, height, 0});
  RayTracer rt(scene);
  auto t0 = std::chrono::steady_clock::now();
  ViewSamples vs = make_view_samples(rt, view_spp > 0 ? view_spp : scene.film.spp, seed);
  std::fprintf(stderr, "view samples: %dx%d x %d = %zu (%zu background), %.2f s\n", vs.width,
               vs.height, vs.spp, vs.samples.size(), vs.background_count(), seconds_since(t0));
  if (!view_out.empty()) save_view_samples(view_out, vs);
  t0 = std::chrono::steady_clock::now();
  GatherOptions go;
  go.count = gather_count;
  go.seed = seed;
  GatherSamples gs = make_gather_samples(rt, go);
  std::fprintf(stderr,
               "gather samples: %zu over %.4g units^2 (areas sum to %.4g), spacing %.3g, %zu nodes, %.2f s\n",
               gs.samples.size(), scene.total_area, gs.total_area(), gs.spacing, gs.nodes.size(),
               seconds_since(t0));
  if (!gather_out.empty()) save_gather_samples(gather_out, gs);
  if (!ply.empty()) write_gather_ply(ply, gs);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"relight: fixed-view cinematic relighting with multi-bounce global illumination"};
  app.require_subcommand(1);
  int threads = 0;
  bool quiet = false;
  app.add_option("--threads", threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "No progress bar");

  // reference
  auto* ref = app.add_subcommand("reference", "Path-traced ground truth of a scene (EXR + PNG)");
  std::string ref_scene, ref_out;
  int ref_spp = 0, ref_bounces = 64;
  uint64_t ref_seed = 0;
  ImageOptions ref_io;
  ref->add_option("scene", ref_scene, "Scene file (.json, .gltf, .glb)")->required();
  ref->add_option("-o,--output", ref_out, "Output EXR")->required();
  ref->add_option("--spp", ref_spp, "Samples per pixel (default: the scene's film.spp)")->check(CLI::Range(1, 1 << 24));
  ref->add_option("--seed", ref_seed, "Random seed (same seed, same image)");
  ref->add_option("--max-bounces", ref_bounces, "Longest path in reflections after the first")->check(CLI::Range(0, 4096));
  ref_io.add(ref);

  // samples
  auto* smp = app.add_subcommand("samples", "Make view and gather samples; save or dump them (PLY)");
  std::string smp_scene, smp_view, smp_gather, smp_ply;
  int smp_spp = 0, smp_count = 16384, smp_w = 0, smp_h = 0;
  uint64_t smp_seed = 0;
  smp->add_option("scene", smp_scene, "Scene file")->required();
  smp->add_option("--view-spp", smp_spp, "View sub-samples per pixel (default: film.spp)")->check(CLI::Range(1, 1024));
  smp->add_option("--gather", smp_count, "Number of gather samples")->check(CLI::Range(1, 1 << 26));
  smp->add_option("--seed", smp_seed, "Random seed");
  smp->add_option("--view-out", smp_view, "Save view samples (binary)");
  smp->add_option("--gather-out", smp_gather, "Save gather samples and hierarchy (binary)");
  smp->add_option("--ply", smp_ply, "Dump gather samples as PLY");
  smp->add_option("--width", smp_w, "Override the film width")->check(CLI::Range(1, 32768));
  smp->add_option("--height", smp_h, "Override the film height")->check(CLI::Range(1, 32768));

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error.
    std::fprintf(stderr, "relight: error: %s (see relight --help)\n", e.what());
    return 2;
  }
  try {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    if (*ref) return cmd_reference(ref_scene, ref_out, ref_spp, ref_seed, ref_bounces, ref_io, quiet);
    if (*smp)
      return cmd_samples(smp_scene, smp_spp, smp_count, smp_seed, smp_view, smp_gather, smp_ply, smp_w, smp_h);
  } catch (const Error& e) {
    std::fprintf(stderr, "relight: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relight: error: %s\n", e.what());
    return 1;
  }
  return 1;
}
