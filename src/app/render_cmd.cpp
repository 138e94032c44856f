// Single frames and shot sequences. One process loads the transfer once and drives one frame
// engine (src/engine/frame_engine.h: GPU, or CPU where no Vulkan device exists) for every frame.
#include "app/render_cmd.h"

#include <nlohmann/json.hpp>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "core/error.h"
#include "core/fileio.h"
#include "core/progress.h"
#include "engine/frame_engine.h"
#include "gpu/relighter_gpu.h"
#include "scene/shot.h"
#include "transfer/transfer.h"

namespace relight {

namespace fs = std::filesystem;

namespace {

// The engine a render builds: its shadow options and shading rate (a shot's own, where given,
// are in `a` by then).
EngineOptions engine_options(const RenderArgs& a) {
  EngineOptions eo;
  eo.technique = gpu::parse_shadow_technique(a.gpu_shadows);
  eo.map_size = a.shadow_map_size;
  eo.surface_lookups = a.surface_lookups;
  eo.rate = a.relight.shading_rate;
  return eo;
}

void make_parent(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) fail(dir.string(), "", "cannot create output folder: " + ec.message());
}

// --env-mode against the scene and transfer: the preview needs an environment; PRT warns where
// the transfer has no environment part (the frame then carries the local lights only).
void check_env_mode(const RenderArgs& a, const Scene& scene, const Transfer& t) {
  if (a.env_mode == EnvMode::Irradiance && !scene.environment)
    fail(scene.source, "--env-mode", "irradiance: the scene has no environment");
  if (a.env_mode == EnvMode::Prt) warn_if_environment(scene, &t);
}

int render_scene(const RenderArgs& a) {
  if (a.output.empty()) fail(a.input, "", "-o/--output is required when rendering a scene");
  if (a.transfer.empty()) fail(a.input, "", "--transfer is required when rendering a scene");
  // The shot options do nothing for one frame of a scene: refused, not ignored.
  const std::pair<bool, const char*> shot_only[] = {
      {a.frames_given, "--frames"}, {a.force, "--force"}, {a.progress_json, "--progress-json"}};
  for (const auto& [given, option] : shot_only)
    if (given) fail(a.input, option, "is for shot files; this is a scene (one frame, written to -o)");
  check_exr_path(a.output);
  if (!a.io.png.empty()) check_extension(a.io.png, ".png", "--png");  // (--no-png excludes it)
  Display check_display(a.io.display);
  Scene scene = load_scene(a.input, relight_film(a.transfer, a.io.width, a.io.height));
  auto t0 = std::chrono::steady_clock::now();
  Transfer t = load_checked_transfer(a.transfer, scene, a.coeffs, a.coeffs_m);
  check_env_mode(a, scene, t);
  double load = seconds_since(t0);
  FrameEngine fr(scene, t, choose_device(a.device, gpu::GpuRelighter::lit_lights(scene.lights), scene.source),
                 engine_options(a));
  std::string stats;
  t0 = std::chrono::steady_clock::now();
  FrameSettings settings{a.relight, a.shadows};
  settings.env_mode = a.env_mode;
  const Image& img = fr.render(scene.lights, settings, a.stats ? &stats : nullptr);
  double frame = seconds_since(t0);
  std::fputs(stats.c_str(), stderr);
  make_parent(a.output);
  write_outputs(img, a.output, a.io, a.quiet, fr.context());
  std::fprintf(stderr, "render (%s): %dx%d, frame %.3f s (transfer load %.2f s)\n", fr.where().c_str(),
               img.width, img.height, frame, load);
  return 0;
}

// The environment map a shot's frames use (its own "file", else the scene's), by content: 0
// without an environment. (scene_hash leaves the environment out: no transfer depends on it.)
uint64_t environment_map_hash(const Shot& shot, const Scene& scene) {
  if (!scene.environment) return 0;
  const Image& m = shot.environment && !shot.environment->file.empty() ? shot.environment->map
                                                                      : scene.environment->image;
  uint64_t h = fnv1a(m.data.data(), m.data.size() * sizeof(float));
  const int32_t size[2] = {m.width, m.height};
  return fnv1a(size, sizeof size, h);
}

// Everything a frame's pixels depend on, so a complete frame from an earlier run is skipped
// only when it would come out the same (the transfer file by path, size and modification time;
// the environment map by content, its look as the frame's).
std::string frame_hash(const Scene& scene, const std::string& transfer, const RenderArgs& a,
                       const std::vector<Light>& lights, float exposure, const std::vector<std::string>& channels,
                       const std::string& png_display, uint64_t env_map, const std::optional<EnvironmentLook>& env) {
  ByteWriter w;
  w.put(scene_hash(scene));
  w.put(env_map);
  if (env) {
    w.put<uint8_t>(env->enabled), w.put(env->intensity), w.put(env->exposure), w.put(env->tint);
    for (const auto& row : env->rotation.m) w.put(row);
  }
  std::error_code ec;
  auto size = fs::file_size(transfer, ec);
  auto mtime = fs::last_write_time(transfer, ec).time_since_epoch().count();
  w.put<uint64_t>(ec ? 0 : size);
  w.put<int64_t>(mtime);
  std::string text = transfer + "|" + png_display + "|" + a.gpu_shadows;
  for (const auto& c : channels) text += "|" + c;
  w.put(fnv1a(text.data(), text.size()));
  put_lights(w, lights);
  w.put(exposure), w.put(a.relight.rect_samples), w.put<uint8_t>(a.relight.multibounce);
  w.put(a.coeffs), w.put(a.coeffs_m), w.put<uint8_t>(a.shadows);
  w.put<uint8_t>(a.relight.shading_rate == ShadingRate::Pixel);
  w.put<uint32_t>(a.shadow_map_size);
  w.put<uint8_t>(a.surface_lookups);
  if (a.env_mode != EnvMode::Prt) w.put<uint8_t>(static_cast<uint8_t>(a.env_mode));  // (earlier hashes unchanged)
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016" PRIx64, fnv1a(w.bytes().data(), w.bytes().size()));
  return hex;
}

class ProgressLines {
 public:
  explicit ProgressLines(bool on) : on_(on) {}
  void emit(const nlohmann::json& j) {
    if (!on_) return;
    std::fputs((j.dump() + "\n").c_str(), stdout);
    std::fflush(stdout);
  }

