// relight: one binary, one subcommand per use. Each subcommand reads as its pipeline.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "core/display.h"
#include "core/error.h"
#include "app/bench.h"
#include "core/metrics.h"
#include "gpu/display_gpu.h"
#include "gpu/relighter_gpu.h"
#include "gather/gather_samples.h"
#include "gather/view_samples.h"
#include "reference/pathtracer.h"
#include "scene/raytracer.h"
#include "scene/scene.h"
#include "transfer/precompute.h"
#include "transfer/relight_cpu.h"
#include "transfer/transfer.h"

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

// EXR with all AOVs, then the PNG preview of the beauty through the display transform (on the
// GPU when a context is given: OCIO's own shader).
void write_outputs(const Image& img, const std::string& out, const ImageOptions& io, bool quiet,
                   const gpu::Context* gpu_ctx = nullptr) {
  Display display(io.display);  // validate the display before spending time writing
  write_exr(out, img, display.input_colorspace());
  if (io.no_png) return;
  std::string png = io.png.empty() ? fs::path(out).replace_extension(".png").string() : io.png;
  std::vector<float> rgb(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t i = 0; i < rgb.size() / 3; ++i)
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = img.data[i * img.nc() + c];
  if (gpu_ctx) {
    gpu::GpuDisplay(*gpu_ctx, display).apply(rgb);
  } else {
    display.apply(rgb);
  }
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
                   const std::string& rows, int width, int height, bool quiet) {
  if (fs::path(out).extension() != ".xfer") fail(out, "", "output must be a .xfer file");
  Scene scene = load_scene(scene_path, {width, height, 0});
  RayTracer rt(scene);
  uint32_t a = 0, b = UINT32_MAX;
  if (!rows.empty()) std::tie(a, b) = parse_rows(rows);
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
  std::vector<Transfer> ts;
  for (const auto& p : parts) ts.push_back(load_transfer(p));
  Transfer t = merge_transfers(std::move(ts), parts);
  save_transfer(out, t);
  std::fprintf(stderr, "merged %zu slices into %s (%u rows)\n", parts.size(), out.c_str(), t.total_rows);
  return 0;
}

int cmd_info(const std::string& path) {
  Transfer t = load_transfer(path);
  std::printf("%s: relight transfer, format version %u, %.1f MiB\n%s", path.c_str(), kTransferVersion,
              static_cast<double>(fs::file_size(path)) / (1 << 20), describe_transfer(t).c_str());
  return 0;
}

