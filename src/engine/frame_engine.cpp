// The frame engine: one relighter for a run, built once (GPU, or CPU where no Vulkan device
// exists) and reused for every frame; the GPU relighter keeps unchanged lights' shadowed
// contributions between frames.
#include "engine/frame_engine.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "env/cpca.h"
#include "gpu/env_gpu.h"
#include "scene/raytracer.h"

namespace relight {

bool choose_device(const std::string& device, uint32_t lights, const std::string& source) {
  if (device != "auto" && device != "gpu" && device != "cpu")
    fail("", "--device", "'" + device + "' is not one of auto, gpu, cpu");
  if (device == "cpu") return false;
  const uint32_t most = gpu::GpuRelighter::kMaxLights;
  if (lights > most) {
    const std::string why = std::to_string(lights) + " enabled lights in a frame, over the GPU path's " + std::to_string(most);
    if (device == "gpu") fail(source, "lights", why + " (--device cpu renders any number)");
    std::fprintf(stderr, "note: %s: %s; using the cpu path\n", source.c_str(), why.c_str());
    return false;
  }
  if (device == "gpu") return true;
  std::string why;
  if (gpu::Context::available(&why)) return true;
  std::fprintf(stderr, "note: no usable Vulkan device (%s); using the cpu path\n", why.c_str());
  return false;
}

struct FrameEngine::Impl {
  EngineOptions options;
  std::unique_ptr<gpu::Context> own_ctx;
  gpu::Context* ctx = nullptr;  // own_ctx, or the caller's; null on the CPU path
  std::unique_ptr<gpu::GpuRelighter> gpu;
  std::unique_ptr<RayTracer> rt;
  std::unique_ptr<CpuRelighter> cpu;
  CpuLightCache cpu_cache;  // the CPU path's: unchanged lights are not shaded again
  std::string where;
  Image frame;
  // Environment PRT: the map's SH (null without one), and the frame with env.R/G/B added.
  const Transfer* transfer = nullptr;
  std::unique_ptr<EnvLighting> env;
  EnvLook scene_look;  // the scene's environment's
  bool scene_has_env = false;
  Image env_frame;
  std::vector<float> env_rgb;
  double setup_seconds = 0;
  bool first = true;
  bool statics_read = false;    // GPU path: `frame` holds the static AOVs (read back once)
  bool statics_checked = false;  // the static AOVs were checked finite (either path: the first frame)
  bool host_stale = false;      // GPU path: the last frame is on the device only (render_on_device)
  bool cpu_refining = false;    // CPU path: the last frame's RelightStats::refining

