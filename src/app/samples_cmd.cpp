// `relight samples`: view and gather samples of a scene, saved or dumped (PLY).
#include "app/samples_cmd.h"

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "core/fileio.h"
#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "scene/raytracer.h"
#include "scene/scene.h"
#include "transfer/precompute.h"

namespace relight {

namespace {

int cmd_samples(const std::string& scene_path, int view_spp, int gather_count, uint64_t seed, float chain_roughness,
                const std::string& view_out, const std::string& gather_out, const std::string& ply,
                int width, int height) {
  if (!view_out.empty()) check_extension(view_out, ".bin", "--view-out");
  if (!gather_out.empty()) check_extension(gather_out, ".bin", "--gather-out");
  if (!ply.empty()) check_extension(ply, ".ply", "--ply");
  if (!view_out.empty() && !gather_out.empty() && same_file(view_out, gather_out))
    fail(gather_out, "--gather-out", "is --view-out too: one would replace the other");
  Scene scene = load_scene(scene_path, {width, height, 0});
  RayTracer rt(scene);
  auto t0 = std::chrono::steady_clock::now();
  ViewSamples vs = make_view_samples(rt, view_spp, seed, chain_roughness);
  std::fprintf(stderr, "view samples: %dx%d x %d = %zu (%zu background), %zu specular chain ends, %.2f s\n", vs.width,
               vs.height, vs.spp, vs.primaries(), vs.background_count(), vs.chains(), seconds_since(t0));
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

struct SamplesArgs {
  std::string scene, view, gather, ply;
  int spp = 0, count = 0, width = 0, height = 0;
  uint64_t seed = 0;
  float chain_roughness = 0;
};

}  // namespace

Command add_samples_command(CLI::App& app, const GlobalOptions&) {
  auto* smp = app.add_subcommand("samples", "Make view and gather samples; save or dump them (PLY)");
  // precompute's defaults and ranges: with the same options, the samples a precompute makes.
  const PrecomputeSettings smp_defaults;
  auto a = std::make_shared<SamplesArgs>();
  a->spp = smp_defaults.view_spp, a->count = smp_defaults.gather_count, a->seed = smp_defaults.seed;
  a->chain_roughness = smp_defaults.chain_roughness;
  smp->add_option("scene", a->scene, "Scene file")->required();
  smp->add_option("--view-spp", a->spp, "View sub-samples per pixel (as precompute's)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  smp->add_option("--gather", a->count, "Gather samples (as precompute's)")
      ->check(CLI::Range(2, kMaxGatherSamples))
      ->capture_default_str();
  smp->add_option("--seed", a->seed, "Random seed (as precompute's)")->capture_default_str();
  smp->add_option("--chain-roughness", a->chain_roughness, "Specular chains below this roughness (as precompute's; 0: none)")
      ->check(finite_in(0.0, 1.0))
      ->capture_default_str();
  smp->add_option("--view-out", a->view, "Save view samples (binary, .bin)");
  smp->add_option("--gather-out", a->gather, "Save gather samples and hierarchy (binary, .bin)");
  smp->add_option("--ply", a->ply, "Dump gather samples as PLY (.ply)");
  add_film_size(smp, a->width, a->height, "the scene's film");
  return {smp, [a] {
    return cmd_samples(a->scene, a->spp, a->count, a->seed, a->chain_roughness, a->view, a->gather, a->ply, a->width, a->height);
  }};
}

}  // namespace relight
