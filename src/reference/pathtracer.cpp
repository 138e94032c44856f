#include "reference/pathtracer.h"

#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <tbb/parallel_invoke.h>

#include "core/error.h"
#include "core/progress.h"
#include "reference/bidir.h"
#include "scene/albedo.h"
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

const char* strategy_name(ReferenceStrategy strategy) {
  return strategy == ReferenceStrategy::Bidirectional ? "bidir" : "pt";
}

ReferenceStrategy parse_strategy(const std::string& name, const std::string& what) {
  if (name == "pt") return ReferenceStrategy::PathTracing;
  if (name == "bidir") return ReferenceStrategy::Bidirectional;
  throw Error(what + ": '" + name + "' is not one of pt, bidir");
}

PathTracer::PathTracer(const RayTracer& rt, const ReferenceOptions& options)
    : rt_(rt), opt_(options) {
  const Scene& scene = rt_.scene();
  if (scene.environment && opt_.environment_nee) {
    env_.emplace(*scene.environment);
    if (!env_->valid()) env_.reset();
  }
  if (opt_.strategy == ReferenceStrategy::Bidirectional) {
    lt_ = std::make_unique<LightTracer>(rt_, opt_.max_bounces);
    if (lt_->empty()) lt_.reset();  // (no light that light paths start from: the pt estimate)
  }
}

PathTracer::~PathTracer() = default;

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

Vec3 PathTracer::environment_nee_standin(const SurfacePoint& sp, const Brdf& brdf, float u0, float u1,
                                         bool brdf_too, uint64_t& rays) const {
  const EnvSample es = env_->sample(u0, u1);
  if (!es.valid) return Vec3(0);
  const float cos_i = dot(sp.ns, es.wi);
  if (cos_i <= 0 || dot(sp.ng, es.wi) <= 0) return Vec3(0);
  const Vec3 f = directional_albedo(brdf, cos_i) * kInvPi;
  if (!(max_component(f * es.radiance) > 0)) return Vec3(0);
  ++rays;
  if (rt_.occluded(Ray{rt_.offset(sp, es.wi), es.wi})) return Vec3(0);
  const float w = brdf_too ? power_heuristic(es.pdf, cos_i * kInvPi) : 1.0f;
  return f * es.radiance * (cos_i * w / es.pdf);
}

BrdfSample PathTracer::standin_sample(const Brdf& brdf, const Vec3& n, float u1, float u2) {
  // Cosine-weighted: f cos / pdf = E(n.wi).
  const float r = std::sqrt(u1), phi = 2 * kPi * u2;
  BrdfSample bs;
  bs.wi = Frame(n).to_world(Vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u1))));
  const float cos_i = dot(n, bs.wi);
  if (!(cos_i > 0)) return bs;
  bs.weight = directional_albedo(brdf, cos_i);
  bs.pdf = cos_i * kInvPi;
  bs.valid = max_component(bs.weight) > 0;
  return bs;
}

RadianceSample PathTracer::radiance(const Ray& camera, Rng& rng, int sample, Vec2 bounce_offset,
                                    Vec2 light_offset) const {
  return camera_path(camera, rng, sample, bounce_offset, light_offset, nullptr);
}

