#include "reference/pathtracer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/progress.h"
#include "scene/camera.h"
#include "scene/direct.h"
#include "scene/shading.h"

namespace relight {

namespace {

// Veach's power heuristic (β = 2): the weight of a sample drawn with density `a` when `b` is the
// other strategy's density for the same direction.
float power_heuristic(float a, float b) {
  const double a2 = double(a) * a, b2 = double(b) * b;
  return a2 + b2 > 0 ? static_cast<float>(a2 / (a2 + b2)) : 0.0f;
}

}  // namespace

PathTracer::PathTracer(const RayTracer& rt, const ReferenceOptions& options)
    : rt_(rt), opt_(options) {
  const Scene& scene = rt_.scene();
  if (scene.environment && opt_.environment_nee) {
    env_.emplace(*scene.environment);
    if (!env_->valid()) env_.reset();
  }
}

Vec3 PathTracer::environment_nee(const SurfacePoint& sp, const Vec3& wo, const Brdf& brdf,
                                 float u0, float u1, bool brdf_too, uint64_t& rays) const {
  const EnvSample es = env_->sample(u0, u1);
  if (!es.valid) return Vec3(0);
  // The directions BRDF sampling continues into (the path ends below the geometric surface).
  const float cos_i = dot(sp.ns, es.wi);
  if (cos_i <= 0 || dot(sp.ng, es.wi) <= 0) return Vec3(0);
  const Vec3 f = brdf_eval(brdf, sp.ns, wo, es.wi);
  if (!(max_component(f * es.radiance) > 0)) return Vec3(0);
  ++rays;
  if (rt_.occluded(Ray{rt_.offset(sp, es.wi), es.wi})) return Vec3(0);
  const float w = brdf_too ? power_heuristic(es.pdf, brdf_pdf(brdf, sp.ns, wo, es.wi)) : 1.0f;
  return f * es.radiance * (cos_i * w / es.pdf);
}

RadianceSample PathTracer::radiance(const Ray& camera, Rng& rng, int sample, Vec2 bounce_offset,
                                    Vec2 light_offset) const {
  const Scene& scene = rt_.scene();
  RadianceSample out;
  Vec3 beta(1);
  float ray_pdf = 0;  // the solid-angle pdf `ray` was sampled with (after the first vertex)
  Ray ray = camera;
  uint64_t rays = 0;
  for (int depth = 0;; ++depth) {
    Hit hit = rt_.intersect(ray);
    ++rays;
    if (!hit.valid()) {
      if (scene.environment) {
        Vec3 le = beta * scene.environment->radiance(ray.dir);
        // A BRDF-sampled ray shares the environment with its vertex's next-event estimation.
        if (depth > 0 && env_) le *= power_heuristic(ray_pdf, env_->pdf(ray.dir));
        (depth <= 1 ? out.direct : out.indirect) += le;
        out.environment += le;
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
      if (depth == 0 && sample >= 0) {
        Vec2 u = halton_point(static_cast<uint32_t>(sample), 5, 7, light_offset);
        u0 = u.x, u1 = u.y;
      }
      acc += beta * direct_from_light(rt_, light, sp.p, sp.ng, sp.ns, wo, brdf, u0, u1, rays);
    }
    const bool last = depth >= opt_.max_bounces;
    if (env_) {
      float u0 = rng.uniform(), u1 = rng.uniform();
      if (depth == 0 && sample >= 0) {
        Vec2 u = halton_point(static_cast<uint32_t>(sample), 11, 13, light_offset);
        u0 = u.x, u1 = u.y;
      }
      const Vec3 le = beta * environment_nee(sp, wo, brdf, u0, u1, !last, rays);
      acc += le;
      out.environment += le;
    }
    if (last) break;
    float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    if (depth == 0 && sample >= 0) {
      Vec2 u = halton_point(static_cast<uint32_t>(sample), 2, 3, bounce_offset);
      u1 = u.x, u2 = u.y;
    }
    BrdfSample bs = brdf_sample(brdf, sp.ns, wo, u0, u1, u2);
    if (!bs.valid || dot(sp.ng, bs.wi) <= 0) break;
    beta *= bs.weight;
    ray_pdf = bs.pdf;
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

std::vector<std::string> reference_channels(const Scene& scene) {
  std::vector<std::string> c = render_channels();
  if (scene.environment) c.insert(c.end(), {"env.R", "env.G", "env.B"});
  return c;
}

Image PathTracer::render() const {
  const Scene& scene = rt_.scene();
  const int W = scene.film.width, H = scene.film.height;
  Image img(W, H, reference_channels(scene));
  const int nc = img.nc();  // 17, or 20 with env.R/G/B
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile;
  Progress progress("reference", static_cast<uint64_t>(tx) * ty, opt_.progress);
  const int s0 = opt_.first_sample, s1 = opt_.spp;
  if (s0 < 0 || s0 >= s1) throw Error("reference: samples [" + std::to_string(s0) + ", " + std::to_string(s1) + ") is empty");
  tbb::parallel_for(tbb::blocked_range<int>(0, tx * ty, 1), [&](const tbb::blocked_range<int>& r) {
    for (int tile = r.begin(); tile != r.end(); ++tile) {
      const int x0 = (tile % tx) * kTile, y0 = (tile / tx) * kTile;
      for (int y = y0; y < std::min(H, y0 + kTile); ++y)
        for (int x = x0; x < std::min(W, x0 + kTile); ++x) {
          Rng rng(mix64(opt_.seed), static_cast<uint64_t>(y) * W + x);
          // The per-pixel rotations of the low-discrepancy sequences are the same for every
          // slice of samples, so a continuation extends the same point sets.
          Vec2 offset{rng.uniform(), rng.uniform()}, bounce{rng.uniform(), rng.uniform()},
              light{rng.uniform(), rng.uniform()};
          if (s0 > 0) rng = Rng(mix64(mix64(opt_.seed) ^ (0x9E3779B97F4A7C15ULL * static_cast<uint64_t>(s0))),
                                static_cast<uint64_t>(y) * W + x);
          double acc[20] = {};
          for (int s = s0; s < s1; ++s) {
            Vec2 j = r2_point(static_cast<uint32_t>(s), offset);
            Ray ray = camera_ray(scene.camera, scene.film, x + j.x, y + j.y);
            RadianceSample rs = radiance(ray, rng, s, bounce, light);
            Vec3 beauty = rs.direct + rs.indirect;
            const float v[20] = {beauty.x,         beauty.y,         beauty.z,      rs.hit ? 1.0f : 0.0f,
                                 rs.direct.x,      rs.direct.y,      rs.direct.z,   rs.indirect.x,
                                 rs.indirect.y,    rs.indirect.z,    rs.albedo.x,   rs.albedo.y,
                                 rs.albedo.z,      rs.normal.x,      rs.normal.y,   rs.normal.z,
                                 rs.depth,         rs.environment.x, rs.environment.y,
                                 rs.environment.z};
            for (int c = 0; c < nc; ++c) acc[c] += v[c];
          }
          for (int c = 0; c < nc; ++c) img.at(x, y, c) = static_cast<float>(acc[c] / (s1 - s0));
        }
      progress.advance();
    }
  });
  progress.finish();
  return img;
}

}  // namespace relight
