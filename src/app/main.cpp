// relight: one binary, one subcommand per use. Each subcommand reads as its pipeline.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <regex>

#include "core/display.h"
#include "core/error.h"
#include "core/fileio.h"
#include "app/bench.h"
#include "app/common.h"
#include "app/compare_cmd.h"
#include "app/render_cmd.h"
#include "gpu/relighter_gpu.h"
#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "scene/shading.h"
#include "reference/pathtracer.h"
#include "scene/raytracer.h"
#include "scene/scene.h"
#include "transfer/precompute.h"
#include "transfer/transfer.h"

using namespace relight;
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
  bool resume = false;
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
    earlier = select_channels(earlier, render_channels());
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
                {"relight:maxBounces", std::to_string(a.max_bounces)}};
  write_outputs(img, a.out, a.io, quiet, nullptr, attrs);
  std::fprintf(stderr, "reference: %dx%d, %d spp%s, %.3f s, %.3g rays, %.2f Mrays/s\n",
               scene.film.width, scene.film.height, opt.spp,
               opt.first_sample > 0 ? (" (" + std::to_string(opt.spp - opt.first_sample) + " added)").c_str() : "",
               t, double(pt.rays_traced()), pt.rays_traced() / t * 1e-6);
  return 0;
}

int cmd_samples(const std::string& scene_path, int view_spp, int gather_count, uint64_t seed,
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
  ViewSamples vs = make_view_samples(rt, view_spp, seed);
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

// "A:B" -> [A, B).
std::pair<uint32_t, uint32_t> parse_rows(const std::string& text) {
  auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("");
    size_t used = 0;
    unsigned long a = std::stoul(text.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("");
    unsigned long b = std::stoul(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1 || a >= b || b > UINT32_MAX) throw std::invalid_argument("");
    return {static_cast<uint32_t>(a), static_cast<uint32_t>(b)};
  } catch (const std::exception&) {
    fail("", "--rows", "'" + text + "' is not a row range A:B with A < B");
  }
}

int cmd_precompute(const std::string& scene_path, const std::string& out, PrecomputeSettings s,
                   const std::string& rows, int width, int height, bool reuse, bool quiet) {
  if (fs::path(out).extension() != ".xfer") fail(out, "", "output must be a .xfer file");
  Scene scene = load_scene(scene_path, {width, height, 0});
  warn_if_environment(scene);
  uint32_t a = 0, b = UINT32_MAX;
  if (!rows.empty()) std::tie(a, b) = parse_rows(rows);
  if (reuse && fs::exists(out)) {
    // Reuse only an intact transfer for this very scene, film and settings, holding the rows
    // asked for: the whole transfer, or with --rows that slice (a farm's rerun skips its
    // finished slices).
    try {
      Transfer old = load_transfer(out);
      check_transfer_scene(old, scene, out);
      const bool same_rows = rows.empty() ? old.complete()
                                          : old.row_begin == a && old.row_end == std::min(b, old.total_rows);
      const std::string what = rows.empty() ? "" : " and rows " + rows;
      if (std::memcmp(&old.settings, &s, sizeof s) == 0 && same_rows) {
        std::fprintf(stderr, "precompute: %s is up to date for %s (same scene, film, settings%s): reused\n",
                     out.c_str(), scene_path.c_str(), what.c_str());
        return 0;
      }
      std::fprintf(stderr, "note: %s was made with other settings or rows; recomputing\n", out.c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "note: existing %s is not usable (%s); recomputing\n", out.c_str(), e.what());
    }
  }
  RayTracer rt(scene);
  PrecomputeStats st;
  auto t0 = std::chrono::steady_clock::now();
  Transfer t = precompute(rt, s, a, b, !quiet, &st);
  save_transfer(out, t);
  double total = seconds_since(t0);
  std::fprintf(stderr,
               "precompute: %dx%d, samples %.2f s, F %zu rows %.2f s (%.2f Mrays/s), M %zu rows %.2f s "
               "(%.2f Mrays/s), total %.2f s, %.1f MiB\n",
               scene.film.width, scene.film.height, st.seconds_samples, t.F.rows(), st.seconds_f,
               st.rays_f / std::max(1e-9, st.seconds_f) * 1e-6, t.M.rows(), st.seconds_m,
               st.rays_m / std::max(1e-9, st.seconds_m) * 1e-6, total,
               static_cast<double>(fs::file_size(out)) / (1 << 20));
  return 0;
}

int cmd_merge(const std::string& out, const std::vector<std::string>& parts) {
  for (const auto& p : parts)
    if (same_file(out, p)) fail(out, "-o", "is one of the slices: the merged file would replace it");
  std::vector<Transfer> ts;
  for (const auto& p : parts) ts.push_back(load_transfer(p));
  Transfer t = merge_transfers(std::move(ts), parts);
  save_transfer(out, t);
  std::fprintf(stderr, "merged %zu slices into %s (%u rows)\n", parts.size(), out.c_str(), t.total_rows);
  return 0;
}

int cmd_info(const std::string& path, int coeffs, int coeffs_m, bool json) {
  Transfer t = load_transfer(path);
  if (json || coeffs > 0 || coeffs_m > 0) {
    // The size the file would have with F (M) truncated to K: what `precompute --coeffs K`
    // writes, since rows are stored most-important-first.
    double file = static_cast<double>(fs::file_size(path));
    double f_full = static_cast<double>(t.F.bytes()), m_full = static_cast<double>(t.M.bytes());
    if (coeffs > 0) t.F = t.F.truncated(static_cast<size_t>(coeffs));
    if (coeffs_m > 0) t.M = t.M.truncated(static_cast<size_t>(coeffs_m));
    double size = file - f_full - m_full + t.F.bytes() + t.M.bytes();
    if (json) {
      nlohmann::json j = {{"file", path}, {"file_bytes", file}, {"bytes", size}, {"f_bytes", t.F.bytes()},
                          {"m_bytes", t.M.bytes()}, {"f_rows", t.F.rows()}, {"f_coefficients", t.F.coefficients()},
                          {"m_coefficients", t.M.coefficients()}};
      std::printf("%s\n", j.dump().c_str());
      return 0;
    }
    std::printf("%s truncated to K = %d (F), %d (M): %.1f MiB\n", path.c_str(), coeffs, coeffs_m, size / (1 << 20));
  }
  std::printf("%s: relight transfer, format version %u, %.1f MiB\n%s", path.c_str(), kTransferVersion,
              static_cast<double>(fs::file_size(path)) / (1 << 20), describe_transfer(t).c_str());
  return 0;
}

// Lists the Vulkan devices and why each was chosen or rejected; exit 0 when one is usable.
int cmd_devices() {
  std::string why;
  if (!gpu::Context::available(&why)) {
    std::printf("no usable Vulkan device: %s\n", why.c_str());
    return 1;
  }
  gpu::Context ctx;
  for (const auto& d : ctx.devices())
    std::printf("%s %s: %s\n", d.chosen ? "*" : " ", d.name.c_str(), d.reason.c_str());
  std::printf("subgroup size %u, timestamp period %.3g ns\n", ctx.subgroup_size(), ctx.timestamp_period_ns());
  std::printf("shadows: %s\n", ctx.raster() ? "raster shadow maps (rays for lights whose views do not fit)"
                                            : ("shadow rays (no raster shadow maps: " + ctx.raster_note() + ")").c_str());
  std::printf("loads: %s (max %u texels per buffer)\n",
              ctx.texel_loads() ? "texel buffers (a CPU device: storage-buffer loads are lane by lane)" : "storage buffers",
              ctx.max_texel_elements());
  return 0;
}

// Options of `sub` that would do nothing in this run: the first one given fails, saying `why`.
void refuse_given(CLI::App* sub, std::initializer_list<const char*> options, const std::string& why) {
  for (const char* option : options)
    if (sub->get_option(option)->count() > 0) fail("", option, why);
}

// CLI11's messages, where one reads as an internal detail, in the words of the rest: an option
// given twice ("--paths: At Most 1 required but received 2") is refused, not taken last-wins.
std::string plain_parse_error(const std::string& what) {
  static const std::regex twice(R"(^(.*): At Most 1 required but received ([0-9]+)$)");
  std::smatch m;
  if (std::regex_match(what, m, twice)) return m[1].str() + ": given " + m[2].str() + " times (give it once)";
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  remove_temporaries_on_signals();
  CLI::App app{"relight: fixed-view cinematic relighting with multi-bounce global illumination"};
  app.require_subcommand(1);
  app.fallthrough();  // the global options (-q, --threads) may follow the subcommand too
  int threads = 0;
  bool quiet = false;
  app.add_option("--threads", threads, "Worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "No progress bar");

  // reference
  auto* ref = app.add_subcommand("reference", "Path-traced ground truth of a scene (EXR + PNG)");
  ReferenceArgs ra_ref;
  ref->add_option("scene", ra_ref.scene, "Scene file (.json, .gltf, .glb)")->required();
  ref->add_option("-o,--output", ra_ref.out, "Output EXR")->required();
  ref->add_option("--spp", ra_ref.spp, "Samples per pixel (default: the scene's film.spp)")->check(CLI::Range(1, 1 << 24));
  ref->add_option("--seed", ra_ref.seed, "Random seed (same seed, same image)");
  ref->add_option("--max-bounces", ra_ref.max_bounces, "Longest path in reflections after the first")->check(CLI::Range(0, 4096));
  ref->add_flag("--resume", ra_ref.resume,
                "Add samples to an existing output (same scene, lights, seed) up to --spp instead of starting over");
  ra_ref.io.add(ref, "the scene's film");

  // samples
  auto* smp = app.add_subcommand("samples", "Make view and gather samples; save or dump them (PLY)");
  std::string smp_scene, smp_view, smp_gather, smp_ply;
  // precompute's defaults and ranges: with the same options, the samples a precompute makes.
  const PrecomputeSettings smp_defaults;
  int smp_spp = smp_defaults.view_spp, smp_count = smp_defaults.gather_count, smp_w = 0, smp_h = 0;
  uint64_t smp_seed = smp_defaults.seed;
  smp->add_option("scene", smp_scene, "Scene file")->required();
  smp->add_option("--view-spp", smp_spp, "View sub-samples per pixel (as precompute's)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  smp->add_option("--gather", smp_count, "Gather samples (as precompute's)")
      ->check(CLI::Range(2, kMaxGatherSamples))
      ->capture_default_str();
  smp->add_option("--seed", smp_seed, "Random seed (as precompute's)")->capture_default_str();
  smp->add_option("--view-out", smp_view, "Save view samples (binary, .bin)");
  smp->add_option("--gather-out", smp_gather, "Save gather samples and hierarchy (binary, .bin)");
  smp->add_option("--ply", smp_ply, "Dump gather samples as PLY (.ply)");
  add_film_size(smp, smp_w, smp_h, "the scene's film");

  // precompute
  auto* pre = app.add_subcommand("precompute", "Precompute the transfer (F, M) of a scene into a .xfer file");
  std::string pre_scene, pre_out, pre_rows;
  PrecomputeSettings ps;
  int pre_w = 0, pre_h = 0;
  pre->add_option("scene", pre_scene, "Scene file")->required();
  pre->add_option("-o,--output", pre_out, "Output transfer file (.xfer)")->required();
  pre->add_option("--view-spp", ps.view_spp, "View sub-samples per pixel")->check(CLI::Range(1, 64))->capture_default_str();
  pre->add_option("--gather", ps.gather_count, "Gather samples (at most 65536)")->check(CLI::Range(2, kMaxGatherSamples))->capture_default_str();
  pre->add_option("--paths", ps.paths, "Final-gather paths per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--gather-paths", ps.gather_paths, "Paths per gather sample for M")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--bounces", ps.bounces, "Bounces carried by M (0: one-bounce indirect)")->check(CLI::Range(0, 1024))->capture_default_str();
  pre->add_option("--coeffs", ps.coeffs, "Wavelet coefficients kept per F row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_option("--coeffs-m", ps.coeffs_m, "Wavelet coefficients kept per M row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_option("--kernel", ps.kernel_radius, "Interpolation kernel radius in gather spacings")->check(finite_in(0.5, 16.0))->capture_default_str();
  pre->add_option("--prior-lights", ps.prior_lights, "Random lights that measure each coefficient's importance (0: use --importance)")->check(CLI::Range(0, 4096))->capture_default_str();
  pre->add_option("--importance", ps.importance, "With --prior-lights 0: importance |c| * support^E")->check(finite_in(0.0, 2.0))->capture_default_str();
  pre->add_option("--seed", ps.seed, "Random seed")->capture_default_str();
  pre->add_option("--rows", pre_rows, "Compute only rows A:B (a slice for a farm; join with merge)");
  bool pre_reuse = false;
  pre->add_flag("--reuse", pre_reuse, "Keep the output if it is already a valid transfer for this scene, film and settings");
  add_film_size(pre, pre_w, pre_h, "the scene's film");

  // merge
  auto* mrg = app.add_subcommand("merge", "Join precompute slices into one transfer file");
  std::string mrg_out;
  std::vector<std::string> mrg_parts;
  mrg->add_option("-o,--output", mrg_out, "Output transfer file")->required();
  mrg->add_option("parts", mrg_parts, "Slice files")->required();

  // info
  auto* inf = app.add_subcommand("info", "Summarize a transfer file");
  std::string inf_path;
  inf->add_option("transfer", inf_path, "Transfer file")->required();
  int inf_coeffs = 0, inf_coeffs_m = 0;
  bool inf_json = false;
  inf->add_option("--coeffs", inf_coeffs, "Also give the size with F rows truncated to K")->check(CLI::Range(1, 1 << 24));
  inf->add_option("--coeffs-m", inf_coeffs_m, "... and M rows truncated to K")->check(CLI::Range(1, 1 << 24));
  inf->add_flag("--json", inf_json, "Sizes as JSON");

  auto* dev = app.add_subcommand("devices", "List Vulkan devices, the one relight uses and why others were rejected (exit 1: none usable)");

  // render
  auto* ren = app.add_subcommand("render", "Relight a scene, or every frame of a shot, from a transfer file");
  RenderArgs ra;
  bool ren_no_shadows = false, ren_single = false;
  std::string ren_rate = "sample";
  ren->add_option("input", ra.input, "Scene file (its lights are used) or shot file (a light rig over frames)")->required();
  ren->add_option("--transfer", ra.transfer, "Transfer file from relight precompute (shots: overrides the shot's)");
  ren->add_option("-o,--output", ra.output, "Output EXR (shots: a pattern with '#' frame padding, overrides the shot's)");
  ren->add_option("--device", ra.device, "gpu (Vulkan compute), cpu (the reference path) or auto: gpu where a Vulkan device exists")->capture_default_str();
  ren->add_flag("--no-shadows", ren_no_shadows, "No light casts shadows");
  ren->add_option("--gpu-shadows", ra.gpu_shadows,
                  "GPU shadows: maps (raster shadow maps), rays (shadow rays through a BVH) or auto "
                  "(maps on GPUs; on CPU devices such as lavapipe, per light whichever its estimated cost favours)")
      ->check(CLI::IsMember({"auto", "maps", "rays"}))
      ->capture_default_str();
  ren->add_option("--exposure", ra.relight.exposure, "Exposure in stops applied to beauty, direct and indirect (shots: added to the shot's)")->check(finite_in(-64.0, 64.0));
  ren->add_option("--shading-rate", ren_rate,
                  "Where direct light is shaded: sample (every view sample: the reference) or pixel (once per "
                  "pixel and surface, as multisampling does: faster, for previews)")
      ->check(CLI::IsMember({"sample", "pixel"}))
      ->capture_default_str();
  ren->add_option("--shadow-map-size", ra.shadow_map_size,
                  "GPU shadow maps: texels per side of a point or spot light's views (a sun's: 4x that); "
                  "512 for interactive previews (shots: overrides the shot's shadowMapSize)")
      ->check(CLI::Range(kMinShadowMapSize, kMaxShadowMapSize))
      ->capture_default_str();
  std::string ren_lookups = "surface";
  ren->add_option("--map-lookups", ren_lookups,
                  "GPU shadow maps at the sample rate: surface (a light's maps looked up once per pixel and "
                  "surface where the pixel's samples on a surface lie within a few of its texels) or sample (at "
                  "every sample)")
      ->check(CLI::IsMember({"surface", "sample"}))
      ->capture_default_str();
  ren->add_option("--rect-samples", ra.relight.rect_samples,
                  "Shadow samples per rect light per point: a square (a side x side jittered grid)")
      ->check(CLI::Range(1, 4096))
      ->check(CLI::Validator(
          [](std::string& in) -> std::string {
            int n = 0;  // (after the range check: an integer in [1, 4096])
            if (std::from_chars(in.data(), in.data() + in.size(), n).ec != std::errc()) return {};
            const int side = rect_side(n);
            if (side * side == n) return {};
            const int below = std::max(1, static_cast<int>(std::floor(std::sqrt(double(n)))));
            return "Value " + in + " is not a square (the samples form a side x side grid): " +
                   std::to_string(below * below) + " or " + std::to_string((below + 1) * (below + 1));
          },
          "a square"))
      ->capture_default_str();
  CLI::Option* single_bounce = ren->add_flag("--single-bounce", ren_single, "Skip M: one-bounce indirect only");
  ren->add_option("--coeffs", ra.coeffs, "Use at most K coefficients per F row (a prefix: the most important)")->check(CLI::Range(1, 1 << 24));
  ren->add_option("--coeffs-m", ra.coeffs_m, "Use at most K coefficients per M row")
      ->check(CLI::Range(1, 1 << 24))
      ->excludes(single_bounce);  // (M is not applied then)
  ren->add_flag("--stats", ra.stats, "Print time per stage (every frame)");
  ren->add_option("--frames", ra.frames, "Shots: frames to render, e.g. 1-48, 1-48x2, 1,5,9 (default: the shot's range)");
  ren->add_flag("--force", ra.force, "Shots: re-render frames that are already complete");
  ren->add_flag("--progress-json", ra.progress_json, "Shots: one JSON object per line on stdout for each frame (start, frame, end events)");
  ra.io.add(ren, "the transfer's film");

  // compare
  auto* cmp = app.add_subcommand("compare", "Compare two EXRs, or two folders of EXR sequences with an HTML report (exit 0 pass, 1 fail, 2 error; "
                                             "with no --fail, --failpercent or --failrelative, any value differing by more than 1e-6 fails, as in idiff)");
  CompareArgs ca;
  cmp->add_option("test", ca.test, "Image (or folder) under test")->required();
  cmp->add_option("reference", ca.reference, "Reference image (or folder)")->required();
  cmp->add_option("--channels", ca.channels, "beauty, direct, indirect, albedo, N or channel names, comma-separated")->capture_default_str();
  cmp->add_option("--fail", ca.fail_abs, "Pixel threshold: fail if more than --failpercent of pixels (default: any) differ by more than this in some channel "
                  "(with none of --fail, --failpercent, --failrelative: any difference over 1e-6 fails)")->check(finite_in(0.0, std::numeric_limits<double>::max()));
  cmp->add_option("--failrelative", ca.fail_relative, "Fail if relRMSE exceeds this")->check(finite_in(0.0, std::numeric_limits<double>::max()));
  cmp->add_option("--failpercent", ca.fail_percent, "Percentage of pixels allowed over the pixel threshold (--fail, else --threshold)")->check(finite_in(0.0, 100.0));
  cmp->add_option("--threshold", ca.threshold, "Pixel threshold for the reported fraction of pixels over it, when --fail is not given")->check(finite_in(0.0, std::numeric_limits<double>::max()))->capture_default_str();
  cmp->add_option("--diff", ca.diff, "Files: write |test - reference| as this EXR, and an amplified PNG beside it");
  cmp->add_option("--amplify", ca.amplify, "Gain of the diff PNGs")->check(finite_in(1e-6, 1e9))->capture_default_str();
  cmp->add_option("--report", ca.report, "Folders: report folder (index.html, report.json, images/)")->capture_default_str();
  cmp->add_option("--ocio", ca.display.config, "Folders: OCIO config for the report's previews");
  cmp->add_option("--display", ca.display.display, "Folders: OCIO display");
  cmp->add_option("--view", ca.display.view, "Folders: OCIO view");
  cmp->add_flag("--json", ca.json, "Print the metrics as JSON");

  int bo_width = 0, bo_height = 0;
  // bench
  auto* bch = app.add_subcommand("bench", "Frame timings with moving lights, per stage, GPU and CPU, vs the bandwidth bound");
  std::string bch_scene, bch_xfer, bch_device = "both";
  int bch_coeffs = 0;
  BenchOptions bo;
  bch->add_option("scene", bch_scene, "Scene file")->required();
  bch->add_option("--transfer", bch_xfer, "Transfer file")->required();
  bch->add_option("--frames", bo.frames, "GPU frames to time")->check(CLI::Range(1, 100000))->capture_default_str();
  bch->add_option("--cpu-frames", bo.cpu_frames, "CPU frames to time")->check(CLI::Range(1, 100000))->capture_default_str();
  bch->add_option("--lights", bo.lights, "Lights (the scene's, then added point lights)")->check(CLI::Range(1, 64))->capture_default_str();
  bch->add_option("--moving", bo.moving, "Of the lights, how many move every frame (default: all); the others stay put, "
                  "so the GPU path keeps their shadows and direct light cached (an artist dragging one light)")
      ->check(CLI::Range(1, 64));
  bch->add_option("--device", bch_device, "gpu, cpu or both")->capture_default_str();
  bch->add_option("--coeffs", bch_coeffs, "Use at most K coefficients per F row")->check(CLI::Range(1, 1 << 24));
  int bch_coeffs_m = 0;
  bch->add_option("--coeffs-m", bch_coeffs_m, "Use at most K coefficients per M row")->check(CLI::Range(1, 1 << 24));
  bch->add_option("--json", bo.json, "Also write every figure to this JSON file");
  bch->add_option("--gpu-shadows", bo.gpu_shadows, "GPU shadows: maps, rays or auto (as for render)")
      ->check(CLI::IsMember({"auto", "maps", "rays"}))
      ->capture_default_str();
  bch->add_option("--gpu-loads", bo.gpu_loads,
                  "How GPU shaders read their arrays: storage (storage buffers), texels (texel buffers) or auto "
                  "(texels on CPU devices)")
      ->check(CLI::IsMember({"auto", "storage", "texels"}))
      ->capture_default_str();
  bch->add_option("--shading-rate", bo.shading_rate, "Where direct light is shaded: sample or pixel (as for render)")
      ->check(CLI::IsMember({"sample", "pixel"}))
      ->capture_default_str();
  bch->add_option("--shadow-map-size", bo.shadow_map_size, "GPU shadow maps: texels per side (as for render)")
      ->check(CLI::Range(kMinShadowMapSize, kMaxShadowMapSize))
      ->capture_default_str();
  bch->add_option("--map-lookups", bo.map_lookups,
                  "GPU shadow maps at the sample rate: surface or sample (as for render)")
      ->check(CLI::IsMember({"surface", "sample"}))
      ->capture_default_str();
  add_film_size(bch, bo_width, bo_height, "the transfer's film");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error.
    std::fprintf(stderr, "relight: error: %s (see relight --help)\n", plain_parse_error(e.what()).c_str());
    return 2;
  }
  try {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0)
      limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    if (*ref) return cmd_reference(ra_ref, quiet);
    if (*smp)
      return cmd_samples(smp_scene, smp_spp, smp_count, smp_seed, smp_view, smp_gather, smp_ply, smp_w, smp_h);
    if (*pre) return cmd_precompute(pre_scene, pre_out, ps, pre_rows, pre_w, pre_h, pre_reuse, quiet);
    if (*mrg) return cmd_merge(mrg_out, mrg_parts);
    if (*inf) return cmd_info(inf_path, inf_coeffs, inf_coeffs_m, inf_json);
    if (*bch) {
      if (bch_device != "gpu" && bch_device != "cpu" && bch_device != "both")
        fail("", "--device", "'" + bch_device + "' is not one of gpu, cpu, both");
      bo.gpu = bch_device != "cpu";
      bo.cpu = bch_device != "gpu";
      if (!bo.gpu)
        refuse_given(bch, {"--gpu-shadows", "--gpu-loads", "--shadow-map-size", "--map-lookups", "--frames"},
                     "is for the GPU path; --device cpu times the CPU path alone");
      if (!bo.cpu) refuse_given(bch, {"--cpu-frames"}, "is for the CPU path; --device gpu times the GPU path alone");
      for (const std::string* input : {&bch_scene, &bch_xfer})
        if (!bo.json.empty() && same_file(bo.json, *input))
          fail(bo.json, "--json", "is an input of the bench: the figures would replace it");
      Scene scene = load_scene(bch_scene, relight_film(bch_xfer, bo_width, bo_height));
      warn_if_environment(scene);
      Transfer t = load_checked_transfer(bch_xfer, scene, bch_coeffs, bch_coeffs_m);
      return run_bench(scene, t, bo);
    }
    if (*cmp) {
      ca.amplify_given = cmp->count("--amplify") > 0;
      return cmd_compare(ca);
    }
    if (*dev) return cmd_devices();
    if (*ren) {
      ra.relight.multibounce = !ren_single;
      ra.relight.shading_rate = parse_shading_rate(ren_rate, "", "--shading-rate");
      ra.shading_rate_given = ren->get_option("--shading-rate")->count() > 0;
      ra.shadow_map_size_given = ren->get_option("--shadow-map-size")->count() > 0;
      ra.frames_given = ren->get_option("--frames")->count() > 0;
      if (ra.device == "cpu")  // (the CPU path traces Embree's shadow rays)
        refuse_given(ren, {"--gpu-shadows", "--shadow-map-size", "--map-lookups"},
                     "is for the GPU path; --device cpu traces Embree's shadow rays");
      ra.surface_lookups = ren_lookups == "surface";
      ra.shadows = !ren_no_shadows;
      ra.quiet = quiet;
      return cmd_render(ra);
    }
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "relight: error: out of memory: relight %s needs more memory than this machine has (film size, "
                         "sample or coefficient counts, or the scene's size)\n",
                 app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name().c_str());
    return *cmp ? 2 : 1;
  } catch (const std::exception& e) {
    // compare reserves 1 for "images differ"; its errors exit 2.
    std::fprintf(stderr, "relight: error: %s\n", e.what());
    return *cmp ? 2 : 1;
  }
  return 1;
}