RadianceSample PathTracer::camera_path(const Ray& camera, Rng& rng, int sample, Vec2 bounce_offset,
                                       Vec2 light_offset, const LightTracer* lt) const {
  const Scene& scene = rt_.scene();
  RadianceSample out;
  Vec3 beta(1);
  float ray_pdf = 0;  // the solid-angle pdf `ray` was sampled with (after the first vertex)
  Ray ray = camera;
  uint64_t rays = 0;
  // With light tracing (bidir.h): R = p_light / p_camera of the path to the current vertex c_m,
  // kept as the light densities of the vertices before the last two over the camera densities
  // of all so far; the last two light densities need the light sample.
  double ratio = 0;
  float pdf_rev = 0, cos_out = 0;  // at the previous vertex: the reverse BRDF density, |ng . wi|
  double g_before = 0;             // |ng . w| / d^2 at the vertex before it, towards it
  Vec3 prev = camera.org;
  // ReferenceOptions::standins: whether the current vertex is a stand-in, and how many chain
  // reflections led to it.
  bool standin = false;
  int chain = 0;
  Hit hit = rt_.intersect(ray);
  ++rays;
  for (int depth = 0;; ++depth) {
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
    // A stand-in reflects E(mu_i) E(mu_o) / (pi E-bar): its share towards wo (standin_spread)
    // weighs everything that leaves it, as the precompute's deposits do.
    if (standin) beta *= standin_spread(brdf, dot(sp.ns, wo));
    if (depth == 0) {
      out.hit = true;
      out.albedo = base_color(scene, sp.material, sp.uv);
      out.normal = sp.ns;
      out.depth = dot(sp.p - camera.org, scene.camera.forward);
    }
    double g_last = 0;  // |ng . w| / d^2 at the previous vertex, towards this one
    if (lt) {
      const double dist2 = double(length2(sp.p - prev));
      const double cos_in = dot(sp.ng, wo);
      if (depth == 0) {
        ratio = 1.0 / lt->camera_density(ray.dir, static_cast<float>(std::sqrt(dist2)), sp.ng);
      } else {
        g_last = cos_out / dist2;
        ratio *= (depth >= 2 ? pdf_rev * g_before : 1.0) / (ray_pdf * cos_in / dist2);
      }
      prev = sp.p;
    }
    const bool last = depth >= opt_.max_bounces;
    // Light paths make the paths whose NEE is at this vertex from the second vertex on (they do
    // not connect their first vertex to the camera: bidir.h).
    const bool lt_here = lt && depth > 0;
    // Next-event estimation: every enabled light, one sample each.
    Vec3& acc = depth == 0 ? out.direct : out.indirect;
    for (size_t li = 0; li < scene.lights.size(); ++li) {
      const Light& light = scene.lights[li];
      if (!light.enabled) continue;
      float u0 = rng.uniform(), u1 = rng.uniform();
      if (depth == 0 && sample >= 0) {
        Vec2 u = halton_point(static_cast<uint32_t>(sample), 5, 7, light_offset);
        u0 = u.x, u1 = u.y;
      }
      if (!lt) {
        acc += beta * (standin ? standin_from_light(rt_, light, sp.p, sp.ng, sp.ns, brdf, u0, u1, rays)
                               : direct_from_light(rt_, light, sp.p, sp.ng, sp.ns, wo, brdf, u0, u1, rays));
        continue;
      }
      // direct_from_light, weighted against the light paths that end in the same path and, for
      // a rect light, against the BRDF-sampled ray that meets it (below).
      Vec3 wi, f_li;
      float distance, cos_i;
      if (!unshadowed_light(lt->shaded[li], sp.p, sp.ng, sp.ns, wo, brdf, u0, u1, wi, distance, f_li, cos_i) ||
          light_blocked(rt_, light, sp.p, sp.ng, wi, distance, rays))
        continue;
      const double r = lt_here ? ratio * (depth >= 1 ? brdf_pdf(brdf, sp.ns, wi, wo) * g_last : 1.0) *
                                     lt->emission_ratio(li, wi, distance, sp.ng)
                               : 0.0;
      double rb = 0;  // BRDF sampling's density of the light point over NEE's
      const int k = lt->emitter_of_light[li];
      if (!last && k >= 0 && light.type == Light::Type::Rect)
        rb = brdf_pdf(brdf, sp.ns, wo, wi) * (-dot(wi, light.direction)) * lt->emitters[k].area /
             (double(distance) * distance);
      acc += beta * (f_li * cos_i) * mis_weight_from_ratio(std::sqrt(r * r + rb * rb));
    }
    if (env_) {
      float u0 = rng.uniform(), u1 = rng.uniform();
      if (depth == 0 && sample >= 0) {
        Vec2 u = halton_point(static_cast<uint32_t>(sample), 11, 13, light_offset);
        u0 = u.x, u1 = u.y;
      }
      const Vec3 le = beta * (standin ? environment_nee_standin(sp, brdf, u0, u1, !last, rays)
                                      : environment_nee(sp, wo, brdf, u0, u1, !last, rays));
      acc += le;
      out.environment += le;
    }
    if (last) break;
    float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    if (depth == 0 && sample >= 0) {
      Vec2 u = halton_point(static_cast<uint32_t>(sample), 2, 3, bounce_offset);
      u1 = u.x, u2 = u.y;
    }
    BrdfSample bs = standin ? standin_sample(brdf, sp.ns, u1, u2) : brdf_sample(brdf, sp.ns, wo, u0, u1, u2);
    if (!bs.valid || dot(sp.ng, bs.wi) <= 0) break;
    beta *= bs.weight;
    if (opt_.standins && !standin) {
      // The next vertex is a stand-in, unless this one is a chain's near-mirror and the light
      // comes through its specular lobe: the sample's f = f_d + f_s is split between the two
      // by luminance (the same direction and density, so MIS is unchanged).
      standin = true;
      if (chain < kMaxChainDepth && near_specular(brdf, opt_.standin_chain_roughness)) {
        Brdf layer = brdf;
        layer.f0 = Vec3(0), layer.f90 = 0;
        const Vec3 f = brdf_eval(brdf, sp.ns, wo, bs.wi), fd = brdf_eval(layer, sp.ns, wo, bs.wi), fs = f - fd;
        const float p = luminance(f) > 0 ? std::clamp(luminance(fs) / luminance(f), 0.0f, 1.0f) : 0.0f;
        const bool specular = rng.uniform() < p;
        const Vec3 part = specular ? fs : fd;
        const float chance = specular ? p : 1 - p;
        if (!(chance > 0)) break;
        for (int c = 0; c < 3; ++c) beta[c] *= f[c] > 0 ? part[c] / f[c] / chance : 0.0f;
        if (specular) standin = false, ++chain;
      }
    }
    ray_pdf = bs.pdf;
    if (lt) {
      pdf_rev = brdf_pdf(brdf, sp.ns, bs.wi, wo);
      cos_out = dot(sp.ng, bs.wi);
      g_before = g_last;
    }
    if (depth >= 2) {
      // Russian roulette on the path throughput.
      float q = std::min(0.95f, max_component(beta));
      if (!(rng.uniform() < q)) break;
      beta /= q;
    }
    ray = Ray{rt_.offset(sp, bs.wi), bs.wi};
    hit = rt_.intersect(ray);
    ++rays;
    if (!lt) continue;
    // bidir: the rect lights this ray meets before any surface (lights do not block it; it goes
    // on past them), weighted against their NEE (above) and the light paths.
    for (const LightTracer::Emitter& e : lt->emitters) {
      float t, cos_l;
      if (e.shaded.type != LIGHT_RECT ||
          !lt->hit_rect(e, ray, hit.valid() ? hit.t / (1 - 1e-4f) : INFINITY, t, cos_l))
        continue;
      const double rb = bs.pdf * double(cos_l) * e.area / (double(t) * t);
      const double r = lt_here ? ratio * (depth >= 1 ? brdf_pdf(brdf, sp.ns, bs.wi, wo) * g_last : 1.0) *
                                     lt->emission_ratio(e.light, bs.wi, t, sp.ng)
                               : 0.0;
      // (the weight rb^2 / (1 + rb^2 + r^2), from the ratio of the other two to this one)
      const float w = mis_weight_from_ratio(std::sqrt(1 + r * r) / rb);
      acc += beta * e.shaded.scaled * w;
    }
  }
  rays_.fetch_add(rays, std::memory_order_relaxed);
  return out;
}

