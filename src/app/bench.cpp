// relight bench: per-frame cost of relighting with lights moving every frame, per stage, on
// the GPU and the CPU path, and the F multiply against the device's streaming bandwidth.
#include "app/bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <Eigen/Geometry>
#include <thread>

#include "app/common.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/metrics.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/rng.h"
#include "engine/frame_engine.h"
#include "gpu/relighter_gpu.h"
#include "transfer/coarse_grid.h"
#include "transfer/f_tiles.h"
#include "transfer/direct_lanes.h"
#include "transfer/relight_cpu.h"
#include "transfer/rows_cpu.h"

namespace relight {

namespace {
// "4.17x" (then `of`), or "n/a" where there is no bound (nothing streamed: no F rows, every pixel background).
std::string times(double measured, double bound, const char* of = "") {
  if (!(bound > 0) || !std::isfinite(measured / bound)) return "n/a (nothing streamed)";
  char t[64];
  std::snprintf(t, sizeof t, "%.2fx%s", measured / bound, of);
  return t;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The processor the figures came from, as Linux names it ("AMD EPYC (family 25, model 1, 2445
// MHz)"): "AMD EPYC" alone names several generations, and llvmpipe's run time differs twofold
// between two of them on the same benchmark. Empty where /proc/cpuinfo says nothing.
std::string host_cpu() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, name, family, model, mhz;
  auto value = [&](const char* key, std::string& v) {
    if (!v.empty() || line.rfind(key, 0) != 0) return;
    const size_t colon = line.find(':');
    if (colon != std::string::npos && colon + 2 <= line.size()) v = line.substr(colon + 2);
  };
  while (std::getline(in, line)) {
    value("model name", name), value("cpu family", family), value("model\t", model), value("cpu MHz", mhz);
    if (line.empty() && !name.empty()) break;  // the first processor's block
  }
  if (name.empty()) return "";
  std::string extra;
  if (!family.empty()) extra += "family " + family;
  if (!model.empty()) extra += (extra.empty() ? "" : ", ") + std::string("model ") + model;
  if (!mhz.empty()) extra += (extra.empty() ? "" : ", ") + mhz.substr(0, mhz.find('.')) + " MHz";
  return extra.empty() ? name : name + " (" + extra + ")";
}

// `count` lights: the scene's, then point lights added around the scene centre; frame f moves
// the first `moving` of them on a small circle (the others stay where frame -1 put them).
std::vector<Light> moving_lights(const Scene& scene, int count, int moving, int frame) {
  std::vector<Light> base = scene.lights;
  const Vec3 c = (scene.bounds_min + scene.bounds_max) * 0.5f;
  const float r = scene.extent() * 0.15f;
  while (static_cast<int>(base.size()) < count) {
    Light l;
    l.type = Light::Type::Point;
    float a = 2.1f * base.size();
    l.position = c + Vec3(std::cos(a) * r, 0.2f * r, std::sin(a) * r);
    l.intensity = luminance(scene.lights.empty() ? Vec3(1) : scene.lights[0].scaled()) * 0.5f + 0.1f;
    base.push_back(l);
  }
  base.resize(count);
  for (int i = 0; i < count; ++i) {
    float a = 0.35f * static_cast<float>(i < moving ? frame : -1) + 1.3f * i;
    base[i].position += Vec3(std::cos(a), 0, std::sin(a)) * (scene.extent() * 0.02f);
    base[i].enabled = true;
  }
  return base;
}
// The machine's streaming bandwidth for the CPU path: memcpy of `bytes` (read + write counted),
// median of `repeats`, on one thread per core (TBB).
double host_copy_bandwidth(size_t bytes, int repeats) {
  std::vector<uint8_t> a(bytes, 1), b(bytes, 0);
  std::vector<double> gbs;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    const size_t chunk = size_t(1) << 22;
    tbb::parallel_for(size_t(0), bytes / chunk, [&](size_t i) { std::memcpy(&b[i * chunk], &a[i * chunk], chunk); });
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    gbs.push_back(2.0 * bytes / s);
  }
  return median(gbs);
}

// A sum of n words (n a multiple of 32, w 64-byte aligned): the host's fastest streaming read,
// in the widest vectors the processor has (a read-only stream on this VM is bound by the core,
// not by memory: 20 GB/s in 16-byte vectors, 24 in 32-byte ones, 32 in 64-byte ones).
uint64_t sum_scalar(const uint64_t* w, size_t n) {
  uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (size_t i = 0; i < n; i += 4) s0 += w[i], s1 += w[i + 1], s2 += w[i + 2], s3 += w[i + 3];
  return s0 + s1 + s2 + s3;
}
#if defined(__x86_64__)
__attribute__((target("avx2"))) uint64_t sum_avx2(const uint64_t* w, size_t n) {
  __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0;
  for (size_t i = 0; i < n; i += 16) {
    a0 = _mm256_add_epi64(a0, _mm256_load_si256(reinterpret_cast<const __m256i*>(w + i)));
    a1 = _mm256_add_epi64(a1, _mm256_load_si256(reinterpret_cast<const __m256i*>(w + i + 4)));
    a2 = _mm256_add_epi64(a2, _mm256_load_si256(reinterpret_cast<const __m256i*>(w + i + 8)));
    a3 = _mm256_add_epi64(a3, _mm256_load_si256(reinterpret_cast<const __m256i*>(w + i + 12)));
  }
  alignas(32) uint64_t t[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(t), _mm256_add_epi64(_mm256_add_epi64(a0, a1), _mm256_add_epi64(a2, a3)));
  return t[0] + t[1] + t[2] + t[3];
}
__attribute__((target("avx512f"))) uint64_t sum_avx512(const uint64_t* w, size_t n) {
  __m512i a0 = _mm512_setzero_si512(), a1 = a0, a2 = a0, a3 = a0;
  for (size_t i = 0; i < n; i += 32) {
    a0 = _mm512_add_epi64(a0, _mm512_load_si512(w + i));
    a1 = _mm512_add_epi64(a1, _mm512_load_si512(w + i + 8));
    a2 = _mm512_add_epi64(a2, _mm512_load_si512(w + i + 16));
    a3 = _mm512_add_epi64(a3, _mm512_load_si512(w + i + 24));
  }
  alignas(64) uint64_t t[8];
  _mm512_store_si512(t, _mm512_add_epi64(_mm512_add_epi64(a0, a1), _mm512_add_epi64(a2, a3)));
  return t[0] + t[1] + t[2] + t[3] + t[4] + t[5] + t[6] + t[7];
}
#endif
uint64_t (*fastest_sum())(const uint64_t*, size_t) {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return sum_avx512;
  if (__builtin_cpu_supports("avx2")) return sum_avx2;
#endif
  return sum_scalar;
}

// The machine's read-only streaming bandwidth: fastest_sum() over `bytes`, the best of `repeats`
// (as STREAM reports: the rate the machine can reach), on one thread per core. On a CPU device
// (lavapipe) its memory is this memory, and a kernel that only reads (the F multiply) is bound
// by this rate rather than by a copy's.
double host_read_bandwidth(size_t bytes, int repeats) {
  const size_t chunk = size_t(1) << 19;  // words: 4 MiB
  const size_t chunks = std::max<size_t>(1, bytes / 8 / chunk);
  std::unique_ptr<uint64_t[], void (*)(void*)> a(static_cast<uint64_t*>(std::aligned_alloc(64, chunks * chunk * 8)),
                                                 std::free);
  if (!a) return 0;
  for (size_t i = 0; i < chunks * chunk; ++i) a[i] = i;
  const auto sum = fastest_sum();
  std::vector<double> gbs;
  std::vector<uint64_t> sums(chunks);
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) { sums[c] = sum(&a[c * chunk], chunk); });
    double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    gbs.push_back(static_cast<double>(chunks * chunk * 8) / sec);
  }
  uint64_t total = 0;
  for (uint64_t v : sums) total += v;
  if (total != chunks * chunk * (chunks * chunk - 1) / 2) return 0;  // (the sums are used, and right)
  return *std::max_element(gbs.begin(), gbs.end());
}
}  // namespace

