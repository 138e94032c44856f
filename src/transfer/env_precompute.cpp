#include "transfer/env_precompute.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>

#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "scene/camera.h"
#include "scene/shading.h"
#include "sh/sh.h"

namespace relight {

EnvTransfer precompute_env(const RayTracer& rt, const ViewSamples& view, const EnvSettings& es, int bounces,
                           uint32_t seed, uint32_t pixel_begin, uint32_t pixel_end, bool progress, uint64_t* rays_out) {
  if (es.order < 1 || es.order > 16) fail("", "--env-order", std::to_string(es.order) + " is not an SH order in 1-16");
  if (es.paths < 1) fail("", "--env-paths", std::to_string(es.paths) + " is not a path count >= 1");
  const Scene& scene = rt.scene();
  const size_t pixels = size_t(view.width) * view.height;
  EnvTransfer e;
  e.order = es.order;
  e.paths = es.paths;
  e.bounces = es.bounces >= 0 ? es.bounces : bounces;
  e.pixel_begin = std::min<uint32_t>(pixel_begin, static_cast<uint32_t>(pixels));
  e.pixel_end = std::clamp<uint32_t>(pixel_end, e.pixel_begin, static_cast<uint32_t>(pixels));
  const int n2 = es.order * es.order;
  const size_t stride = e.stride();
  e.coeffs.assign(e.rows() * stride, 0.0f);
  const int spp = view.spp;
  const uint32_t n_s = static_cast<uint32_t>(std::max(1, es.paths / spp));
  std::atomic<uint64_t> rays{0};
  Progress bar("precompute environment", e.rows(), progress && e.rows() > 0);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(e.pixel_begin, e.pixel_end, 64), [&](const auto& range) {
    std::vector<double> acc(stride), basis(n2);
    Eigen::Vector3d d;
    uint64_t local_rays = 0;
    // Adds weight * Y(dir) to the pixel's coefficients, channel by channel.
    auto add = [&](const Vec3& dir, const Vec3& weight) {
      d = Eigen::Vector3d(dir.x, dir.y, dir.z).normalized();
      sh::evaluate_basis(es.order, d, basis.data());
      for (int k = 0; k < n2; ++k)
        for (int c = 0; c < 3; ++c) acc[size_t(k) * 3 + c] += basis[k] * weight[c];
    };
    for (uint32_t px = range.begin(); px != range.end(); ++px) {
      std::fill(acc.begin(), acc.end(), 0.0);
      const float per_sample = 1.0f / spp;
      for (int s = 0; s < spp; ++s) {
        const uint32_t vi = px * spp + s;
        const ViewSample& v = view.samples[vi];
        if (v.background()) {  // the environment seen directly, through this sub-sample
          const Ray cam = camera_ray(scene.camera, scene.film, view.film[vi].x, view.film[vi].y);
          add(cam.dir, Vec3(per_sample));
          continue;
        }
        Rng rng(mix64(uint64_t(seed) * 0x9e3779b97f4a7c15ULL + 4), vi);
        const Vec2 offset{rng.uniform(), rng.uniform()};
        const Vec3 weight0 = Vec3(per_sample / n_s);
        for (uint32_t i = 0; i < n_s; ++i) {
          Vec3 beta = weight0, p = v.p, ng = v.ng, ns = v.ns, wo = v.wo;
          Brdf brdf = v.surface_brdf();
          for (int depth = 0; depth <= e.bounces; ++depth) {
            float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
            if (depth == 0) {  // the first reflection stratified over the pixel's paths
              const Vec2 uv = halton_point(i, 2, 3, offset);
              u1 = uv.x, u2 = uv.y;
            }
            const BrdfSample bs = brdf_sample(brdf, ns, wo, u0, u1, u2);
            if (!bs.valid || dot(ng, bs.wi) <= 0) break;
            beta *= bs.weight;
            ++local_rays;
            const Hit hit = rt.intersect(Ray{rt.offset(p, ng, bs.wi), bs.wi});
            if (!hit.valid()) {
              add(bs.wi, beta);
              break;
            }
            if (depth == e.bounces) break;
            const SurfacePoint y = rt.surface(hit, bs.wi);
            if (depth >= 1) {  // Russian roulette on the throughput (relative to the path's start)
              const float q = std::min(0.95f, max_component(beta) / weight0.x);
              if (!(rng.uniform() < q)) break;
              beta /= q;
            }
            brdf = make_brdf(scene, y.material, y.uv);
            p = y.p, ng = y.ng, ns = y.ns, wo = -bs.wi;
          }
        }
      }
      float* out = &e.coeffs[size_t(px - e.pixel_begin) * stride];
      for (size_t k = 0; k < stride; ++k) out[k] = static_cast<float>(acc[k]);
      bar.advance();
    }
    rays += local_rays;
  });
  bar.finish();
  if (rays_out) *rays_out += rays.load();
  return e;
}

}  // namespace relight
