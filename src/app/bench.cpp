// relight bench: per-frame cost of relighting with lights moving every frame, per stage, on
// the GPU and the CPU path, and the F multiply against the device's streaming bandwidth.
#include "app/bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>

#include "gpu/relighter_gpu.h"
#include "scene/raytracer.h"
#include "transfer/relight_cpu.h"

namespace relight {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// `count` lights: the scene's, then point lights added around the scene centre; frame f moves
// every one of them on a small circle.
std::vector<Light> moving_lights(const Scene& scene, int count, int frame) {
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
    float a = 0.35f * frame + 1.3f * i;
    base[i].position += Vec3(std::cos(a), 0, std::sin(a)) * (scene.extent() * 0.02f);
    base[i].enabled = true;
  }
  return base;
}
}  // namespace

int run_bench(const Scene& scene, Transfer& t, const BenchOptions& o) {
  std::printf("relight bench: %s, %dx%d, %d view samples/pixel, %zu gather samples, %zu F rows (%zu coefficients), "
              "%d lights moving every frame, %d frames\n",
              scene.source.c_str(), t.view.width, t.view.height, t.view.spp, t.gather.samples.size(),
              t.F.rows(), t.F.coefficients(), o.lights, o.frames);
  if (o.gpu) {
    gpu::Context ctx;
    gpu::GpuRelighter relighter(ctx, scene, t);
    std::map<std::string, std::vector<double>> stages;
    std::vector<double> frames;
    relighter.render(moving_lights(scene, o.lights, -1), {});  // warm-up
    for (int f = 0; f < o.frames; ++f) {
      std::vector<std::pair<std::string, double>> timings;
      auto t0 = std::chrono::steady_clock::now();
      relighter.render(moving_lights(scene, o.lights, f), {}, &timings);
      frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      for (const auto& [name, ms] : timings) stages[name].push_back(ms);
    }
    const double bw = gpu::measure_copy_bandwidth(ctx, size_t(256) << 20, 5);
    const double frame_ms = median(frames);
    std::printf("gpu (%s): frame %.2f ms median end to end (upload, all passes, read-back) = %.1f fps\n",
                ctx.name().c_str(), frame_ms, 1000 / frame_ms);
    for (const auto& [name, v] : stages) std::printf("  %-30s %9.3f ms (median)\n", name.c_str(), median(v));
    const double f_bytes = static_cast<double>(relighter.transfer().f_stream_bytes());
    const double f_ms = median(stages["F multiply"]);
    const double bound_ms = bw > 0 ? f_bytes / bw * 1e3 : 0;
    std::printf("  streaming bandwidth (device buffer copy, median of 5): %.2f GB/s\n", bw * 1e-9);
    std::printf("  F multiply streams %.1f MB: bound %.3f ms, measured %.3f ms = %.2fx the bound\n",
                f_bytes * 1e-6, bound_ms, f_ms, bound_ms > 0 ? f_ms / bound_ms : 0.0);
  }
  if (o.cpu) {
    RayTracer rt(scene);
    CpuRelighter cpu(rt, t);
    std::vector<double> frames, dv, dg, m, fm;
    for (int f = 0; f < o.cpu_frames; ++f) {
      RelightStats st;
      auto t0 = std::chrono::steady_clock::now();
      cpu.render(moving_lights(scene, o.lights, f), {}, &st);
      frames.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      dv.push_back(st.seconds_direct_view * 1e3), dg.push_back(st.seconds_direct_gather * 1e3);
      m.push_back(st.seconds_m * 1e3), fm.push_back(st.seconds_f * 1e3);
    }
    std::printf("cpu (Embree + TBB): frame %.2f ms median = %.1f fps; direct view %.2f, direct gather %.2f, "
                "M %.2f, F + composite %.2f ms\n",
                median(frames), 1000 / median(frames), median(dv), median(dg), median(m), median(fm));
  }
  return 0;
}

}  // namespace relight
