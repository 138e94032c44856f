// `relight reference`: path-traced ground truth of a scene (EXR + PNG), resumable.
#include "app/reference_cmd.h"

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>

#include "core/display.h"
#include "core/error.h"
#include "core/fileio.h"
#include "reference/pathtracer.h"
#include "scene/raytracer.h"
#include "scene/scene.h"

namespace relight {

namespace fs = std::filesystem;

namespace {

// What a reference image's pixels depend on besides the sample count and seed: the scene
// (geometry, materials, camera, film, environment), its lights and the path length.
std::string reference_hash(const Scene& scene, int max_bounces) {
  ByteWriter w;
  w.put(scene_hash(scene));  // (the geometry, materials, camera and film)
  if (scene.environment) {    // (not in scene_hash: no transfer depends on it)
    const Environment& e = *scene.environment;
    w.put(fnv1a(e.image.data.data(), e.image.data.size() * sizeof(float)));
    w.put<int32_t>(e.image.width), w.put(e.intensity), w.put(e.rotation);
    for (const auto& row : e.orientation.m) w.put(row);  // (an axis-and-angle rotation)
    // Its exposure, tint and on/off only where not the defaults (earlier hashes unchanged).
    if (e.exposure != 0 || !(e.tint.x == 1 && e.tint.y == 1 && e.tint.z == 1) || !e.enabled)
      w.put(e.exposure), w.put(e.tint), w.put<uint8_t>(e.enabled);
  }
  put_lights(w, scene.lights);
  w.put<int32_t>(max_bounces);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016" PRIx64, fnv1a(w.bytes().data(), w.bytes().size()));
  return hex;
}

struct ReferenceArgs {
  std::string scene, out;
  int spp = 0, max_bounces = 64;
  uint64_t seed = 0;
  std::string strategy = "pt";
  bool resume = false, standins = false;
  float chain_roughness = kDefaultChainRoughness;
  ImageOptions io;
};

// A reference EXR carries its sample count, seed and reference_hash(), so `--resume` can add
// samples to it: the existing image is the mean of samples [0, n0); samples [n0, spp) are
// rendered as a continuation and the two are weighted n0 : (spp - n0). Long references are so
// made in steps that each leave a complete, valid image (a farm can also stop and restart).
int cmd_reference(const ReferenceArgs& a, bool quiet) {
  check_exr_path(a.out);
  if (!a.io.png.empty()) check_extension(a.io.png, ".png", "--png");  // (--no-png excludes it)
  Display check_display(a.io.display);
  LoadOptions lo{a.io.width, a.io.height, 0};
  Scene scene = load_scene(a.scene, lo);
  RayTracer rt(scene);
  ReferenceOptions opt;
  opt.spp = a.spp > 0 ? a.spp : scene.film.spp;
  opt.seed = a.seed;
  opt.max_bounces = a.max_bounces;
  opt.progress = !quiet;
  opt.strategy = parse_strategy(a.strategy, "--strategy");
  opt.standins = a.standins;
  opt.standin_chain_roughness = a.chain_roughness;
  if (a.standins && opt.strategy != ReferenceStrategy::PathTracing)
    throw Error("--standins: is for --strategy pt (the transfer's model has no light paths to weigh against)");
  // (the stand-in model, in the header: "off" or the chain roughness it was rendered with)
  char standins_value[32] = "off";
  if (a.standins) std::snprintf(standins_value, sizeof standins_value, "%g", double(a.chain_roughness));
  const std::string hash = reference_hash(scene, a.max_bounces);
  Image earlier;
  if (a.resume && fs::exists(a.out)) {
    const std::string have_hash = read_image_attribute(a.out, "relight:referenceHash");
    const std::string have_spp = read_image_attribute(a.out, "relight:spp");
    const std::string have_seed = read_image_attribute(a.out, "relight:seed");
    if (have_hash.empty() || have_spp.empty() || have_seed.empty())
      throw Error(a.out + ": --resume: not a relight reference (no relight:spp/seed/referenceHash in its header)");
    if (have_hash != hash)
      throw Error(a.out + ": --resume: made for another scene, film, light setup or --max-bounces (referenceHash " +
                  have_hash + ", this one " + hash + ")");
    if (have_seed != std::to_string(a.seed))
      throw Error(a.out + ": --resume: rendered with --seed " + have_seed + ", not " + std::to_string(a.seed));
    // (references from before there were strategies have no relight:strategy: they are pt's)
    std::string have_strategy = read_image_attribute(a.out, "relight:strategy");
    if (have_strategy.empty()) have_strategy = "pt";
    if (have_strategy != a.strategy)
      throw Error(a.out + ": --resume: rendered with --strategy " + have_strategy + ", not " + a.strategy +
                  " (the two halves would be different estimators)");
    std::string have_standins = read_image_attribute(a.out, "relight:standins");
    if (have_standins.empty()) have_standins = "off";
    if (have_standins != standins_value)
      throw Error(a.out + ": --resume: rendered with stand-ins " + have_standins + ", not " + standins_value +
                  " (the two halves would estimate different images)");
    const int n0 = std::stoi(have_spp);
    if (n0 >= opt.spp) {
      std::fprintf(stderr, "reference: %s already has %d spp (asked for %d): left as it is\n", a.out.c_str(), n0,
                   opt.spp);
      return 0;
    }
    earlier = read_exr(a.out);
    if (earlier.width != scene.film.width || earlier.height != scene.film.height)
      throw Error(a.out + ": --resume: " + std::to_string(earlier.width) + "x" + std::to_string(earlier.height) +
                  ", not this film's size");
    earlier = select_channels(earlier, reference_channels(scene));
    opt.first_sample = n0;
  } else if (a.resume && !quiet) {
    std::fprintf(stderr, "note: %s does not exist yet: --resume renders all %d samples\n", a.out.c_str(), opt.spp);
  }
  PathTracer pt(rt, opt);
  auto t0 = std::chrono::steady_clock::now();
  Image img = pt.render();
  double t = seconds_since(t0);
  if (opt.first_sample > 0) {
    const double w0 = double(opt.first_sample) / opt.spp;
    for (size_t i = 0; i < img.data.size(); ++i)
      img.data[i] = static_cast<float>(w0 * earlier.data[i] + (1.0 - w0) * img.data[i]);
  }
  ExrAttributes attrs;
  attrs.text = {{"relight:spp", std::to_string(opt.spp)},
                {"relight:seed", std::to_string(a.seed)},
                {"relight:referenceHash", hash},
                {"relight:maxBounces", std::to_string(a.max_bounces)},
                {"relight:strategy", strategy_name(opt.strategy)},
                {"relight:standins", standins_value}};
  write_outputs(img, a.out, a.io, quiet, nullptr, attrs);
  std::fprintf(stderr, "reference: %dx%d, %d spp%s, %.3f s, %.3g rays, %.2f Mrays/s (--strategy %s%s)\n",
               scene.film.width, scene.film.height, opt.spp,
               opt.first_sample > 0 ? (" (" + std::to_string(opt.spp - opt.first_sample) + " added)").c_str() : "",
               t, double(pt.rays_traced()), pt.rays_traced() / t * 1e-6, strategy_name(opt.strategy),
               a.standins ? ", stand-ins" : "");
  return 0;
}

}  // namespace

Command add_reference_command(CLI::App& app, const GlobalOptions& global) {
  auto* ref = app.add_subcommand("reference", "Path-traced ground truth of a scene (EXR + PNG)");
  auto ra_ref = std::make_shared<ReferenceArgs>();
  ref->add_option("scene", ra_ref->scene, "Scene file (.json, .gltf, .glb)")->required();
  ref->add_option("-o,--output", ra_ref->out, "Output EXR")->required();
  ref->add_option("--spp", ra_ref->spp, "Samples per pixel (default: the scene's film.spp)")->check(CLI::Range(1, 1 << 24));
  ref->add_option("--seed", ra_ref->seed, "Random seed (same seed, same image)");
  ref->add_option("--max-bounces", ra_ref->max_bounces, "Longest path in reflections after the first")->check(CLI::Range(0, 4096));
  ref->add_option("--strategy", ra_ref->strategy,
                  "Estimator: pt (camera paths with next-event estimation) or bidir (those and light paths "
                  "connected to the camera, by multiple importance sampling: converges where light reaches "
                  "diffuse surfaces by way of glossy ones)")
      ->check(CLI::IsMember({"pt", "bidir"}))
      ->capture_default_str();
  ref->add_flag("--standins", ra_ref->standins,
                "The transfer's model of light (a diagnostic, pt only): after the first reflection, surfaces "
                "reflect as the gather samples' Lambertian stand-ins (the BRDF's directional albedo), except along "
                "near-mirror specular chains. Against the full reference: what the gather samples cannot carry");
  ref->add_option("--chain-roughness", ra_ref->chain_roughness,
                  "With --standins: the precompute's --chain-roughness (near-mirrors whose chains keep the BRDF)")
      ->check(CLI::Range(0.0f, 1.0f))
      ->capture_default_str();
  ref->add_flag("--resume", ra_ref->resume,
                "Add samples to an existing output (same scene, lights, seed) up to --spp instead of starting over");
  ra_ref->io.add(ref, "the scene's film");
  return {ref, [ra_ref, &global] { return cmd_reference(*ra_ref, global.quiet); }};
}

}  // namespace relight