 private:
  bool on_;
};

int render_shot(const RenderArgs& args) {
  auto start = std::chrono::steady_clock::now();
  Shot shot = load_shot(args.input);
  // The shot's own settings where the command line did not give them.
  RenderArgs a = args;
  if (!a.shading_rate_given && shot.shading_rate) a.relight.shading_rate = *shot.shading_rate;
  if (!a.shadow_map_size_given && shot.shadow_map_size) a.shadow_map_size = *shot.shadow_map_size;
  if (!a.output.empty()) {
    check_frame_pattern(a.output, "", "-o/--output");
    check_exr_path(a.output, "-o/--output");
    shot.output = a.output;
  }
  std::string transfer = a.transfer.empty() ? shot.transfer.string() : a.transfer;
  if (transfer.empty()) fail(shot.source, "transfer", "missing (give it in the shot or with --transfer)");
  DisplayOptions dopt = shot.display.value_or(DisplayOptions{});
  if (!a.io.display.config.empty()) dopt.config = a.io.display.config;
  if (!a.io.display.display.empty()) dopt.display = a.io.display.display;
  if (!a.io.display.view.empty()) dopt.view = a.io.display.view;
  if (shot.png_beside) shot.png = fs::path(shot.output).replace_extension(".png").string();
  std::string png = a.io.no_png ? "" : shot.png;
  if (!a.io.png.empty()) {
    check_frame_pattern(a.io.png, "", "--png");
    check_extension(a.io.png, ".png", "--png");
    png = a.io.png;
  }
  Display display(dopt);  // a bad display fails before any frame
  std::vector<std::string> channels = aov_channels(shot.aovs, shot.source, "aovs");

  Scene scene = load_scene(shot.scene, relight_film(transfer, a.io.width, a.io.height));
  bind_shot(shot, scene);  // every frame of the range evaluated and checked
  std::vector<int> frames;
  if (!a.frames_given) {
    for (int f = shot.first; f <= shot.last; ++f) frames.push_back(f);
  } else {
    frames = parse_frame_list(a.frames);
    for (int f : frames)
      if (f < shot.first || f > shot.last)
        fail(shot.source, "--frames", "frame " + std::to_string(f) + " is outside the shot's range " +
                                 std::to_string(shot.first) + "-" + std::to_string(shot.last));
  }

  struct Job {
    size_t index;  // 1-based position in the requested frames
    int frame;
    std::string exr, png, hash;
    std::vector<Light> lights;
    float exposure;
    std::optional<EnvironmentLook> env;  // none: the scene has no environment
  };
  std::vector<const Job*> todo;
  ProgressLines lines(a.progress_json);
  size_t skipped = 0;
  std::vector<int> failed;
  auto frame_event = [&](const Job& j, const char* status, double secs, const std::string& error) {
    nlohmann::json e = {{"event", "frame"}, {"frame", j.frame}, {"status", status}, {"index", j.index},
                        {"total", frames.size()}, {"seconds", secs}, {"output", j.exr}};
    if (!j.png.empty()) e["png"] = j.png;
    if (!error.empty()) e["error"] = error;
    lines.emit(e);
  };
  std::vector<Job> jobs;
  const uint64_t env_map = environment_map_hash(shot, scene);
  for (int f : frames) {
    Job j;
    j.index = jobs.size() + 1;
    j.frame = f;
    j.exr = expand_frame_pattern(shot.output, f);
    if (!png.empty()) j.png = expand_frame_pattern(png, f);
    j.lights = shot.lights_at(scene, f);
    j.exposure = shot.exposure_at(f) + a.relight.exposure;
    j.env = shot.environment_at(scene, f);
    j.hash = frame_hash(scene, transfer, a, j.lights, j.exposure, channels, png.empty() ? "" : display.description(),
                        env_map, j.env);
    jobs.push_back(std::move(j));
  }
  lines.emit({{"event", "start"}, {"shot", shot.source}, {"frames", frames.size()},
              {"first", frames.front()}, {"last", frames.back()}, {"transfer", transfer}});
  for (const Job& j : jobs) {
    bool complete = !a.force && read_image_attribute(j.exr, "relight:frameHash") == j.hash &&
                    (j.png.empty() || fs::is_regular_file(j.png));
    if (complete) {
      ++skipped;
      frame_event(j, "skipped", 0, "");
    } else {
      todo.push_back(&j);
    }
  }
  if (!a.quiet && skipped)
    std::fprintf(stderr, "%zu of %zu frames already complete (use --force to re-render them)\n", skipped, jobs.size());

  std::string where = "none";
  double loop_seconds = 0;  // the frame loop alone (transfer load and relighter set-up excluded)
  if (!todo.empty()) {
    auto t0 = std::chrono::steady_clock::now();
    Transfer t = load_checked_transfer(transfer, scene, a.coeffs, a.coeffs_m);
    check_env_mode(a, scene, t);
    uint32_t lights = 0;
    for (const Job* j : todo) lights = std::max(lights, gpu::GpuRelighter::lit_lights(j->lights));
    FrameEngine fr(scene, t, choose_device(a.device, lights, shot.source), engine_options(a));
    where = fr.where();
    // The shot's own map for all its frames: a swap, no new precompute (the transfer's
    // environment part is the same for any map; without one warn_if_environment said so).
    if (shot.environment && !shot.environment->file.empty() && fr.can_preview_environment())
      fr.set_environment_map(shot.environment->map);
    if (!a.quiet)
      std::fprintf(stderr, "shot %s: %zu frames to render (%s), transfer and relighter ready in %.2f s\n",
                   shot.source.c_str(), todo.size(), where.c_str(), seconds_since(t0));
    PngWriter pngs(dopt, png.empty() ? nullptr : fr.context());
    ExrAttributes attrs;
    attrs.fps_numerator = static_cast<int>(std::lround(shot.rate * 1000));
    attrs.fps_denominator = 1000;
    Progress bar("frames", todo.size(), !a.quiet);
    auto loop0 = std::chrono::steady_clock::now();
    for (const Job* job : todo) {
      const Job& j = *job;
      auto f0 = std::chrono::steady_clock::now();
      std::string error;
      try {
        RelightOptions ro = a.relight;
        ro.exposure = j.exposure;
        std::string stats;
        FrameSettings settings;
        settings.relight = ro;
        settings.shadows = a.shadows;
        settings.env_mode = a.env_mode;
        if (j.env) settings.env = env_look(*j.env);  // (none: the engine takes the scene's look)
        const Image& img = fr.render(j.lights, settings, a.stats ? &stats : nullptr);
        if (a.stats) std::fprintf(stderr, "frame %d:\n%s", j.frame, stats.c_str());
        attrs.text = {{"relight:frame", std::to_string(j.frame)}, {"relight:frameHash", j.hash},
                      {"relight:shot", shot.source}, {"relight:transfer", transfer},
                      {"relight:shadingRate", shading_rate_name(a.relight.shading_rate)}};
        if (fr.on_gpu()) {
          attrs.text.emplace_back("relight:shadowMapSize", std::to_string(a.shadow_map_size));
          attrs.text.emplace_back("relight:mapLookups", a.surface_lookups ? "surface" : "sample");
        }
        make_parent(j.exr);
        // The PNG first: the EXR carries the completion hash, so it is the last thing written.
        if (!j.png.empty()) {
          make_parent(j.png);
          pngs.write(j.png, img);
        }
        write_exr(j.exr, select_channels(img, channels), pngs.display().input_colorspace(), attrs);
      } catch (const std::exception& e) {
        error = e.what();
      }
      double secs = seconds_since(f0);
      if (!error.empty()) {
        failed.push_back(j.frame);
        std::fprintf(stderr, "%srelight: error: frame %d: %s\n", a.quiet ? "" : "\n", j.frame, error.c_str());
        frame_event(j, "failed", secs, error);
      } else {
        frame_event(j, "done", secs, "");
      }
      bar.advance();
    }
    bar.finish();
    loop_seconds = seconds_since(loop0);
  }
  double total = seconds_since(start);
  size_t done = todo.size() - failed.size();
  std::string failed_list;
  for (int f : failed) failed_list += (failed_list.empty() ? "" : ", ") + std::to_string(f);
  lines.emit({{"event", "end"}, {"done", done}, {"skipped", skipped}, {"failed", failed.size()},
              {"failed_frames", failed}, {"seconds", total}, {"frame_loop_seconds", loop_seconds}});
  char rate[64] = "";
  if (done) std::snprintf(rate, sizeof rate, ", %.3g frames/s in the frame loop", done / std::max(1e-9, loop_seconds));
  std::fprintf(stderr, "shot %s: %zu rendered, %zu already complete, %zu failed, %.2f s (%s)%s\n",
               shot.source.c_str(), done, skipped, failed.size(), total, where.c_str(), rate);
  if (!failed.empty()) {
    std::fprintf(stderr, "relight: error: %zu of %zu frames of %s failed: %s\n", failed.size(), frames.size(),
                 shot.source.c_str(), failed_list.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int cmd_render(const RenderArgs& a) {
  return is_shot_file(a.input) ? render_shot(a) : render_scene(a);
}

namespace {
// What the command line gives that RenderArgs holds in other terms (read once it is parsed).
struct RenderCommandArgs {
  RenderArgs args;
  bool no_shadows = false, single_bounce = false;
  std::string rate = "sample", lookups = "surface", env_mode = "prt";
};
}  // namespace

Command add_render_command(CLI::App& app, const GlobalOptions& global) {
  auto* ren = app.add_subcommand("render", "Relight a scene, or every frame of a shot, from a transfer file");
  auto a = std::make_shared<RenderCommandArgs>();
  RenderArgs& ra = a->args;
  ren->add_option("input", ra.input, "Scene file (its lights are used) or shot file (a light rig over frames)")->required();
  ren->add_option("--transfer", ra.transfer, "Transfer file from relight precompute (shots: overrides the shot's)");
  ren->add_option("-o,--output", ra.output, "Output EXR (shots: a pattern with '#' frame padding, overrides the shot's)");
  ren->add_option("--device", ra.device, "gpu (Vulkan compute), cpu (the reference path) or auto: gpu where a Vulkan device exists")->capture_default_str();
  ren->add_flag("--no-shadows", a->no_shadows, "No light casts shadows");
  ren->add_option("--env-mode", a->env_mode,
                  "The environment (a scene with one): prt (the transfer's environment part: shadows, bounces, every "
                  "BRDF) or irradiance (Ramamoorthi-Hanrahan's unshadowed 9-term preview of diffuse surfaces; needs "
                  "no environment part)")
      ->check(CLI::IsMember({"prt", "irradiance"}))
      ->capture_default_str();
  ren->add_option("--gpu-shadows", ra.gpu_shadows,
                  "GPU shadows: maps (raster shadow maps), rays (shadow rays through a BVH) or auto "
                  "(maps on GPUs; on CPU devices such as lavapipe, per light whichever its estimated cost favours)")
      ->check(CLI::IsMember({"auto", "maps", "rays"}))
      ->capture_default_str();
  ren->add_option("--exposure", ra.relight.exposure, "Exposure in stops applied to beauty, direct and indirect (shots: added to the shot's)")->check(finite_in(-64.0, 64.0));
  ren->add_option("--shading-rate", a->rate,
                  "Where direct light is shaded: sample (every view sample: the reference) or pixel (once per "
                  "pixel and surface, as multisampling does: faster, for previews)")
      ->check(CLI::IsMember({"sample", "pixel"}))
      ->capture_default_str();
  ren->add_option("--shadow-map-size", ra.shadow_map_size,
                  "GPU shadow maps: texels per side of a point or spot light's views (a sun's: 4x that); "
                  "512 for interactive previews (shots: overrides the shot's shadowMapSize)")
      ->check(CLI::Range(kMinShadowMapSize, kMaxShadowMapSize))
      ->capture_default_str();
  ren->add_option("--map-lookups", a->lookups,
                  "GPU shadow maps at the sample rate: surface (a light's maps looked up once per pixel and "
                  "surface where the pixel's samples on a surface lie within a few of its texels) or sample (at "
                  "every sample)")
      ->check(CLI::IsMember({"surface", "sample"}))
      ->capture_default_str();
  ren->add_option("--rect-samples", ra.relight.rect_samples,
                  "Shadow samples per rect light per point: a square (a side x side jittered grid)")
      ->check(CLI::Range(1, kMaxRectSamples))
      ->check(rect_samples_square_check())
      ->capture_default_str();
  CLI::Option* single_bounce = ren->add_flag("--single-bounce", a->single_bounce, "Skip M: one-bounce indirect only");
  ren->add_option("--coeffs", ra.coeffs, "Use at most K coefficients per F row (a prefix: the most important)")->check(CLI::Range(1, 1 << 24));
  ren->add_option("--coeffs-m", ra.coeffs_m, "Use at most K coefficients per M row")
      ->check(CLI::Range(1, 1 << 24))
      ->excludes(single_bounce);  // (M is not applied then)
  ren->add_flag("--stats", ra.stats, "Print time per stage (every frame)");
  ren->add_option("--frames", ra.frames, "Shots: frames to render, e.g. 1-48, 1-48x2, 1,5,9 (default: the shot's range)");
  ren->add_flag("--force", ra.force, "Shots: re-render frames that are already complete");
  ren->add_flag("--progress-json", ra.progress_json, "Shots: one JSON object per line on stdout for each frame (start, frame, end events)");
  ra.io.add(ren, "the transfer's film");
  return {ren, [a, ren, &global] {
    RenderArgs& args = a->args;
    args.relight.multibounce = !a->single_bounce;
    args.relight.shading_rate = parse_shading_rate(a->rate, "", "--shading-rate");
    args.shading_rate_given = ren->get_option("--shading-rate")->count() > 0;
    args.shadow_map_size_given = ren->get_option("--shadow-map-size")->count() > 0;
    args.frames_given = ren->get_option("--frames")->count() > 0;
    if (args.device == "cpu")  // (the CPU path traces Embree's shadow rays)
      refuse_given(ren, {"--gpu-shadows", "--shadow-map-size", "--map-lookups"},
                   "is for the GPU path; --device cpu traces Embree's shadow rays");
    args.surface_lookups = a->lookups == "surface";
    args.shadows = !a->no_shadows;
    args.env_mode = a->env_mode == "irradiance" ? EnvMode::Irradiance : EnvMode::Prt;
    args.quiet = global.quiet;
    return cmd_render(args);
  }};
}

}  // namespace relight
