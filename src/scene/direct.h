#pragma once
// Direct light from one light sample at a surface point, shadowed: the one definition used by
// the reference path tracer's next-event estimation and by the relighting paths.
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

// Outgoing radiance towards wo from one sample (u0, u1) of `light` at p (ng geometric normal
// and ns shading normal, both on wo's side). `shadow_rays` counts the rays traced.
inline Vec3 direct_from_light(const RayTracer& rt, const Light& light, const Vec3& p,
                              const Vec3& ng, const Vec3& ns, const Vec3& wo, const Brdf& brdf,
                              float u0, float u1, uint64_t& shadow_rays) {
  LightSample ls = sample_light(light, p, u0, u1);
  if (!ls.valid) return Vec3(0);
  float cos_i = dot(ns, ls.wi);
  if (cos_i <= 0 || dot(ng, ls.wi) <= 0) return Vec3(0);
  Vec3 f = brdf_eval(brdf, ns, wo, ls.wi);
  if (max_component(f) <= 0) return Vec3(0);
  if (light.shadows) {
    Ray shadow{rt.offset(p, ng, ls.wi), ls.wi, 0,
               std::isinf(ls.distance) ? INFINITY : ls.distance * (1 - 1e-4f)};
    ++shadow_rays;
    if (rt.occluded(shadow)) return Vec3(0);
  }
  return f * ls.radiance * cos_i;
}

}  // namespace relight