  gpu::GpuFrameOptions gpu_options(const FrameSettings& s) const;
  // The frame's rect samples within the engine's cap.
  int rect_samples(const FrameSettings& s) const {
    return options.max_rect_samples > 0 ? std::min(s.relight.rect_samples, options.max_rect_samples)
                                        : s.relight.rect_samples;
  }
  // `read_back`: also into `frame` (else the frame stays on the device: host_stale).
  void render_gpu(const std::vector<Light>& lights, const FrameSettings& s, std::string* stats, FrameTimings* timings,
                  bool read_back = true);
  void render_cpu(const std::vector<Light>& lights, const FrameSettings& s, std::string* stats, FrameTimings* timings);
  // Whether every value of the frame is finite (the static AOVs, the same every frame on either
  // path, checked once, with the first frame that holds them).
  bool finite() const;
  const Image& with_environment(const FrameSettings& s);
  void env_lighting(const FrameSettings& s, bool to_host);
  std::unique_ptr<gpu::GpuEnvPrt> gpu_env;  // the GPU path's environment PRT
  std::vector<float> env_coeffs;            // the frame's lighting, flattened for the device
  std::unique_ptr<EnvIrradiancePreview> preview;  // made on first use
  Camera camera;
  Film film;
  bool on_device = false;  // the last frame's environment is gpu_env's (PRT on the GPU path)
  FrameSettings last;  // the last frame's settings (host_frame adds its environment)
};

FrameEngine::FrameEngine(const Scene& scene, const Transfer& t, bool use_gpu, const EngineOptions& options,
                         gpu::Context* shared)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  auto t0 = std::chrono::steady_clock::now();
  if (use_gpu) {
    if (!shared) m.own_ctx = std::make_unique<gpu::Context>();
    m.ctx = shared ? shared : m.own_ctx.get();
    m.gpu = std::make_unique<gpu::GpuRelighter>(*m.ctx, scene, t, options.rate, options.f_values);
    m.where = "gpu: " + m.ctx->name();
  } else {
    m.rt = std::make_unique<RayTracer>(scene);
    m.cpu = std::make_unique<CpuRelighter>(*m.rt, t);
    m.where = "cpu";
  }
  m.transfer = &t;
  m.scene_has_env = scene.environment.has_value();
  if (scene.environment) {  // (order 3 at least: the irradiance preview's 9 coefficients)
    m.env = std::make_unique<EnvLighting>(scene.environment->image, std::max(3, t.env.order));
    m.scene_look = env_look(*scene.environment);
    m.camera = scene.camera, m.film = scene.film;
    // A CPCA-compressed environment part: both paths relight from the clusters (the lighting
    // projected on each cluster's vectors once a frame, a few weights a pixel).
    const size_t pixels = size_t(t.view.width) * t.view.height;
    if (m.gpu && t.env.present())
      m.gpu_env = t.env.coeffs.empty() ? std::make_unique<gpu::GpuEnvPrt>(*m.ctx, t.env_cpca, pixels)
                                       : std::make_unique<gpu::GpuEnvPrt>(*m.ctx, t.env, pixels);
  }
  m.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool FrameEngine::has_environment() const { return impl_->env && impl_->transfer->env.present(); }
bool FrameEngine::can_preview_environment() const { return impl_->env != nullptr; }

void FrameEngine::set_environment_map(const Image& map) {
  if (!impl_->scene_has_env) throw Error("the scene has no environment to swap the map of");
  if (!impl_->transfer->env.present()) throw Error("the transfer has no environment part (relight precompute --env-order)");
  impl_->env = std::make_unique<EnvLighting>(map, std::max(3, impl_->transfer->env.order));
}

// frame + the environment's radiance: env.R/G/B appended, beauty += env (the frame's exposure on
// it too, as on the relighters' direct and indirect).
// The frame's environment radiance: on the device (GpuEnvPrt) on the GPU path, read into env_rgb
// when `to_host`; on the host (env_radiance) on the CPU path.
void FrameEngine::Impl::env_lighting(const FrameSettings& s, bool to_host) {
  sh::CoeffsRgb l = env->coefficients(s.env ? *s.env : scene_look);
  l *= std::exp2(double(s.relight.exposure));
  const size_t pixels = size_t(transfer->view.width) * transfer->view.height;
  if (s.env_mode == EnvMode::Irradiance) {
    if (!preview) preview = std::make_unique<EnvIrradiancePreview>(transfer->view, camera, film);
    preview->radiance(l, env_rgb);
    on_device = false;
    return;
  }
  on_device = gpu_env != nullptr;
  if (gpu_env) {
    if (gpu_env->cpca()) {
      env_coeffs = cpca_project(transfer->env_cpca, l);
    } else {
      const int n2 = transfer->env.order * transfer->env.order;
      env_coeffs.resize(size_t(n2) * 3);
      for (int k = 0; k < n2; ++k)
        for (int c = 0; c < 3; ++c) env_coeffs[size_t(k) * 3 + c] = static_cast<float>(l(k, c));
    }
    gpu_env->apply(env_coeffs);
    if (to_host) gpu_env->read(env_rgb);
  } else if (transfer->env.coeffs.empty()) {
    cpca_radiance(transfer->env_cpca, pixels, l, env_rgb);
  } else {
    env_radiance(transfer->env, pixels, l, env_rgb);
  }
}

const Image& FrameEngine::Impl::with_environment(const FrameSettings& s) {
  if (!env || (s.env_mode == EnvMode::Prt && !transfer->env.present())) return frame;
  env_lighting(s, true);
  const size_t pixels = size_t(frame.width) * frame.height;
  const size_t nc = frame.channels.size(), ne = nc + 3;
  if (env_frame.width != frame.width || env_frame.height != frame.height || env_frame.channels.size() != ne) {
    std::vector<std::string> names = frame.channels;
    for (const char* c : {"env.R", "env.G", "env.B"}) names.push_back(c);
    env_frame = Image(frame.width, frame.height, names);
  }
  for (float v : env_rgb)
    if (!std::isfinite(v)) throw Error("the environment's radiance has non-finite values (a bug: please report)");
  const int r = frame.channel("R");
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 4096), [&](const tbb::blocked_range<size_t>& b) {
    for (size_t p = b.begin(); p != b.end(); ++p) {
      const float* src = &frame.data[p * nc];
      float* dst = &env_frame.data[p * ne];
      std::copy(src, src + nc, dst);
      for (int c = 0; c < 3; ++c) dst[r + c] += env_rgb[p * 3 + c], dst[nc + c] = env_rgb[p * 3 + c];
    }
  });
  return env_frame;
}

