#include "reference/pathtracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/progress.h"
#include "scene/camera.h"
#include "scene/shading.h"

namespace relight {

PathTracer::PathTracer(const RayTracer& rt, const ReferenceOptions& options)
    : rt_(rt), opt_(options) {}

RadianceSample PathTracer::radiance(const Ray& camera, Rng& rng) const {
  const Scene& scene = rt_.scene();
  RadianceSample out;
  Vec3 beta(1);
  Ray ray = camera;
  uint64_t rays = 0;
  for (int depth = 0;; ++depth) {
    Hit hit = rt_.intersect(ray);
    ++rays;
    if (!hit.valid()) {
      if (scene.environment) {
        Vec3 le = beta * scene.environment->radiance(ray.dir);
        (depth <= 1 ? out.direct : out.indirect) += le;
      }
      break;
    }
    const SurfacePoint sp = rt_.surface(hit, ray.dir);
    const Vec3 wo = -ray.dir;
    const Brdf brdf = make_brdf(scene, sp.material, sp.uv);
    if (depth == 0) {
      out.hit = true;
      out.albedo = base_color(scene, sp.material, sp.uv);
      out.normal = sp.ns;
      out.depth = dot(sp.p - camera.org, scene.camera.forward);
    }
    // Next-event estimation: every enabled light, one sample each.
    Vec3& acc = depth == 0 ? out.direct : out.indirect;
    for (const Light& light : scene.lights) {
      if (!light.enabled) continue;
      float u0 = rng.uniform(), u1 = rng.uniform();
      LightSample ls = sample_light(light, sp.p, u0, u1);
      if (!ls.valid) continue;
      float cos_i = dot(sp.ns, ls.wi);
      if (cos_i <= 0 || dot(sp.ng, ls.wi) <= 0) continue;
      Vec3 f = brdf_eval(brdf, sp.ns, wo, ls.wi);
      if (max_component(f) <= 0) continue;
      if (light.shadows) {
        Ray shadow{rt_.offset(sp, ls.wi), ls.wi, 0,
                   std::isinf(ls.distance) ? INFINITY : ls.distance * (1 - 1e-4f)};
        ++rays;
        if (rt_.occluded(shadow)) continue;
      }
      acc += beta * f * ls.radiance * cos_i;
    }
    if (depth >= opt_.max_bounces) break;
    float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    BrdfSample bs = brdf_sample(brdf, sp.ns, wo, u0, u1, u2);
    if (!bs.valid || dot(sp.ng, bs.wi) <= 0) break;
    beta *= bs.weight;
    if (depth >= 2) {
      // Russian roulette on the path throughput.
      float q = std::min(0.95f, max_component(beta));
      if (!(rng.uniform() < q)) break;
      beta /= q;
    }
    ray = Ray{rt_.offset(sp, bs.wi), bs.wi};
  }
  rays_.fetch_add(rays, std::memory_order_relaxed);
  return out;
}

Image PathTracer::render() const {
  const Scene& scene = rt_.scene();
  const int W = scene.film.width, H = scene.film.height;
  Image img(W, H, render_channels());
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile;
  Progress progress("reference", static_cast<uint64_t>(tx) * ty, opt_.progress);
  const int spp = opt_.spp;
  tbb::parallel_for(tbb::blocked_range<int>(0, tx * ty, 1), [&](const tbb::blocked_range<int>& r) {
    for (int tile = r.begin(); tile != r.end(); ++tile) {
      const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
      for (int y = y0; y < std::min(H, y0 + kTile); ++y)
        for (int x = x0; x < std::min(W, x0 + kTile); ++x) {
          Rng rng(mix64(opt_.seed), static_cast<uint64_t>(y) * W + x);
          Vec2 offset{rng.uniform(), rng.uniform()};
          double acc[17] = {};
          for (int s = 0; s < spp; ++s) {
            Vec2 j = r2_point(static_cast<uint32_t>(s), offset);
            Ray ray = camera_ray(scene.camera, scene.film, x + j.x, y + j.y);
            RadianceSample rs = radiance(ray, rng);
            Vec3 beauty = rs.direct + rs.indirect;
            const float v[17] = {beauty.x,      beauty.y,      beauty.z,      rs.hit ? 1.0f : 0.0f,
                                 rs.direct.x,   rs.direct.y,   rs.direct.z,   rs.indirect.x,
                                 rs.indirect.y, rs.indirect.z, rs.albedo.x,   rs.albedo.y,
                                 rs.albedo.z,   rs.normal.x,   rs.normal.y,   rs.normal.z,
                                 rs.depth};
            for (int c = 0; c < 17; ++c) acc[c] += v[c];
          }
          for (int c = 0; c < 17; ++c) img.at(x, y, c) = static_cast<float>(acc[c] / spp);
        }
      progress.advance();
    }
  });
  progress.finish();
  return img;
}

}  // namespace relight
