#include "reference/bidir.h"

#include <algorithm>
#include <cmath>

#include "scene/direct.h"

namespace relight {

float mis_weight_from_ratio(double other_over_this) {
  if (!(other_over_this < INFINITY)) return std::isnan(other_over_this) ? 0.5f : 0.0f;
  return static_cast<float>(1.0 / (1.0 + other_over_this * other_over_this));
}

PathTracer::LightTracer::LightTracer(const RayTracer& rt_, int max_bounces)
    : rt(rt_), max_vertices(max_bounces + 1) {
  const Scene& scene = rt.scene();
  centre = (scene.bounds_min + scene.bounds_max) * 0.5f;
  // A little larger than the bounds' sphere, so that every surface point is strictly inside.
  radius = 0.5f * length(scene.bounds_max - scene.bounds_min) * 1.001f + 4 * scene.ray_epsilon();
  cam = scene.camera;
  width = scene.film.width, height = scene.film.height;
  tan_half = std::tan(cam.yfov * 0.5f);
  aspect = static_cast<float>(width) / static_cast<float>(height);
  film_area = 4.0 * double(tan_half) * tan_half * aspect;

  emitter_of_light.assign(scene.lights.size(), -1);
  for (const Light& l : scene.lights) shaded.push_back(shaded_light(l));
  double total = 0;
  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    if (!l.enabled || !l.shadows) continue;
    Emitter e;
    e.light = i;
    e.shaded = shaded[i];
    // Emitted power (luminance), the weight a light is picked by.
    const double lum = luminance(e.shaded.scaled);
    double power = 0;
    switch (l.type) {
      case Light::Type::Point:
        power = 4 * kPi * lum;
        break;
      case Light::Type::Spot: {
        const double solid = 2 * kPi * (1.0 - e.shaded.cos_outer);
        if (solid > 0) e.cone_pdf = static_cast<float>(1.0 / solid);
        power = solid * lum;  // (the cone without its falloff: an upper bound)
        break;
      }
      case Light::Type::Rect: {
        const Vec3 n = cross(l.rect_u, l.rect_v);
        e.area = length(n);
        if (!(e.area > 0)) continue;
        e.plane_normal = n / e.area;
        e.uu = dot(l.rect_u, l.rect_u), e.uv = dot(l.rect_u, l.rect_v), e.vv = dot(l.rect_v, l.rect_v);
        const float det = e.uu * e.vv - e.uv * e.uv;
        if (!(det > 0)) continue;
        e.inv_det = 1 / det;
        power = kPi * e.area * lum;
        break;
      }
      case Light::Type::Directional:
        power = kPi * double(radius) * radius * lum;
        break;
    }
    if (!(power > 0) || !std::isfinite(power)) continue;
    e.prob = power;
    total += power;
    emitter_of_light[i] = static_cast<int>(emitters.size());
    emitters.push_back(e);
  }
  double cdf = 0;
  for (Emitter& e : emitters) {
    e.prob /= total;
    cdf += e.prob;
    e.cdf = cdf;
  }
  if (!emitters.empty()) emitters.back().cdf = 1.0;
}

double PathTracer::LightTracer::emission_ratio(size_t light, const Vec3& wi, float distance,
                                               const Vec3& ng) const {
  const int k = emitter_of_light[light];
  if (k < 0) return 0;
  const Emitter& e = emitters[k];
  const double cos_x = std::fabs(dot(ng, wi));
  switch (e.shaded.type) {
    case LIGHT_POINT:
      return e.prob * (1.0 / (4 * kPi)) * cos_x / (double(distance) * distance);
    case LIGHT_SPOT:
      if (dot(e.shaded.direction, -wi) < e.shaded.cos_outer) return 0;
      return e.prob * e.cone_pdf * cos_x / (double(distance) * distance);
    case LIGHT_RECT: {
      const double cos_l = -dot(wi, e.shaded.direction);
      if (!(cos_l > 0)) return 0;
      return e.prob * (cos_l * kInvPi) * cos_x / (double(distance) * distance);
    }
    default:  // directional: a uniform disk over the bounding sphere
      return e.prob * cos_x / (kPi * double(radius) * radius);
  }
}