int cmd_render(const std::string& scene_path, const std::string& xfer, const std::string& out,
               const std::string& device, RelightOptions ro, int coeffs, int coeffs_m, bool shadows,
               float exposure, bool stats, const ImageOptions& io, bool quiet) {
  check_exr_path(out);
  Display check_display(io.display);
  if (device != "auto" && device != "gpu" && device != "cpu")
    fail("", "--device", "'" + device + "' is not one of auto, gpu, cpu");
  Scene scene = load_scene(scene_path, {io.width, io.height, 0});
  auto t0 = std::chrono::steady_clock::now();
  Transfer t = load_transfer(xfer);
  check_transfer_for(t, scene, xfer);
  if (coeffs > 0) t.F = t.F.truncated(static_cast<size_t>(coeffs));
  if (coeffs_m > 0) t.M = t.M.truncated(static_cast<size_t>(coeffs_m));
  double load = seconds_since(t0);
  ro.exposure = exposure;
  std::vector<Light> lights = scene.lights;
  if (!shadows)
    for (Light& l : lights) l.shadows = false;

  bool use_gpu = device == "gpu";
  if (device == "auto") {
    std::string why;
    use_gpu = gpu::Context::available(&why);
    if (!use_gpu) std::fprintf(stderr, "note: no usable Vulkan device (%s); using the cpu path\n", why.c_str());
  }
  Image img;
  double frame = 0;
  std::string where = "cpu";
  std::unique_ptr<gpu::Context> ctx_holder;
  if (use_gpu) {
    ctx_holder = std::make_unique<gpu::Context>();
    gpu::Context& ctx = *ctx_holder;
    where = "gpu: " + ctx.name();
    t0 = std::chrono::steady_clock::now();
    gpu::GpuRelighter relighter(ctx, scene, t);
    double setup = seconds_since(t0);
    gpu::GpuFrameOptions go;
    go.rect_samples = ro.rect_samples;
    go.multibounce = ro.multibounce;
    go.exposure = exposure;
    std::vector<std::pair<std::string, double>> timings;
    t0 = std::chrono::steady_clock::now();
    img = relighter.render(lights, go, &timings);
    frame = seconds_since(t0);
    if (stats) {
      std::fprintf(stderr, "  upload once: %.1f MiB in %.3f s\n", relighter.uploaded_bytes() / 1048576.0, setup);
      for (const auto& [stage, ms] : timings) std::fprintf(stderr, "  %-26s %8.3f ms\n", stage.c_str(), ms);
    }
  } else {
    RayTracer rt(scene);
    CpuRelighter relighter(rt, t);
    RelightStats st;
    t0 = std::chrono::steady_clock::now();
    img = relighter.render(lights, ro, &st);
    frame = seconds_since(t0);
    if (stats)
      std::fprintf(stderr,
                   "  direct at view samples %.3f s, direct at gather samples %.3f s, M multiply %.3f s, "
                   "F multiply + composite %.3f s, %.3g shadow rays\n"
                   "  negative indirect (truncation) clamped at %zu pixels, %.3g%% of indirect energy\n",
                   st.seconds_direct_view, st.seconds_direct_gather, st.seconds_m, st.seconds_f,
                   double(st.shadow_rays), st.negative_pixels,
                   100 * st.negative_energy / std::max(1e-30, st.indirect_energy));
  }
  write_outputs(img, out, io, quiet, ctx_holder.get());
  std::fprintf(stderr, "render (%s): %dx%d, frame %.3f s (transfer load %.2f s)\n", where.c_str(),
               img.width, img.height, frame, load);
  return 0;
}

// Channel groups by AOV name: "beauty" = R,G,B; "direct", "indirect", "albedo" = NAME.R/G/B.
std::vector<std::string> channel_list(const std::string& spec) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t comma = spec.find(',', start);
    std::string item = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item == "beauty") {
      out.insert(out.end(), {"R", "G", "B"});
    } else if (item == "direct" || item == "indirect" || item == "albedo") {
      out.insert(out.end(), {item + ".R", item + ".G", item + ".B"});
    } else if (!item.empty()) {
      out.push_back(item);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.empty()) fail("", "--channels", "no channels given");
  return out;
}

