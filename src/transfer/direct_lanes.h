#pragma once
// The CPU relighting path's direct light of any light (point, spot, directional, rect) at view
// points, eight at a time (AVX2): unshadowed_light() of scene/shading_common.h lane by lane and
// the shadow rays of scene/direct.h's set_shadow_ray, to their bits (a NaN's sign aside, where
// two NaNs meet). The scalar text stays the one definition; this is its transcription into
// eight-wide vectors, held to it bit for bit by transfer_test's DirectLanes tests (and `relight
// bench` compares the two paths' frames), because GCC does not vectorize the scalar text: its
// early returns and std::max's references leave control flow it cannot if-convert. At 640x480
// and 4 view samples a pixel the CPU path shades 1.2 million points x 4 lights = 4.9 million
// light terms a frame, most of its time before this. The gather samples' stand-ins (a few
// thousand points) stay scalar.
#include <cstddef>
#include <cstdint>

#include "gather/view_samples.h"
#include "scene/direct.h"
#include "scene/raytracer.h"
#include "scene/shading.h"

namespace relight {

// A point that direct light is shaded at: a view sample (its BRDF towards wo) or a gather
// sample's stand-in (standin_light). `id` names it for the light jitter.
struct DirectPoint {
  Vec3 p, ng, ns, wo;
  Brdf brdf;
  uint32_t id = 0;
};

// View sample i as a DirectPoint: its id view_point_id(i), its BRDF the sample's brdf().
inline DirectPoint direct_point(const ViewSample& v, uint32_t i) {
  return {v.p, v.ng, v.ns, v.wo, v.brdf(), view_point_id(i)};
}

// The points a batch shades: packed (pts), or view samples read in place, point k being
// direct_point(samples[index[k]], index[k]) (the lanes read them without a copy).
struct DirectPoints {
  const DirectPoint* pts = nullptr;
  const ViewSample* samples = nullptr;
  const uint32_t* index = nullptr;
  DirectPoint operator[](size_t k) const { return pts ? pts[k] : direct_point(samples[index[k]], index[k]); }
};

// Whether this CPU runs the eight-wide kernel (AVX2).
bool direct_lanes_available();

// How light_lanes shades a light: its place in the frame's list (the jitter's), its side x side
// strata (rect lights; 1 for the others), of which pass `pass` of step x step
// (rect_pass_stratum: (side / step)^2 strata; step 1, pass 0: all of them), and its shadows.
struct LightLanes {
  uint32_t light = 0;
  int side = 1, step = 1, pass = 0;
  bool shadows = true;
};

// One term of light l at point q, the scalar text that light_lanes transcribes (and the CPU
// path's direct_batch runs where the lanes do not): stratum `stratum` of how.side^2 for a rect
// light ((0.5, 0.5) for the others), unshadowed_light (standin_light for a gather sample's
// stand-in); term = f_li * cos_i where lit, else 0; where lit and how.shadows, its shadow ray at
// rays[rays_n++] and slot its index, else slot = -1.
inline void light_term(const ShadedLight& l, const LightLanes& how, uint32_t stratum, bool standin, const RayTracer& rt,
                const DirectPoint& q, Vec3& term, int32_t& slot, Ray* rays, size_t& rays_n) {
  // Point, spot and directional lights are deltas: their sample ignores (u0, u1).
  const Vec2 u = l.type == LIGHT_RECT ? light_stratum(q.id, how.light, stratum, static_cast<uint32_t>(how.side))
                                      : Vec2(0.5f, 0.5f);
  Vec3 wi, f_li;
  float dist, cos_i;
  const bool lit = standin ? standin_light(l, q.p, q.ng, q.ns, q.brdf, u.x, u.y, wi, dist, f_li, cos_i)
                           : unshadowed_light(l, q.p, q.ng, q.ns, q.wo, q.brdf, u.x, u.y, wi, dist, f_li, cos_i);
  term = lit ? f_li * cos_i : Vec3(0);
  slot = -1;
  if (lit && how.shadows) {
    slot = static_cast<int32_t>(rays_n);
    set_shadow_ray(rays[rays_n++], rt, q.p, q.ng, wi, dist);
  }
}

// Light l's terms and shadow rays at the n points of `in`, as the CPU path's scalar loop makes
// them (relight_cpu.cpp, direct_batch): with S = (side / step)^2 strata a point, term[k S + s] =
// f_li * cos_i of unshadowed_light(l, p, ng, ns, wo, brdf, u0, u1, ...) where it is lit, else 0,
// with (u0, u1) = light_stratum(id, light, stratum s of the pass, side) for a rect light ((0.5,
// 0.5) for the others, which ignore it); where it is lit and `shadows`, the term's shadow ray
// (set_shadow_ray of scene/direct.h, rt's offset) is written at rays[rays_n++] and slot[k S + s]
// is its index, else slot[k S + s] = -1. (The rays' order is the kernel's: eight points' rays
// stratum by stratum.) False, writing nothing, where the CPU lacks AVX2 or `how` does not fit l.
bool light_lanes(const ShadedLight& l, const LightLanes& how, const RayTracer& rt, const DirectPoints& in, size_t n,
                 Vec3* term, int32_t* slot, Ray* rays, size_t& rays_n);

}  // namespace relight