bool PathTracer::LightTracer::hit_rect(const Emitter& e, const Ray& ray, float tmax, float& t, float& cos_l) const {
  const ShadedLight& l = e.shaded;
  cos_l = -dot(ray.dir, l.direction);
  if (!(cos_l > 0)) return false;  // (its back, or edge-on)
  const float dn = dot(ray.dir, e.plane_normal);
  if (dn == 0) return false;
  t = dot(l.position - ray.org, e.plane_normal) / dn;
  if (!(t > ray.tmin && t < tmax)) return false;
  const Vec3 d = ray.org + ray.dir * t - l.position;
  const float du = dot(d, l.rect_u), dv = dot(d, l.rect_v);
  const float a = (e.vv * du - e.uv * dv) * e.inv_det, b = (e.uu * dv - e.uv * du) * e.inv_det;
  return std::fabs(a) <= 0.5f && std::fabs(b) <= 0.5f;
}

bool PathTracer::LightTracer::film_position(const Vec3& dir, float& fx, float& fy) const {
  const float c = dot(dir, cam.forward);
  if (!(c > 0)) return false;
  const float sx = dot(dir, cam.right) / c, sy = dot(dir, cam.up) / c;
  fx = (sx / (tan_half * aspect) + 1) * 0.5f * width;
  fy = (1 - sy / tan_half) * 0.5f * height;
  return fx >= 0 && fx < width && fy >= 0 && fy < height;
}

double PathTracer::LightTracer::camera_density(const Vec3& dir, float distance, const Vec3& ng) const {
  const double c = dot(dir, cam.forward);
  if (!(c > 0)) return 0;
  // Per solid angle 1 / (A_film cos^3) (the film plane at distance 1), to area at the point.
  return std::fabs(dot(ng, dir)) / (film_area * c * c * c * double(distance) * distance);
}