FrameEngine::~FrameEngine() = default;

const gpu::Context* FrameEngine::context() const { return impl_->ctx; }
bool FrameEngine::on_gpu() const { return impl_->gpu != nullptr; }
const std::string& FrameEngine::where() const { return impl_->where; }
double FrameEngine::setup_seconds() const { return impl_->setup_seconds; }
const EngineOptions& FrameEngine::options() const { return impl_->options; }
size_t FrameEngine::view_points() const {
  return impl_->gpu ? impl_->gpu->view_points() : impl_->cpu->view_points(impl_->options.rate);
}
const gpu::GpuRelighter* FrameEngine::gpu_relighter() const { return impl_->gpu.get(); }
bool FrameEngine::refining() const { return impl_->gpu ? impl_->gpu->refining() : impl_->cpu_refining; }
const CpuRelighter* FrameEngine::cpu_relighter() const { return impl_->cpu.get(); }

const Image& FrameEngine::render(const std::vector<Light>& lights, const FrameSettings& settings, std::string* stats,
                                 FrameTimings* timings) {
  Impl& m = *impl_;
  if (m.gpu)
    m.render_gpu(lights, settings, stats, timings);
  else
    m.render_cpu(lights, settings, stats, timings);
  // Never a NaN image: the relighters do not produce them; if one ever did, the frame fails.
  if (!m.finite()) throw Error("relit frame has non-finite values (a bug: please report)");
  m.statics_checked = true;
  m.first = false;
  m.last = settings;
  const auto t0 = std::chrono::steady_clock::now();
  const Image& out = m.with_environment(settings);
  const double env_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (timings) timings->env_ms = env_ms;
  if (stats && &out != &m.frame) {
    char line[160];
    std::snprintf(line, sizeof line, "  environment (%s%s)             %8.3f ms\n", env_mode_name(settings.env_mode),
                  m.gpu_env && settings.env_mode == EnvMode::Prt ? ", on the device, read back" : "", env_ms);
    *stats += line;
  }
  return out;
}

void FrameEngine::render_on_device(const std::vector<Light>& lights, const FrameSettings& settings) {
  Impl& m = *impl_;
  if (!m.gpu) {
    render(lights, settings);
    return;
  }
  m.render_gpu(lights, settings, nullptr, nullptr, /*read_back=*/false);
  if (m.env && (settings.env_mode == EnvMode::Irradiance || m.transfer->env.present()))
    m.env_lighting(settings, /*to_host=*/false);
  else
    m.on_device = false;
  m.first = false;
  m.last = settings;
}

const gpu::Buffer* FrameEngine::env_buffer() const {
  return impl_->gpu_env && impl_->on_device ? &impl_->gpu_env->env() : nullptr;
}

const Image& FrameEngine::host_frame() {
  Impl& m = *impl_;
  if (m.host_stale) {
    m.gpu->read_back_into(m.frame, /*static_aovs=*/!m.statics_read);
    m.statics_read = true;
    m.host_stale = false;
    if (!m.finite()) throw Error("relit frame has non-finite values (a bug: please report)");
    m.statics_checked = true;
    return m.with_environment(m.last);
  }
  return m.env && (m.last.env_mode == EnvMode::Irradiance || m.transfer->env.present()) ? m.env_frame : m.frame;
}

gpu::GpuFrameOptions FrameEngine::Impl::gpu_options(const FrameSettings& s) const {
  gpu::GpuFrameOptions go;
  go.rect_samples = rect_samples(s);
  go.rect_pass_samples = s.relight.rect_pass_samples;
  go.multibounce = s.relight.multibounce;
  go.exposure = s.relight.exposure;
  go.shadows = s.shadows;
  go.technique = options.technique;
  go.map_size = options.map_size;
  go.surface_lookups = options.surface_lookups;
  return go;
}

size_t FrameEngine::warm(const std::vector<Light>& lights, const FrameSettings& settings, size_t budget) {
  Impl& m = *impl_;
  return m.gpu ? m.gpu->warm_variants(lights, m.gpu_options(settings), budget) : 0;
}

