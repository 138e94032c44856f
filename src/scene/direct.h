#pragma once
// Direct light from one light sample at a surface point, shadowed by tracing rays: the one
// definition used by the reference path tracer's next-event estimation and by the CPU relighting
// path (unshadowed_light() of scene/shading_common.h, which the GPU's direct.comp shares).
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

// The shadow ray from p (geometric normal ng) towards a light sample along wi at `distance`
// (infinite for a directional light), stopping just short of it.
// set_shadow_ray writes it member by member into a ray of an array: building the 32-byte ray
// aside and copying it in stalled each store (a store-forwarding stall: two 16-byte loads of
// what was stored as 4- and 8-byte pieces), a quarter of the CPU path's direct-light pass.
inline void set_shadow_ray(Ray& ray, const RayTracer& rt, const Vec3& p, const Vec3& ng, const Vec3& wi,
                           float distance) {
  ray.org = rt.offset(p, ng, wi);
  ray.dir = wi;
  ray.tmin = 0;
  ray.tmax = std::isinf(distance) ? INFINITY : distance * (1 - 1e-4f);
}
inline Ray shadow_ray(const RayTracer& rt, const Vec3& p, const Vec3& ng, const Vec3& wi, float distance) {
  Ray ray;
  set_shadow_ray(ray, rt, p, ng, wi, distance);
  return ray;
}

// Whether `light`'s sample along wi over `distance` is blocked at p (false for a light that casts
// no shadows). `shadow_rays` counts the rays traced.
inline bool light_blocked(const RayTracer& rt, const Light& light, const Vec3& p, const Vec3& ng, const Vec3& wi,
                          float distance, uint64_t& shadow_rays) {
  if (!light.shadows) return false;
  ++shadow_rays;
  return rt.occluded(shadow_ray(rt, p, ng, wi, distance));
}

// Outgoing radiance towards wo from one sample (u0, u1) of `light` at p (ng geometric normal
// and ns shading normal, both on wo's side). `shadow_rays` counts the rays traced.
inline Vec3 direct_from_light(const RayTracer& rt, const Light& light, const Vec3& p,
                              const Vec3& ng, const Vec3& ns, const Vec3& wo, const Brdf& brdf,
                              float u0, float u1, uint64_t& shadow_rays) {
  Vec3 wi, f_li;
  float distance, cos_i;
  if (!unshadowed_light(shaded_light(light), p, ng, ns, wo, brdf, u0, u1, wi, distance, f_li, cos_i) ||
      light_blocked(rt, light, p, ng, wi, distance, shadow_rays))
    return Vec3(0);
  return f_li * cos_i;
}

// The same for a gather sample's Lambertian stand-in of the BRDF (standin_light: f = E(n.wi) / pi)
// at p with shading normal n: the light it reflects, as outgoing radiance in every direction.
inline Vec3 standin_from_light(const RayTracer& rt, const Light& light, const Vec3& p, const Vec3& ng,
                               const Vec3& n, const Brdf& brdf, float u0, float u1, uint64_t& shadow_rays) {
  Vec3 wi, f_li;
  float distance, cos_i;
  if (!standin_light(shaded_light(light), p, ng, n, brdf, u0, u1, wi, distance, f_li, cos_i) ||
      light_blocked(rt, light, p, ng, wi, distance, shadow_rays))
    return Vec3(0);
  return f_li * cos_i;
}

}  // namespace relight