// Exit codes: 0 pass, 1 fail, 2 error (reported by main).
int cmd_compare(const std::string& test, const std::string& ref, const std::string& channels,
                double fail_abs, double fail_rel, bool json) {
  Image a = read_exr(test), b = read_exr(ref);
  ImageMetrics m = compare_images(a, b, channel_list(channels));
  bool failed = m.non_finite > 0 || (fail_rel >= 0 && m.rel_rmse > fail_rel) ||
                (fail_abs >= 0 && m.max_abs > fail_abs);
  if (json) {
    std::printf("{\"test\": \"%s\", \"reference\": \"%s\", \"channels\": \"%s\", \"relrmse\": %.9g, "
                "\"rmse\": %.9g, \"psnr\": %.6g, \"mean_ratio\": %.9g, \"max_abs\": %.9g, \"max_at\": [%d, %d], "
                "\"max_channel\": \"%s\", \"non_finite\": %zu, \"pass\": %s}\n",
                test.c_str(), ref.c_str(), channels.c_str(), m.rel_rmse, m.rmse,
                std::isfinite(m.psnr) ? m.psnr : 999.0, m.mean_ratio, m.max_abs, m.max_x, m.max_y,
                m.max_channel.c_str(), m.non_finite, failed ? "false" : "true");
  } else {
    std::printf("%s vs %s [%s]: relRMSE %.6g  RMSE %.6g  PSNR %.2f dB  mean ratio %.4f  max |error| %.6g at (%d, %d) %s%s\n",
                test.c_str(), ref.c_str(), channels.c_str(), m.rel_rmse, m.rmse, m.psnr, m.mean_ratio, m.max_abs,
                m.max_x, m.max_y, m.max_channel.c_str(), failed ? "  FAIL" : "");
  }
  return failed ? 1 : 0;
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

  // precompute
  auto* pre = app.add_subcommand("precompute", "Precompute the transfer (F, M) of a scene into a .xfer file");
  std::string pre_scene, pre_out, pre_rows;
  PrecomputeSettings ps;
  int pre_w = 0, pre_h = 0;
  pre->add_option("scene", pre_scene, "Scene file")->required();
  pre->add_option("-o,--output", pre_out, "Output transfer file (.xfer)")->required();
  pre->add_option("--view-spp", ps.view_spp, "View sub-samples per pixel")->check(CLI::Range(1, 64))->capture_default_str();
  pre->add_option("--gather", ps.gather_count, "Gather samples (at most 65536)")->check(CLI::Range(2, 65536))->capture_default_str();
  pre->add_option("--paths", ps.paths, "Final-gather paths per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--gather-paths", ps.gather_paths, "Paths per gather sample for M")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  pre->add_option("--bounces", ps.bounces, "Bounces carried by M (0: one-bounce indirect)")->check(CLI::Range(0, 1024))->capture_default_str();
  pre->add_option("--coeffs", ps.coeffs, "Wavelet coefficients kept per F row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_option("--coeffs-m", ps.coeffs_m, "Wavelet coefficients kept per M row (0: all)")->check(CLI::Range(0, 1 << 24))->capture_default_str();
  pre->add_option("--kernel", ps.kernel_radius, "Interpolation kernel radius in gather spacings")->check(CLI::Range(0.5, 16.0))->capture_default_str();
  pre->add_option("--prior-lights", ps.prior_lights, "Random lights that measure each coefficient's importance (0: use --importance)")->check(CLI::Range(0, 4096))->capture_default_str();
  pre->add_option("--importance", ps.importance, "With --prior-lights 0: importance |c| * support^E")->check(CLI::Range(0.0, 2.0))->capture_default_str();
  pre->add_option("--seed", ps.seed, "Random seed")->capture_default_str();
  pre->add_option("--rows", pre_rows, "Compute only rows A:B (a slice for a farm; join with merge)");
  pre->add_option("--width", pre_w, "Override the film width")->check(CLI::Range(1, 32768));
  pre->add_option("--height", pre_h, "Override the film height")->check(CLI::Range(1, 32768));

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

  // render
  auto* ren = app.add_subcommand("render", "Relight a scene from its transfer file");
  std::string ren_scene, ren_xfer, ren_out, ren_device = "auto";
  bool ren_no_shadows = false;
  float ren_exposure = 0;
  RelightOptions ro;
  bool ren_stats = false, ren_single = false;
  ImageOptions ren_io;
  ren->add_option("scene", ren_scene, "Scene file (its lights are used)")->required();
  ren->add_option("--transfer", ren_xfer, "Transfer file from relight precompute")->required();
  ren->add_option("-o,--output", ren_out, "Output EXR")->required();
  ren->add_option("--device", ren_device, "gpu (Vulkan compute), cpu (the reference path) or auto: gpu where a Vulkan device exists")->capture_default_str();
  ren->add_flag("--no-shadows", ren_no_shadows, "No light casts shadows");
  ren->add_option("--exposure", ren_exposure, "Exposure in stops applied to beauty, direct and indirect")->check(CLI::Range(-64.0, 64.0));
  ren->add_option("--rect-samples", ro.rect_samples, "Shadow samples per rect light per point")->check(CLI::Range(1, 4096))->capture_default_str();
  ren->add_flag("--single-bounce", ren_single, "Skip M: one-bounce indirect only");
  int ren_coeffs = 0, ren_coeffs_m = 0;
  ren->add_option("--coeffs", ren_coeffs, "Use at most K coefficients per F row (a prefix: the most important)")->check(CLI::Range(1, 1 << 24));
  ren->add_option("--coeffs-m", ren_coeffs_m, "Use at most K coefficients per M row")->check(CLI::Range(1, 1 << 24));
  ren->add_flag("--stats", ren_stats, "Print time per stage");
  ren_io.add(ren);

  // compare
  auto* cmp = app.add_subcommand("compare", "Compare two EXRs: relRMSE, RMSE, PSNR, max error (exit 0 pass, 1 fail, 2 error)");
  std::string cmp_a, cmp_b, cmp_channels = "beauty";
  double cmp_fail = -1, cmp_failrel = -1;
  bool cmp_json = false;
  cmp->add_option("test", cmp_a, "Image under test")->required();
  cmp->add_option("reference", cmp_b, "Reference image")->required();
  cmp->add_option("--channels", cmp_channels, "beauty, direct, indirect, albedo or channel names, comma-separated")->capture_default_str();
  cmp->add_option("--fail", cmp_fail, "Fail if the largest absolute error exceeds this");
  cmp->add_option("--failrelative", cmp_failrel, "Fail if relRMSE exceeds this");
  cmp->add_flag("--json", cmp_json, "Print the metrics as JSON");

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
  bch->add_option("--lights", bo.lights, "Lights moving every frame")->check(CLI::Range(1, 64))->capture_default_str();
  bch->add_option("--device", bch_device, "gpu, cpu or both")->capture_default_str();
  bch->add_option("--coeffs", bch_coeffs, "Use at most K coefficients per F row")->check(CLI::Range(1, 1 << 24));
  bch->add_option("--width", bo_width, "Film width the transfer was made for")->check(CLI::Range(1, 32768));
  bch->add_option("--height", bo_height, "Film height the transfer was made for")->check(CLI::Range(1, 32768));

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
    if (*pre) return cmd_precompute(pre_scene, pre_out, ps, pre_rows, pre_w, pre_h, quiet);
    if (*mrg) return cmd_merge(mrg_out, mrg_parts);
    if (*inf) return cmd_info(inf_path);
    if (*bch) {
      if (bch_device != "gpu" && bch_device != "cpu" && bch_device != "both")
        fail("", "--device", "'" + bch_device + "' is not one of gpu, cpu, both");
      bo.gpu = bch_device != "cpu";
      bo.cpu = bch_device != "gpu";
      Scene scene = load_scene(bch_scene, {bo_width, bo_height, 0});
      Transfer t = load_transfer(bch_xfer);
      check_transfer_for(t, scene, bch_xfer);
      if (bch_coeffs > 0) t.F = t.F.truncated(static_cast<size_t>(bch_coeffs));
      return run_bench(scene, t, bo);
    }
    if (*cmp) return cmd_compare(cmp_a, cmp_b, cmp_channels, cmp_fail, cmp_failrel, cmp_json);
    if (*ren) {
      ro.multibounce = !ren_single;
      return cmd_render(ren_scene, ren_xfer, ren_out, ren_device, ro, ren_coeffs, ren_coeffs_m,
                        !ren_no_shadows, ren_exposure, ren_stats, ren_io, quiet);
    }
  } catch (const std::exception& e) {
    // compare reserves 1 for "images differ"; its errors exit 2.
    std::fprintf(stderr, "relight: error: %s\n", e.what());
    return *cmp ? 2 : 1;
  }
  return 1;
}