void PathTracer::LightTracer::trace(Rng& rng, float scale, float* film, uint64_t& rays) const {
  // The light, by power.
  const double pick = rng.uniform();
  size_t k = 0;
  while (k + 1 < emitters.size() && !(pick < emitters[k].cdf)) ++k;
  const Emitter& e = emitters[k];
  const ShadedLight& l = e.shaded;
  const float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  // The emission: its origin, direction and weight (emitted radiance or intensity over the
  // density of picking the light, the point and the direction).
  Vec3 org, dir, alpha;
  const float inv_prob = static_cast<float>(1.0 / e.prob);
  switch (l.type) {
    case LIGHT_POINT: {
      const float z = 1 - 2 * u0, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u1;
      org = l.position;
      dir = Vec3(r * std::cos(phi), r * std::sin(phi), z);
      alpha = l.scaled * (4 * kPi * inv_prob);
      break;
    }
    case LIGHT_SPOT: {
      const float z = 1 - u0 * (1 - l.cos_outer), r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u1;
      org = l.position;
      dir = normalize(Frame(l.direction).to_world(Vec3(r * std::cos(phi), r * std::sin(phi), z)));
      const float att = spot_falloff(l, dir);
      if (!(att > 0)) return;
      alpha = l.scaled * (att * inv_prob / e.cone_pdf);
      break;
    }
    case LIGHT_RECT: {
      org = l.position + l.rect_u * (u0 - 0.5f) + l.rect_v * (u1 - 0.5f);
      const float r = std::sqrt(u2), phi = 2 * kPi * u3;
      dir = normalize(Frame(l.direction).to_world(Vec3(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u2)))));
      if (!(dot(dir, l.direction) > 0)) return;
      alpha = l.scaled * (kPi * e.area * inv_prob);
      break;
    }
    default: {  // directional
      const Frame f(l.direction);
      const float r = radius * std::sqrt(u0), phi = 2 * kPi * u1;
      org = centre + f.t * (r * std::cos(phi)) + f.b * (r * std::sin(phi)) - l.direction * (2 * radius);
      dir = l.direction;
      alpha = l.scaled * (kPi * radius * radius * inv_prob);
      break;
    }
  }
  // A rect light's paths are also made by camera paths whose BRDF-sampled ray meets the light
  // (pathtracer.cpp): that strategy's density of the light point over NEE's, from x1.
  const bool rect = l.type == LIGHT_RECT && max_vertices > 1;
  const float cos_emit = rect ? dot(dir, l.direction) : 0;
  double brdf_ratio = 0;  // that ratio for the path beyond x1 (set at x1, once it goes on)
  const float tmin = rt.scene().ray_epsilon() + max_abs(org) * 1e-5f;
  Ray ray{org, dir, tmin};
  Vec3 prev = org;
  Vec3 beta(1);  // the BRDF factors alone, for Russian roulette
  // R' = p_camera / p_light (bidir.h), kept as: ratio = prod of the camera densities of the
  // vertices before the last two over the light densities of all so far; the last two camera
  // densities need the next vertex (or the camera).
  double ratio = 0;
  float pdf_fwd = 0, pdf_rev = 0, cos_out = 0;  // at the previous vertex
  double g_before = 0;  // |ng . w| / d^2 at the vertex before the previous, towards the previous
  double dist01 = 0;    // squared, from the light to x1
  for (int n = 1; n <= max_vertices; ++n) {
    const Hit hit = rt.intersect(ray);
    ++rays;
    if (!hit.valid()) return;
    const SurfacePoint sp = rt.surface(hit, ray.dir);
    const Vec3 wo = -ray.dir;  // towards the light side
    const float cos_in_g = dot(sp.ng, wo), cos_in_s = dot(sp.ns, wo);
    if (!(cos_in_g > 0) || !(cos_in_s > 0)) return;  // the BRDF is 0 for every way on
    const Vec3 d = sp.p - prev;
    const double dist2 = double(length2(d));
    if (!(dist2 > 0)) return;
    double g_last = 0;  // |ng . w| / d^2 at the previous vertex, towards this one
    if (n == 1) {
      dist01 = dist2;
      ratio = 1.0 / emission_ratio(e.light, wo, std::sqrt(static_cast<float>(dist2)), sp.ng);
    } else {
      g_last = cos_out / dist2;
      ratio *= (n >= 3 ? pdf_rev * g_before : 1.0) / (pdf_fwd * cos_in_g / dist2);
    }
    // Shading normals: the camera paths' integrand takes the cosine towards the light side at
    // the shading normal, the densities at the geometric one.
    alpha *= cos_in_s / cos_in_g;
    const Brdf brdf = make_brdf(rt.scene(), sp.material, sp.uv);

    // The connection to the camera, from the second vertex on: light after one reflection is
    // the camera paths' alone (bidir.h).
    Vec3 to_cam = cam.position - sp.p;
    const float dc = length(to_cam);
    float fx, fy;
    if (n >= 2 && dc > 0) {
      to_cam = to_cam / dc;
      if (dot(sp.ng, to_cam) > 0 && film_position(-to_cam, fx, fy)) {
        const Vec3 f = brdf_eval(brdf, sp.ns, to_cam, wo);
        if (max_component(f) > 0) {
          const double pc_this = camera_density(-to_cam, dc, sp.ng);
          const double r = ratio * brdf_pdf(brdf, sp.ns, to_cam, wo) * g_last * pc_this;
          // (a camera path whose vertex x1 is its last samples no BRDF there)
          const double rb = n < max_vertices ? brdf_ratio : 0.0;
          const float w = mis_weight_from_ratio(r * std::sqrt(1 + rb * rb));
          if (w > 0) {
            ++rays;
            if (!rt.occluded(Ray{rt.offset(sp, to_cam), to_cam, 0, dc * (1 - 1e-4f)})) {
              const Vec3 v = alpha * f * static_cast<float>(pc_this * w * scale);
              if (is_finite(v)) {
                const int px = std::min(width - 1, static_cast<int>(fx)), py = std::min(height - 1, static_cast<int>(fy));
                float* dst = film + (static_cast<size_t>(py) * width + px) * 3;
                dst[0] += v.x, dst[1] += v.y, dst[2] += v.z;
              }
            }
          }
        }
      }
    }
    if (n == max_vertices) return;

    // On by BRDF sampling (wo towards the light side).
    const float b0 = rng.uniform(), b1 = rng.uniform(), b2 = rng.uniform();
    const BrdfSample bs = brdf_sample(brdf, sp.ns, wo, b0, b1, b2);
    if (!bs.valid) return;
    const float cos_g = dot(sp.ng, bs.wi), cos_s = dot(sp.ns, bs.wi);
    if (!(cos_g > 0) || !(cos_s > 0)) return;
    pdf_fwd = bs.pdf;
    pdf_rev = brdf_pdf(brdf, sp.ns, bs.wi, wo);
    if (rect && n == 1) brdf_ratio = pdf_rev * cos_emit * e.area / dist01;
    cos_out = cos_g;
    g_before = g_last;
    alpha *= bs.weight * (cos_g / cos_s);
    beta *= bs.weight;
    if (n >= 2) {
      const float q = std::min(0.95f, max_component(beta));
      if (!(rng.uniform() < q)) return;
      beta /= q;
      alpha /= q;
    }
    prev = sp.p;
    ray = Ray{rt.offset(sp, bs.wi), bs.wi};
  }
}

}  // namespace relight