void FrameEngine::Impl::render_gpu(const std::vector<Light>& lights, const FrameSettings& s, std::string* stats,
                                   FrameTimings* timings, bool read_back) {
  const gpu::GpuFrameOptions go = gpu_options(s);
  std::vector<std::pair<std::string, double>> stages;
  // frame is ours (callers see it const): its static AOVs, written by the first read-back, stay.
  gpu->render_on_device(lights, go, stats || timings ? &stages : nullptr);
  host_stale = true;
  if (read_back) {
    gpu->read_back_into(frame, /*static_aovs=*/!statics_read);
    statics_read = true;
    host_stale = false;
  }
  if (stats) {
    char line[160];
    if (first) {
      std::snprintf(line, sizeof line, "  upload once: %.1f MiB in %.3f s\n", gpu->uploaded_bytes() / 1048576.0,
                    setup_seconds);
      *stats += line;
    }
    for (const auto& [stage, ms] : stages) {
      std::snprintf(line, sizeof line, "  %-30s %8.3f ms\n", stage.c_str(), ms);
      *stats += line;
    }
    std::snprintf(line, sizeof line,
                  "  lights re-shadowed this frame: %u (%u through shadow maps, %u^2 faces, %zu triangles drawn, "
                  "%.1f%% of their texels rendered)\n",
                  gpu->lights_recomputed(), gpu->lights_mapped(), options.map_size, gpu->shadow_triangles(),
                  100 * gpu->shadow_texels_rendered());
    *stats += line;
    if (gpu->lookup_surfaces() > 0) {
      std::snprintf(line, sizeof line, "  shadow maps looked up once per surface: %zu surfaces for %zu view points\n",
                    gpu->lookup_surfaces(), gpu->view_points());
      *stats += line;
    }
    if (gpu->composited_only()) *stats += "  lights and settings as in the last frame: only the composite ran\n";
    if (gpu->lights_mapped() && ctx->cpu_device())
      *stats += "  (on this CPU device, timestamps after shadow-map rendering are not reliable)\n";
  }
  if (timings) timings->gpu = std::move(stages);
}

void FrameEngine::Impl::render_cpu(const std::vector<Light>& lights, const FrameSettings& s, std::string* stats,
                                   FrameTimings* timings) {
  std::vector<Light> l = lights;
  if (!s.shadows)
    for (Light& x : l) x.shadows = false;
  RelightOptions ro = s.relight;
  ro.shading_rate = options.rate;
  ro.rect_samples = rect_samples(s);
  RelightStats st;
  cpu_refining = false;  // (a frame that fails leaves no refine to continue)
  Image next = cpu->render(l, ro, &st, &cpu_cache);
  cpu_refining = st.refining;
  cpu_cache.recycle(std::move(frame));  // (the next frame's buffer: two alternate)
  frame = std::move(next);
  if (stats) {
    char line[480];
    std::snprintf(line, sizeof line,
                  "  direct at view samples %.3f s, direct at gather samples %.3f s, M multiply %.3f s, "
                  "F multiply %.3f s, composite %.3f s, %.3g shadow rays\n"
                  "  lights shaded this frame: %zu (%zu more from the light cache)\n"
                  "  negative indirect (truncation) clamped at %zu pixels, %.3g%% of indirect energy\n",
                  st.seconds_direct_view, st.seconds_direct_gather, st.seconds_m, st.seconds_f, st.seconds_composite,
                  double(st.shadow_rays), st.lights_shaded, st.lights_cached, st.negative_pixels,
                  100 * st.negative_energy / std::max(1e-30, st.indirect_energy));
    *stats += line;
  }
  if (timings) timings->cpu = st;
}

bool FrameEngine::Impl::finite() const {
  const size_t nc = frame.channels.size();
  if (nc == 0) return true;
  // After the first frame, the lit channels alone: the AOVs after them are the relighter's own
  // (copied or kept from frame to frame, on either path), already checked.
  const size_t checked = !statics_checked ? nc : std::min(nc, kLitChannels);
  const size_t pixels = frame.data.size() / nc;
  return tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, pixels, 4096), true,
      [&](const tbb::blocked_range<size_t>& r, bool ok) {
        if (!ok) return false;
        bool bad = false;  // (no early exit within a block: no branch a value)
        for (size_t p = r.begin(); p < r.end(); ++p)
          for (size_t c = 0; c < checked; ++c) bad |= !std::isfinite(frame.data[p * nc + c]);
        return !bad;
      },
      [](bool a, bool b) { return a && b; });
}

}  // namespace relight