int run_bench(const Scene& scene, Transfer& t, const BenchOptions& o) {
  const ShadingRate rate = parse_shading_rate(o.shading_rate, "", "--shading-rate");
  if (o.moving > o.lights)
    fail("", "--moving", std::to_string(o.moving) + " is more than the " + std::to_string(o.lights) + " lights (--lights)");
  const int moving = o.moving > 0 ? o.moving : o.lights;
  std::printf("relight bench: %s, %dx%d, %d view samples/pixel, shading rate %s, %zu gather samples, %zu F rows "
              "(%zu coefficients), %d lights, %d moving every frame, %d frames\n",
              scene.source.c_str(), t.view.width, t.view.height, t.view.spp, shading_rate_name(rate),
              t.gather.samples.size(), t.F.rows(), t.F.coefficients(), o.lights, moving, o.frames);
  nlohmann::json out = {{"scene", scene.source}, {"width", t.view.width}, {"height", t.view.height},
                        {"view_spp", t.view.spp}, {"gather", t.gather.samples.size()}, {"f_rows", t.F.rows()},
                        {"f_coefficients", t.F.coefficients()}, {"m_coefficients", t.M.coefficients()},
                        {"lights", o.lights}, {"moving", moving}, {"shading_rate", shading_rate_name(rate)}};
  const std::string cpu_name = host_cpu();
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("host: %s, %u hardware threads\n", cpu_name.empty() ? "processor not named" : cpu_name.c_str(), cores);
  out["host_cpu"] = cpu_name, out["host_threads"] = cores;
  // The host's read-only streaming rate, before any Vulkan device is made (on a CPU device its
  // threads share these cores): the bound of a kernel that only reads, on the CPU path and on a
  // CPU device.
  const double host_read = host_read_bandwidth(size_t(256) << 20, 9);
  // The CPU path: the reference for the GPU's last frame and the path `--device cpu` times.
  EngineOptions eo;
  eo.technique = gpu::parse_shadow_technique(o.gpu_shadows);
  eo.map_size = o.shadow_map_size;
  eo.surface_lookups = o.map_lookups != "sample";
  eo.rate = rate;
  FrameEngine cpu(scene, t, /*use_gpu=*/false, eo);
  if (o.gpu) {
    gpu::ContextOptions co;
    co.loads = o.gpu_loads == "storage" ? gpu::Loads::Storage : o.gpu_loads == "texels" ? gpu::Loads::Texels : gpu::Loads::Auto;
    gpu::Context ctx(co);
    const double host_read_bw = ctx.cpu_device() ? host_read : 0;
    // Bandwidth first: on lavapipe, timestamps after raster work are not reliable.
    const double bw = gpu::measure_copy_bandwidth(ctx, size_t(256) << 20, 5);
    const double read_bw = gpu::measure_shader_read_bandwidth(ctx, size_t(256) << 20, 5);
    // The frames as a shot's frame loop makes them: one engine on this context, its frame reused.
    EngineOptions geo = eo;
    geo.f_values = gpu::parse_f_values(o.f_values, "--f-values");
    FrameEngine engine(scene, t, /*use_gpu=*/true, geo, &ctx);
    const gpu::GpuRelighter& relighter = *engine.gpu_relighter();
    std::map<std::string, std::vector<double>> stages;
    std::vector<double> frames;
    std::vector<Light> lights = moving_lights(scene, o.lights, moving, -1);
    const Image* frame = &engine.render(lights, {});  // warm-up (and the static AOVs, written once)
    for (int f = 0; f < o.frames; ++f) {
      FrameTimings timings;
      lights = moving_lights(scene, o.lights, moving, f);
      auto t0 = std::chrono::steady_clock::now();
      frame = &engine.render(lights, {}, nullptr, &timings);
      frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      for (const auto& [name, ms] : timings.gpu) stages[name].push_back(ms);
      if (engine.has_environment()) stages["environment (PRT, read back)"].push_back(timings.env_ms);
    }
    if (engine.has_environment()) {
      // The environment alone as the window makes it: the rig unchanged (the relighter runs only
      // its composite), the environment turned each frame (PRT on the device, nothing read back).
      std::vector<double> env_frames;
      for (int f = 0; f < o.frames; ++f) {
        FrameSettings fs;
        EnvLook look = env_look(*scene.environment);
        look.rotation = look.rotation * Eigen::AngleAxisd(0.1 * (f + 1), Eigen::Vector3d::UnitY()).toRotationMatrix();
        fs.env = look;
        const auto e0 = std::chrono::steady_clock::now();
        engine.render_on_device(lights, fs);
        env_frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - e0).count());
      }
      std::printf("gpu: the environment turned, lights unchanged, left on the device (%s, SH order %d): %.2f ms median\n",
                  (t.env_cpca.present() ? "CPCA " + std::to_string(t.env_cpca.clusters()) + "x" +
                                              std::to_string(t.env_cpca.vectors)
                                        : std::string("SH vectors"))
                      .c_str(),
                  t.env.order, median(env_frames));
      out["gpu_env_frame_ms"] = median(env_frames);
      lights = moving_lights(scene, o.lights, moving, o.frames - 1);
      frame = &engine.render(lights, {});  // (the last frame again, for the comparison below)
    }
    const double frame_ms = median(frames);
    const bool mapped = relighter.lights_mapped() > 0;
    const uint32_t recomputed = relighter.lights_recomputed();  // the last frame's: the moving ones
    const std::string maps = "raster shadow maps (" + std::to_string(o.shadow_map_size) + "^2 faces)";
    std::printf("gpu (%s, shadows: %s, loads: %s): frame %.2f ms median end to end (upload, all passes, read-back) = "
                "%.1f fps\n",
                ctx.name().c_str(), mapped ? maps.c_str() : "shadow rays",
                ctx.texel_loads() ? "texel buffers" : "storage buffers", frame_ms, 1000 / frame_ms);
    std::printf("  shaded view points: %zu; lights re-shadowed each frame: %u of %d (the others cached)\n",
                relighter.view_points(), recomputed, o.lights);
    out["view_points"] = relighter.view_points();
    if (relighter.transfer().f_tiles()) {
      const auto [scalar, rgb] = relighter.transfer().f_tile_kinds();
      const double per_tile = double(relighter.transfer().f_tile_entries()) / std::max(1u, scalar + rgb);
      const auto [tw, th] = gpu::GpuTransfer::f_tile_size();
      const bool snorm8 = relighter.transfer().f_values() == gpu::FValues::Snorm8;
      std::printf("  F multiply in pixel tiles of %dx%d: %u (%u of them RGB), %.1f entries a tile = %.1f coefficient "
                  "fetches a pixel; values %s (%d bytes a slot and entry)\n",
                  tw, th, scalar + rgb, rgb, per_tile, per_tile / (tw * th), snorm8 ? "snorm8" : "half",
                  snorm8 ? 1 : 2);
      out["gpu_f_values"] = snorm8 ? "snorm8" : "half";
      out["gpu_f_tiles"] = scalar + rgb, out["gpu_f_tile_entries"] = relighter.transfer().f_tile_entries();
    }
    if (mapped) {
      std::printf("  triangles drawn into the shadow maps: %zu over %u lights, of %zu each (the others shadow no "
                  "shaded point from the light)\n",
                  relighter.shadow_triangles(), relighter.lights_mapped(), scene.triangles.size());
      out["shadow_triangles"] = relighter.shadow_triangles();
      std::printf("  shadow-map texels rendered (cleared, then drawn): %.1f%% of those lights' layers (where their "
                  "triangles may write or last wrote)\n",
                  100 * relighter.shadow_texels_rendered());
      out["shadow_texels_rendered"] = relighter.shadow_texels_rendered();
      if (relighter.lookup_surfaces() > 0)
        std::printf("  shadow-map lookups: once per surface (a pixel's points on one triangle), %zu surfaces for %zu "
                    "view points\n",
                    relighter.lookup_surfaces(), relighter.view_points());
      else
        std::printf("  shadow-map lookups: at every shaded view point\n");
      out["lookup_surfaces"] = relighter.lookup_surfaces();
    }
    if (mapped && ctx.cpu_device())
      std::printf("  (on this CPU device the per-stage timestamps after shadow-map rendering are not reliable;\n"
                  "   the end-to-end frame time is measured on the host)\n");
    {
      // Run time against error: the last frame against the CPU path's (Embree's shadow rays).
      const Image& ref = cpu.render(lights, {});
      const std::vector<std::string> direct = {"direct.R", "direct.G", "direct.B"};
      const double over = luminance_over_fraction(*frame, ref, direct, 0.05);
      const double direct_rel = compare_images(*frame, ref, direct).rel_rmse;
      const double beauty_rel = compare_images(*frame, ref, {"R", "G", "B"}).rel_rmse;
      const ImageMetrics ind = compare_images(*frame, ref, {"indirect.R", "indirect.G", "indirect.B"});
      std::printf("  against the CPU path (Embree's shadow rays), the last frame: direct light differs by > 5%% on "
                  "%.3f%% of pixels\n    (1%% allowed), direct relRMSE %.4f, beauty relRMSE %.4f, indirect relRMSE "
                  "%.4f (mean ratio %.4f)\n",
                  100 * over, direct_rel, beauty_rel, ind.rel_rmse, ind.mean_ratio);
      out["gpu_vs_cpu_direct_over_5pct"] = over;
      out["gpu_vs_cpu_direct_rel_rmse"] = direct_rel, out["gpu_vs_cpu_beauty_rel_rmse"] = beauty_rel;
      out["gpu_vs_cpu_indirect_rel_rmse"] = ind.rel_rmse, out["gpu_vs_cpu_indirect_mean_ratio"] = ind.mean_ratio;
    }
    out["gpu_shadows"] = mapped ? "maps" : "rays";
    if (mapped) out["shadow_map_size"] = o.shadow_map_size;
    out["gpu_loads"] = ctx.texel_loads() ? "texels" : "storage";
    for (const auto& [name, v] : stages) std::printf("  %-30s %9.3f ms (median)\n", name.c_str(), median(v));
    const double f_bytes = static_cast<double>(relighter.transfer().f_stream_bytes());
    const double f_ms = median(stages["F multiply"]);
    const double bound_ms = bw > 0 ? f_bytes / bw * 1e3 : 0;
    std::printf("  streaming bandwidth (device buffer copy, median of 5): %.2f GB/s\n", bw * 1e-9);
    std::printf("  F multiply streams %.1f MB: bound %.3f ms, measured %.3f ms = %s\n",
                f_bytes * 1e-6, bound_ms, f_ms, times(f_ms, bound_ms, " the bound").c_str());
    const double read_bound_ms = read_bw > 0 ? f_bytes / read_bw * 1e3 : 0;
    std::printf("  shader streaming read (stream.comp, 16-byte loads, median of 5): %.2f GB/s: F's bytes in %.3f ms,\n"
                "    the F multiply = %s\n",
                read_bw * 1e-9, read_bound_ms, times(f_ms, read_bound_ms, " that").c_str());
    const double host_read_ms = host_read_bw > 0 ? f_bytes / host_read_bw * 1e3 : 0;
    if (host_read_bw > 0)
      std::printf("  host streaming read (this CPU device's memory: a sum in the widest vectors, one thread per core,\n"
                  "    best of 9): %.2f GB/s:"
                  " F's bytes in %.3f ms, the F multiply = %s\n",
                  host_read_bw * 1e-9, host_read_ms, times(f_ms, host_read_ms, " that").c_str());
    const double m_bytes = static_cast<double>(relighter.transfer().m_stream_bytes());
    const double m_ms = median(stages["M multiply"]);
    const double m_bound_ms = bw > 0 ? m_bytes / bw * 1e3 : 0;
    std::printf("  M multiply streams %.1f MB: bound %.3f ms, measured %.3f ms = %s\n",
                m_bytes * 1e-6, m_bound_ms, m_ms, times(m_ms, m_bound_ms, " the bound").c_str());
    // Flat keys (one per line in the file), so shell scripts can read them without a JSON parser.
    double direct_ms = 0;
    for (const auto& [name, v] : stages)
      if (name.rfind("direct", 0) == 0 || name.rfind("sum", 0) == 0) direct_ms += median(v);
    out["gpu_device"] = ctx.name();
    out["gpu_lights_recomputed"] = recomputed;
    out["gpu_frame_ms"] = frame_ms, out["gpu_fps"] = 1000 / frame_ms, out["gpu_direct_ms"] = direct_ms;
    out["gpu_bandwidth_gbs"] = bw * 1e-9, out["gpu_f_bytes"] = f_bytes, out["gpu_f_ms"] = f_ms;
    out["gpu_f_bound_ms"] = bound_ms, out["gpu_m_bytes"] = m_bytes, out["gpu_m_ms"] = m_ms;
    out["gpu_m_bound_ms"] = m_bound_ms;
    out["gpu_shader_read_gbs"] = read_bw * 1e-9, out["gpu_f_shader_read_ms"] = read_bound_ms;
    if (host_read_bw > 0) out["gpu_host_read_gbs"] = host_read_bw * 1e-9, out["gpu_f_host_read_ms"] = host_read_ms;
    for (const auto& [name, v] : stages) out["gpu_stages"][name] = median(v);
  }
  if (o.cpu) {
    out["view_points"] = cpu.view_points();
    std::vector<double> frames, dv, dg, m, fm, comp, env;
    size_t shaded = 0, lit = 0;  // the last frame's lights shaded, and lit
    for (int f = 0; f < o.cpu_frames; ++f) {
      FrameTimings timings;
      const RelightStats& st = timings.cpu;
      const std::vector<Light> lights = moving_lights(scene, o.lights, moving, f);
      auto t0 = std::chrono::steady_clock::now();
      cpu.render(lights, {}, nullptr, &timings);
      frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      dv.push_back(st.seconds_direct_view * 1e3), dg.push_back(st.seconds_direct_gather * 1e3);
      env.push_back(timings.env_ms);
      m.push_back(st.seconds_m * 1e3), fm.push_back(st.seconds_f * 1e3), comp.push_back(st.seconds_composite * 1e3);
      shaded = st.lights_shaded, lit = st.lights_shaded + st.lights_cached;
    }
    std::printf("cpu (Embree + TBB): frame %.2f ms median = %.1f fps; direct view %.2f, direct gather %.2f, "
                "M %.2f, F %.2f, composite %.2f ms\n"
                "  lights shaded each frame: %zu of %zu (the others from the light cache)\n",
                median(frames), 1000 / median(frames), median(dv), median(dg), median(m), median(fm), median(comp),
                shaded, lit);
    // The CPU multiplies stream F's tiles (or its packed rows: words + row headers) and the
    // coefficients.
    const CpuRelighter& relighter = *cpu.cpu_relighter();
    const bool tiled = relighter.f_tiled();
    const double hbw = host_copy_bandwidth(size_t(256) << 20, 5);
    const double f_bytes = static_cast<double>(tiled ? relighter.f_tiles().bytes() : t.F.bytes()),
                 m_bytes = static_cast<double>(t.M.bytes());
    const char* f_form = tiled ? "tiles" : "rows";
    if (tiled) {
      const FTiles& ft = relighter.f_tiles();
      const double entries = double(ft.kind[0].entries + ft.kind[1].entries), tiles = double(ft.kind[0].tiles() + ft.kind[1].tiles());
      std::printf("  F multiply in pixel tiles of %dx%d: %.0f (%zu of them RGB), %.1f entries a tile = %.1f coefficient "
                  "fetches a pixel (rows: %.1f)\n",
                  RELIGHT_F_TILE_W, RELIGHT_F_TILE / RELIGHT_F_TILE_W, tiles, ft.kind[1].tiles(), entries / std::max(1.0, tiles),
                  entries / std::max<double>(1, t.view.width * t.view.height),
                  double(t.F.coefficients()) / std::max<double>(1, t.view.width * t.view.height));
      out["cpu_f_tiles"] = tiles, out["cpu_f_tile_entries"] = entries;
    }
    std::printf("  host streaming bandwidth (memcpy, read + write, median of 5): %.2f GB/s\n"
                "  F %s %.1f MB: bound %.3f ms, F %.3f ms = %s; M rows %.1f MB: bound %.3f ms, M %.3f ms = %s\n",
                hbw * 1e-9, f_form, f_bytes * 1e-6, f_bytes / hbw * 1e3, median(fm),
                times(median(fm), f_bytes / hbw * 1e3).c_str(), m_bytes * 1e-6, m_bytes / hbw * 1e3, median(m),
                times(median(m), m_bytes / hbw * 1e3).c_str());
    if (host_read > 0)
      std::printf("  host streaming read (a sum in the widest vectors, best of 9): %.2f GB/s: F %s in %.3f ms, F = %s\n",
                  host_read * 1e-9, f_form, f_bytes / host_read * 1e3,
                  times(median(fm), f_bytes / host_read * 1e3, " that").c_str());
    // The F kernels side by side, alternated (the frame's F stage also has the Haar transform,
    // the probes and the per-pixel sums): rows and tiles, each through the fast kernel and the
    // portable one.
    {
      std::vector<Coef4> H(t.gather.samples.size());
      Rng rng(7, 1);
      for (Coef4& h : H) h = {{rng.uniform(), rng.uniform(), rng.uniform(), 0.0f}};
      const size_t pixels = size_t(t.view.width) * t.view.height;
      std::vector<Vec3> a(t.F.rows()), b(t.F.rows()), ta(pixels), tb(pixels);
      std::vector<double> ms[4];
      auto timed = [](std::vector<double>& v, const auto& f) {
        auto k0 = std::chrono::steady_clock::now();
        f();
        v.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - k0).count());
      };
      for (int i = 0; i < 5; ++i) {
        timed(ms[0], [&] { multiply_rows_cpu(t.F, H, a.data(), RowKernel::Auto); });
        timed(ms[1], [&] { multiply_rows_cpu(t.F, H, b.data(), RowKernel::Generic); });
        if (!tiled) continue;
        timed(ms[2], [&] { multiply_f_tiles_cpu(relighter.f_tiles(), H, ta.data(), RowKernel::Auto); });
        timed(ms[3], [&] { multiply_f_tiles_cpu(relighter.f_tiles(), H, tb.data(), RowKernel::Generic); });
      }
      const double fast = median(ms[0]), generic = median(ms[1]);
      const bool same = std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
      std::printf("  F rows alone, median of 5: %s kernel %.3f ms, generic %.3f ms (%.2fx), the same bits: %s\n",
                  row_kernel_name().c_str(), fast, generic, generic / std::max(1e-9, fast), same ? "yes" : "NO");
      out["cpu_row_kernel"] = row_kernel_name();
      out["cpu_f_rows_ms"] = fast, out["cpu_f_rows_generic_ms"] = generic, out["cpu_f_rows_same_bits"] = same;
      if (tiled) {
        const double tfast = median(ms[2]), tgeneric = median(ms[3]);
        const bool tsame = std::memcmp(ta.data(), tb.data(), ta.size() * sizeof(Vec3)) == 0;
        std::printf("  F tiles alone, alternated with the rows: %s kernel %.3f ms (%.2fx the rows' time), generic %.3f ms, "
                    "the same bits: %s\n",
                    row_kernel_name().c_str(), tfast, tfast / std::max(1e-9, fast), tgeneric, tsame ? "yes" : "NO");
        out["cpu_f_tiles_ms"] = tfast, out["cpu_f_tiles_generic_ms"] = tgeneric, out["cpu_f_tiles_same_bits"] = tsame;
      }
    }
    // Direct light at the view points through the eight-wide kernel (transfer/direct_lanes.h) and
    // through the scalar text, alternated, whole frames of the last rig (no light cache: every light
    // shaded), and their images compared bit for bit.
    {
      const std::vector<Light> lights = moving_lights(scene, o.lights, moving, o.cpu_frames);
      RelightOptions lanes, scalar;
      lanes.shading_rate = scalar.shading_rate = rate;
      scalar.direct_lanes = false;
      std::vector<double> ms[2];
      Image img[2];
      for (int i = 0; i < 5; ++i)
        for (int k = 0; k < 2; ++k) {
          RelightStats st;
          img[k] = relighter.render(lights, k == 0 ? lanes : scalar, &st);
          ms[k].push_back(st.seconds_direct_view * 1e3);
        }
      const bool same = img[0].data.size() == img[1].data.size() &&
                        std::memcmp(img[0].data.data(), img[1].data.data(), img[0].data.size() * sizeof(float)) == 0;
      const char* kernel = direct_lanes_available() ? "avx2 lanes" : "scalar (no AVX2: both)";
      std::printf("  direct view alone, alternated, median of 5: %s %.2f ms, scalar %.2f ms (%.2fx), the same bits: %s\n",
                  kernel, median(ms[0]), median(ms[1]), median(ms[1]) / std::max(1e-9, median(ms[0])), same ? "yes" : "NO");
      out["cpu_direct_view_lanes_ms"] = median(ms[0]), out["cpu_direct_view_scalar_ms"] = median(ms[1]);
      out["cpu_direct_view_same_bits"] = same;
    }
    if (cpu.has_environment()) {
      std::printf("  environment PRT (%s): %.3f ms median\n", t.env_cpca.present() ? "CPCA" : "SH vectors", median(env));
      out["cpu_env_ms"] = median(env);
    }
    out["cpu_frame_ms"] = median(frames), out["cpu_fps"] = 1000 / median(frames);
    out["cpu_lights_shaded"] = shaded;
    out["cpu_direct_view_ms"] = median(dv), out["cpu_direct_gather_ms"] = median(dg);
    out["cpu_direct_ms"] = median(dv) + median(dg);
    out["cpu_bandwidth_gbs"] = hbw * 1e-9, out["cpu_f_bytes"] = f_bytes, out["cpu_f_ms"] = median(fm);
    out["cpu_composite_ms"] = median(comp);
    out["cpu_f_bound_ms"] = f_bytes / hbw * 1e3, out["cpu_m_bytes"] = m_bytes, out["cpu_m_ms"] = median(m);
    out["cpu_m_bound_ms"] = m_bytes / hbw * 1e3;
    if (host_read > 0) out["cpu_host_read_gbs"] = host_read * 1e-9, out["cpu_f_host_read_ms"] = f_bytes / host_read * 1e3;
  }
  if (!o.json.empty())
    atomic_write(o.json, [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << out.dump(2) << "\n"; });
  return 0;
}