std::vector<std::string> reference_channels(const Scene& scene) {
  std::vector<std::string> c = render_channels();
  if (scene.environment) c.insert(c.end(), {"env.R", "env.G", "env.B"});
  return c;
}

namespace {

// Light paths are traced in this many fixed chunks (each with its own film, summed in chunk
// order: the image does not depend on the thread scheduling): as many as fit in 64 MiB of
// films, 1 to 16.
int light_chunks(int width, int height) {
  const double film_bytes = double(width) * height * 3 * sizeof(float);
  return static_cast<int>(std::clamp(std::floor(64.0 * (1 << 20) / film_bytes), 1.0, 16.0));
}

constexpr int kChunkSteps = 64;  // progress steps a light chunk reports

}  // namespace

Image PathTracer::render() const {
  const Scene& scene = rt_.scene();
  const int W = scene.film.width, H = scene.film.height;
  Image img(W, H, reference_channels(scene));
  const int nc = img.nc();  // 17, or 20 with env.R/G/B
  constexpr int kTile = 16;
  const int tx = (W + kTile - 1) / kTile, ty = (H + kTile - 1) / kTile;
  const int s0 = opt_.first_sample, s1 = opt_.spp;
  if (s0 < 0 || s0 >= s1) throw Error("reference: samples [" + std::to_string(s0) + ", " + std::to_string(s1) + ") is empty");
  const LightTracer* lt = lt_.get();
  // bidir: one light path per pixel sample, (s1 - s0) W H in all, in fixed chunks.
  const int chunks = lt ? light_chunks(W, H) : 0;
  const uint64_t n_light = lt ? static_cast<uint64_t>(s1 - s0) * W * H : 0;
  std::vector<std::vector<float>> films(chunks);
  for (auto& f : films) f.assign(static_cast<size_t>(W) * H * 3, 0.0f);
  // (progress: a light chunk's steps weigh about as much as the tiles, all of them together)
  Progress progress("reference", static_cast<uint64_t>(tx) * ty * (lt ? 2 : 1), opt_.progress);
  const uint64_t tiles = static_cast<uint64_t>(tx) * ty;
  std::atomic<uint64_t> light_steps_done{0};

  auto camera_paths = [&] {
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
              RadianceSample rs = camera_path(ray, rng, s, bounce, light, lt);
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
  };
  auto light_paths = [&] {
    // Their own random streams: one per light path, seeded apart from the camera paths' and, for
    // a continuation, by its first sample (an independent slice, like the camera paths').
    uint64_t seed = mix64(mix64(opt_.seed) ^ 0x4C49474854ULL);  // "LIGHT"
    if (s0 > 0) seed = mix64(seed ^ (0x9E3779B97F4A7C15ULL * static_cast<uint64_t>(s0)));
    const float scale = 1.0f / static_cast<float>(s1 - s0);
    tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 1), [&](const tbb::blocked_range<int>& r) {
      for (int c = r.begin(); c != r.end(); ++c) {
        const uint64_t i0 = n_light * c / chunks, i1 = n_light * (c + 1) / chunks;
        float* film = films[c].data();
        uint64_t rays = 0;
        int step = 0;
        for (uint64_t i = i0; i < i1; ++i) {
          Rng rng(mix64(seed ^ mix64(i)), i);
          lt->trace(rng, scale, film, rays);
          // Progress: kChunkSteps steps a chunk, `tiles` steps for all the chunks together.
          while (step < kChunkSteps && (i + 1 - i0) * kChunkSteps >= (i1 - i0) * (step + 1)) {
            ++step;
            const uint64_t before = light_steps_done.fetch_add(1), total = uint64_t(chunks) * kChunkSteps;
            const uint64_t n = (before + 1) * tiles / total - before * tiles / total;
            if (n) progress.advance(n);
          }
        }
        rays_.fetch_add(rays, std::memory_order_relaxed);
      }
    });
  };
  if (lt)
    tbb::parallel_invoke(camera_paths, light_paths);
  else
    camera_paths();
  if (lt) {
    // The light paths' films (indirect light), summed in chunk order, added to the camera paths'
    // estimate.
    const int beauty = 0, indirect = img.channel("indirect.R");
    for (size_t p = 0; p < static_cast<size_t>(W) * H; ++p) {
      double ind[3] = {};
      for (int c = 0; c < chunks; ++c)
        for (int k = 0; k < 3; ++k) ind[k] += films[c][p * 3 + k];
      float* px = &img.data[p * nc];
      for (int k = 0; k < 3; ++k) {
        px[indirect + k] = static_cast<float>(px[indirect + k] + ind[k]);
        px[beauty + k] = static_cast<float>(px[beauty + k] + ind[k]);
      }
    }
  }
  progress.finish();
  return img;
}

}  // namespace relight