const std::vector<QualityLevel> kDefaultInteractiveLevels = {
    {128, 128, false, 0}, {64, 64, true, 256},    {64, 64, true, 256, 2}, {64, 64, true, 256, 2, 4},
    {32, 32, true, 256},  {32, 32, true, 256, 2}, {16, 16, true, 128}};

// The session's quality levels measured as `relight view` uses them while a light is dragged:
// `moving` lights move every frame (the others keep their cached shadows), each level's frame is
// timed end to end, then the full-quality frame of the same rig is made (untimed) and the
// level's frame is compared with it. Level "full" gives the refined frame's cost after a drag
// (what arrives once the mouse stops). One engine per level on one device, as the window has;
// GPU frames are timed as the window makes them, left on the device (no read-back).
int run_interactive_bench(const Scene& scene, const Transfer& t, const BenchOptions& o) {
  if (o.moving > o.lights)
    fail("", "--moving", std::to_string(o.moving) + " is more than the " + std::to_string(o.lights) + " lights (--lights)");
  const int moving = o.moving > 0 ? o.moving : 1;
  EngineOptions eo;
  eo.technique = gpu::parse_shadow_technique(o.gpu_shadows);
  eo.map_size = o.shadow_map_size;
  eo.surface_lookups = o.map_lookups != "sample";
  eo.rate = parse_shading_rate(o.shading_rate, "", "--shading-rate");
  std::vector<QualityLevel> ladder;
  // (the lights the frames render: the scene's and the added ones, every one enabled)
  const std::vector<Light> bench_lights = moving_lights(scene, o.lights, moving, -1);
  for (const QualityLevel& l : o.levels.empty() ? kDefaultInteractiveLevels : o.levels) {
    if (o.levels.empty() && l.rect_samples > 0 && !rect_samples_cut(l, bench_lights)) {
      std::printf("note: level %s left out: no rect light to shade with fewer samples\n", l.name().c_str());
    } else if (level_cuts(t, l, eo, &bench_lights)) {
      ladder.push_back(l);
    } else if (!o.levels.empty()) {
      fail("", "--level", l.name() + " is full quality for this transfer and these options (it cuts nothing)");
    } else {
      std::printf("note: level %s left out: it cuts nothing here\n", l.name().c_str());
    }
  }
  const std::string cpu_name = host_cpu();
  std::printf("relight bench --interactive: %s, %dx%d, %zu F rows (%zu coefficients), %d lights, %d moving every "
              "frame\nhost: %s, %u hardware threads\n",
              scene.source.c_str(), t.view.width, t.view.height, t.F.rows(), t.F.coefficients(), o.lights, moving,
              cpu_name.empty() ? "processor not named" : cpu_name.c_str(), std::thread::hardware_concurrency());
  nlohmann::json out = {{"scene", scene.source}, {"width", t.view.width}, {"height", t.view.height},
                        {"f_coefficients", t.F.coefficients()}, {"lights", o.lights}, {"moving", moving},
                        {"host_cpu", cpu_name}};
  const std::vector<std::string> beauty = {"R", "G", "B"}, direct = {"direct.R", "direct.G", "direct.B"},
                                 indirect = {"indirect.R", "indirect.G", "indirect.B"};
  for (const bool use_gpu : {true, false}) {
    if (use_gpu ? !o.gpu : !o.cpu) continue;
    std::unique_ptr<gpu::Context> ctx;
    if (use_gpu) {
      gpu::ContextOptions co;
      co.loads = o.gpu_loads == "storage" ? gpu::Loads::Storage
                 : o.gpu_loads == "texels" ? gpu::Loads::Texels
                                           : gpu::Loads::Auto;
      ctx = std::make_unique<gpu::Context>(co);
    }
    LeveledEngine levels(scene, t, use_gpu, eo, ctx.get(), ladder);
    const int frames = use_gpu ? o.frames : o.cpu_frames;
    std::printf("%s, %d frames a level:\n  %-46s %10s %7s %15s %15s %15s\n",
                levels.engine(0).where().c_str(), frames, "level", "frame ms", "fps", "beauty relRMSE",
                "direct relRMSE", "indirect ratio");
    nlohmann::json rows = nlohmann::json::array();
    for (size_t i = 0; i < levels.levels(); ++i) {
      FrameEngine& engine = levels.engine(i);
      engine.render(moving_lights(scene, o.lights, moving, -1), {});  // warm-up: every light shadowed once
      std::vector<double> ms, beauty_rel, direct_rel, indirect_ratio;
      for (int f = 0; f < frames; ++f) {
        const std::vector<Light> lights = moving_lights(scene, o.lights, moving, f);
        const bool last = f + 1 == frames;
        // As the window makes it: on the GPU path the frame stays on the device (the viewport's
        // pixels are made there); the read-back for the comparison is not timed.
        const auto t0 = std::chrono::steady_clock::now();
        engine.render_on_device(lights, {});
        ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        if (i == 0) continue;
        const Image cheap = engine.host_frame();
        const Image& full = levels.engine(0).render(lights, {});
        beauty_rel.push_back(compare_images(cheap, full, beauty).rel_rmse);
        direct_rel.push_back(compare_images(cheap, full, direct).rel_rmse);
        indirect_ratio.push_back(compare_images(cheap, full, indirect).mean_ratio);
        if (last && !o.level_images.empty()) {
          const std::string base = o.level_images + "/level" + std::to_string(i) + (use_gpu ? "-gpu" : "-cpu");
          write_exr(base + ".exr", cheap, "lin_rec709");
          write_exr(base + "-full.exr", full, "lin_rec709");
        }
      }
      const double m = median(ms);
      const QualityLevel& l = levels.level(i);
      const std::string name = i == 0 ? "full (the refined frame)" : l.name();
      if (i == 0)
        std::printf("  %-46s %10.2f %7.1f %15s %15s %15s\n", name.c_str(), m, 1000 / m, "0", "0", "1");
      else
        std::printf("  %-46s %10.2f %7.1f %15.4f %15.4f %15.4f\n", name.c_str(), m, 1000 / m, median(beauty_rel),
                    median(direct_rel), median(indirect_ratio));
      nlohmann::json row = {{"level", l.name()}, {"coeffs", l.coeffs},    {"coeffs_m", l.coeffs_m},
                            {"pixel_rate", l.pixel_rate}, {"map_size", l.map_size}, {"grid", l.grid},
                            {"rect_samples", l.rect_samples}, {"frame_ms", m},
                            {"fps", 1000 / m}};
      if (i > 0)
        row["beauty_rel_rmse"] = median(beauty_rel), row["direct_rel_rmse"] = median(direct_rel),
        row["indirect_mean_ratio"] = median(indirect_ratio);
      rows.push_back(row);
    }
    if (!use_gpu && ladder.size() > 0)
      std::printf("  (the CPU path traces shadow rays: a level's map size changes nothing there)\n");
    out[use_gpu ? "gpu" : "cpu"] = {{"device", levels.engine(0).where()}, {"levels", rows}};
  }
  if (!o.json.empty())
    atomic_write(o.json, [&](const std::filesystem::path& tmp) { std::ofstream(tmp) << out.dump(2) << "\n"; });
  return 0;
}

namespace {
// The bench's command line: what BenchOptions holds, and what it is run on.
struct BenchCommandArgs {
  BenchOptions options;
  std::string scene, transfer, device = "both";
  int coeffs = 0, coeffs_m = 0, width = 0, height = 0;
  std::vector<std::string> levels;  // --level, as given
};
}  // namespace

Command add_bench_command(CLI::App& app, const GlobalOptions&) {
  auto* bch = app.add_subcommand("bench", "Frame timings with moving lights, per stage, GPU and CPU, vs the bandwidth bound");
  auto a = std::make_shared<BenchCommandArgs>();
  BenchOptions& bo = a->options;
  bch->add_option("scene", a->scene, "Scene file")->required();
  bch->add_option("--transfer", a->transfer, "Transfer file")->required();
  bch->add_option("--frames", bo.frames, "GPU frames to time")->check(CLI::Range(1, 100000))->capture_default_str();
  bch->add_option("--cpu-frames", bo.cpu_frames, "CPU frames to time")->check(CLI::Range(1, 100000))->capture_default_str();
  bch->add_option("--lights", bo.lights, "Lights (the scene's, then added point lights)")->check(CLI::Range(1, 64))->capture_default_str();
  bch->add_option("--moving", bo.moving, "Of the lights, how many move every frame (default: all); the others stay put, "
                  "so the GPU path keeps their shadows and direct light cached (an artist dragging one light)")
      ->check(CLI::Range(1, 64));
  bch->add_option("--device", a->device, "gpu, cpu or both")->capture_default_str();
  bch->add_option("--coeffs", a->coeffs, "Use at most K coefficients per F row")->check(CLI::Range(1, 1 << 24));
  bch->add_option("--coeffs-m", a->coeffs_m, "Use at most K coefficients per M row")->check(CLI::Range(1, 1 << 24));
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
  bch->add_option("--f-values", bo.f_values,
                  "GPU path, F in tiles (CPU devices): the tiles' values as half (the rows' own) or snorm8 (8 bits, "
                  "a scale per row); the frame's error against the CPU path says what snorm8 costs")
      ->check(CLI::IsMember({"half", "snorm8"}))
      ->capture_default_str();
  bch->add_option("--map-lookups", bo.map_lookups,
                  "GPU shadow maps at the sample rate: surface or sample (as for render)")
      ->check(CLI::IsMember({"surface", "sample"}))
      ->capture_default_str();
  auto* interactive = bch->add_flag("--interactive", bo.interactive,
                                    "Time the interactive session's quality levels instead (relight view's dragging "
                                    "levels): each level's frame with --moving lights (default 1) dragged, and its "
                                    "error against the full-quality frame");
  bch->add_option("--level", a->levels,
                  "With --interactive, a level to measure (repeatable; default: f=128,m=128 / "
                  "f=64,m=64,rate=pixel,maps=256 / the same,grid=2 / f=32,m=32,rate=pixel,maps=256 / the same,grid=2 / "
                  "f=16,m=16,rate=pixel,maps=128): keys f=K and m=K (coefficients kept per F and M row), "
                  "rate=pixel|sample, maps=N, grid=G (indirect on GxG-pixel cells, upsampled)")
      ->needs(interactive);
  bch->add_option("--level-images", bo.level_images,
                  "With --interactive, write each level's last frame and the full-quality frame of its rig as EXRs "
                  "(levelN-gpu.exr, levelN-gpu-full.exr, ...) into this folder")
      ->needs(interactive)
      ->check(CLI::ExistingDirectory);
  add_film_size(bch, a->width, a->height, "the transfer's film");
  return {bch, [a, bch] {
    BenchOptions& o = a->options;
    for (const std::string& spec : a->levels) o.levels.push_back(parse_quality_level(spec, "--level"));
    if (a->device != "gpu" && a->device != "cpu" && a->device != "both")
      fail("", "--device", "'" + a->device + "' is not one of gpu, cpu, both");
    o.gpu = a->device != "cpu";
    o.cpu = a->device != "gpu";
    if (!o.gpu)
      refuse_given(bch, {"--gpu-shadows", "--gpu-loads", "--shadow-map-size", "--map-lookups", "--frames"},
                   "is for the GPU path; --device cpu times the CPU path alone");
    if (!o.cpu) refuse_given(bch, {"--cpu-frames"}, "is for the CPU path; --device gpu times the GPU path alone");
    for (const std::string* input : {&a->scene, &a->transfer})
      if (!o.json.empty() && same_file(o.json, *input))
        fail(o.json, "--json", "is an input of the bench: the figures would replace it");
    Scene scene = load_scene(a->scene, relight_film(a->transfer, a->width, a->height));
    Transfer t = load_checked_transfer(a->transfer, scene, a->coeffs, a->coeffs_m);
    warn_if_environment(scene, &t);
    return o.interactive ? run_interactive_bench(scene, t, o) : run_bench(scene, t, o);
  }};
}

}  // namespace relight
