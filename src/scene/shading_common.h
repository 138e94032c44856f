// The shading math of both devices, written once in the common subset of C++ and GLSL
// (core/cpu_gpu.h): the BRDF (glTF metallic-roughness: Lambert + GGX/Smith, Schlick Fresnel),
// the incident light of each light type (inverse-square falloff, glTF spot cone, one-sided rect
// area), the relighting paths' light jitter, and one light sample's unshadowed contribution.
// C++: scene/shading.h and scene/direct.h build on it (the reference path tracer, the precompute
// and the CPU relighting path). GLSL: shaders/direct.comp includes it after common.h (GpuLight)
// and may define RL_ANY_SPECULAR (below) first.
#ifndef RELIGHT_SCENE_SHADING_COMMON_H
#define RELIGHT_SCENE_SHADING_COMMON_H

#include "core/cpu_gpu.h"
#include "scene/light_types.h"

// Whether any BRDF shaded can have a specular lobe (a shader may define it from a
// specialization constant, so that the lobe's code is compiled out).
#ifndef RL_ANY_SPECULAR
#define RL_ANY_SPECULAR true
#endif

#ifdef __cplusplus
namespace relight {
#endif

// BRDF terms

// The BRDF at one point, in the form every stage stores (a view sample keeps exactly this).
//   f(wo, wi) = diffuse/pi * (1 - F_d(wo.h)) + F(wo.h) D(h) Vis(wo, wi)
//   F(c)   = f0 + (f90 - f0)(1 - c)^5                    (specular Fresnel, RGB)
//   F_d(c) = spec_d * (0.04 + 0.96 (1 - c)^5)            (dielectric Fresnel taken from diffuse)
//   D      = GGX, alpha = roughness^2; Vis = height-correlated Smith G2 / (4 n.wo n.wi)
// This is glTF's mix of dielectric and metal BRDFs expanded: diffuse = (1-metallic) base,
// f0 = mix(0.04 specular, base, metallic), f90 = mix(specular, 1, metallic),
// spec_d = (1-metallic) * specular.
struct Brdf {
  vec3 diffuse;                // Lambert albedo
  vec3 f0;                     // Fresnel at normal incidence
  float f90 RL_INIT(0.0f);     // Fresnel at grazing incidence
  float spec_d RL_INIT(0.0f);  // dielectric specular weight (removes energy from the diffuse lobe)
  float alpha RL_INIT(1.0f);   // GGX alpha, clamped to >= kMinAlpha (scene/shading.h)
#ifdef __cplusplus
  bool has_specular() const;
#endif
};

RL_INLINE bool has_specular(RL_IN(Brdf) b) { return b.f90 > 0.0f || max_component(b.f0) > 0.0f; }
#ifdef __cplusplus
inline bool Brdf::has_specular() const { return relight::has_specular(*this); }
#endif

RL_INLINE float pow5(float x) {
  float x2 = x * x;
  return x2 * x2 * x;
}

// Specular Fresnel F at fw = (1 - c)^5.
RL_INLINE vec3 fresnel(RL_IN(Brdf) b, float fw) { return b.f0 + (vec3(b.f90) - b.f0) * fw; }
// The diffuse lobe's share left by the dielectric Fresnel, 1 - F_d, at fw = (1 - c)^5.
RL_INLINE float diffuse_share(RL_IN(Brdf) b, float fw) { return 1.0f - b.spec_d * (0.04f + 0.96f * fw); }

RL_INLINE float ggx_d(float noh, float a2) {
  float d = noh * noh * (a2 - 1.0f) + 1.0f;
  return a2 / (kPi * d * d);
}

// Height-correlated Smith visibility term: G2 / (4 n.l n.v).
RL_INLINE float smith_vis(float nol, float nov, float a2) {
  float gv = nol * sqrt(nov * nov * (1.0f - a2) + a2);
  float gl = nov * sqrt(nol * nol * (1.0f - a2) + a2);
  float s = gv + gl;
  return s > 0.0f ? 0.5f / s : 0.0f;
}

RL_INLINE float smith_g1(float nov, float a2) {
  return 2.0f * nov / (nov + sqrt(a2 + (1.0f - a2) * nov * nov));
}

// All vectors world space and unit; n the shading normal; wo towards the viewer, wi towards
// the light. Returns f (without the cosine).
RL_INLINE vec3 brdf_eval(RL_IN(Brdf) b, RL_IN(vec3) n, RL_IN(vec3) wo, RL_IN(vec3) wi) {
  float nol = dot(n, wi), nov = dot(n, wo);
  if (nol <= 0.0f || nov <= 0.0f) return vec3(0.0f);
  // Pure Lambert (no dielectric Fresnel taken from the diffuse lobe, no specular lobe): the
  // half vector is not needed. The same value as below to the bit (diffuse_share is exactly 1).
  if (b.spec_d == 0.0f && !(RL_ANY_SPECULAR && has_specular(b))) return b.diffuse * kInvPi;
  vec3 h = safe_normalize(wo + wi);
  float voh = clamp01(dot(wo, h));
  float fw = pow5(1.0f - voh);
  vec3 f = b.diffuse * (kInvPi * diffuse_share(b, fw));
  if (RL_ANY_SPECULAR && has_specular(b)) {
    float a2 = b.alpha * b.alpha;
    vec3 F = fresnel(b, fw);
    f += F * (ggx_d(clamp01(dot(n, h)), a2) * smith_vis(nol, nov, a2));
  }
  return f;
}

// Lights

// What the shading reads of a light. GLSL: GpuLight (shaders/common.h), which has these
// members; C++: made from a relight::Light (shading.h, shaded_light).
#ifdef __cplusplus
struct ShadedLight {
  uint type = LIGHT_POINT;  // LIGHT_*
  Vec3 position;
  Vec3 direction;           // unit, the way the light points
  Vec3 scaled;              // color * intensity * 2^exposure
  float cos_outer = 0;      // spot: cos(cone_angle)
  float cos_inner = 0;      // spot: cos(cone_angle * (1 - softness))
  Vec3 rect_u, rect_v;      // rect: its full edges
};
#else
#define ShadedLight GpuLight
#endif

// glTF KHR_lights_punctual spot falloff: smoothstep-like square of a linear ramp in cos angle
// between the inner and outer cones.
RL_INLINE float spot_falloff(RL_IN(ShadedLight) l, RL_IN(vec3) light_to_point) {
  float scale = 1.0f / max(1e-3f, l.cos_inner - l.cos_outer);
  float offset = -l.cos_outer * scale;
  float t = clamp01(dot(l.direction, light_to_point) * scale + offset);
  return t * t;
}

// Light arriving at p from one sample (u0, u1) of the light: wi (unit, towards the light), dist
// (to the light sample; RL_INFINITY for directional) and radiance = L_i / pdf (multiply by
// f cos(theta_i) for the contribution). False where nothing arrives. Point, spot and directional
// lights are deltas (u ignored); rect lights are sampled uniformly over their area (u in [0,1)^2)
// and emit one-sided along `direction`.
RL_INLINE bool sample_light(RL_IN(ShadedLight) l, RL_IN(vec3) p, float u0, float u1, RL_OUT(vec3) wi,
                            RL_OUT(float) dist, RL_OUT(vec3) radiance) {
  // A light so close to the point that its radiance there would leave the range frames are
  // computed in contributes nothing rather than an infinity. A bound on the radiance, not on the
  // distance, so that it holds at any scene scale (a 56 nm box as a 560,000 km one).
  const float kMaxRadiance = 1e24f;
  wi = vec3(0.0f);
  dist = 0.0f;
  radiance = vec3(0.0f);
  if (l.type == LIGHT_POINT || l.type == LIGHT_SPOT) {
    vec3 d = l.position - p;
    float d2 = dot(d, d);
    if (!(d2 > 0.0f)) return false;
    dist = sqrt(d2);
    wi = d / dist;
    float att = l.type == LIGHT_SPOT ? spot_falloff(l, -wi) : 1.0f;
    if (att <= 0.0f) return false;
    radiance = l.scaled * (att / d2);  // I / r^2
  } else if (l.type == LIGHT_DIRECTIONAL) {
    wi = -l.direction;
    dist = RL_INFINITY;
    radiance = l.scaled;  // E at normal incidence
  } else {
    vec3 q = l.position + l.rect_u * (u0 - 0.5f) + l.rect_v * (u1 - 0.5f);
    vec3 d = q - p;
    float d2 = dot(d, d);
    if (!(d2 > 0.0f)) return false;
    dist = sqrt(d2);
    wi = d / dist;
    float cos_l = -dot(wi, l.direction);
    if (cos_l <= 0.0f) return false;  // one-sided emitter
    float area = length(cross(l.rect_u, l.rect_v));
    radiance = l.scaled * (cos_l * area / d2);  // L cos_l / (r^2 pdf_A)
  }
  if (!(max_component(radiance) > 0.0f && max_component(radiance) <= kMaxRadiance)) {
    radiance = vec3(0.0f);
    return false;
  }
  return true;
}

// Light from one light sample arriving at a surface point (ng geometric and ns shading normal):
// sample_light(), then false where it arrives from behind ns or ng; cos_i = ns.wi.
RL_INLINE bool incident_light(RL_IN(ShadedLight) l, RL_IN(vec3) p, RL_IN(vec3) ng, RL_IN(vec3) ns, float u0,
                              float u1, RL_OUT(vec3) wi, RL_OUT(float) dist, RL_OUT(vec3) li, RL_OUT(float) cos_i) {
  cos_i = 0.0f;
  if (!sample_light(l, p, u0, u1, wi, dist, li)) return false;
  cos_i = dot(ns, wi);
  return cos_i > 0.0f && dot(ng, wi) > 0.0f;
}

// Direct light from one light sample at a surface point before visibility (ng geometric and ns
// shading normal, both on wo's side): false where it is nothing (no light arrives, or it arrives
// from behind ns or ng, or f is 0); else the contribution is f_li * cos_i times the fraction of
// the light visible along wi over dist. The one definition of direct light: scene/direct.h adds
// shadow rays, shaders/direct.comp shadow rays or shadow maps.
RL_INLINE bool unshadowed_light(RL_IN(ShadedLight) l, RL_IN(vec3) p, RL_IN(vec3) ng, RL_IN(vec3) ns,
                                RL_IN(vec3) wo, RL_IN(Brdf) b, float u0, float u1, RL_OUT(vec3) wi,
                                RL_OUT(float) dist, RL_OUT(vec3) f_li, RL_OUT(float) cos_i) {
  vec3 li;
  f_li = vec3(0.0f);
  if (!incident_light(l, p, ng, ns, u0, u1, wi, dist, li, cos_i)) return false;
  vec3 f = brdf_eval(b, ns, wo, wi);
  if (max_component(f) <= 0.0f) return false;
  f_li = f * li;
  return true;
}

// Gather samples' diffuse stand-ins

// A gather sample stands for its surface as a Lambertian reflector whose albedo is the surface
// BRDF's directional albedo E(mu) = integral of f(wo, wi) cos(theta_i) dwi at the light's
// incidence mu = n.wi (reciprocity: the share of that light the BRDF reflects into all
// directions). So the light a gather sample passes on carries exactly the energy the BRDF
// reflects; only its distribution over directions is the stand-in's (docs/DESIGN.md "Gather
// samples' reflectance"). E is linear in the BRDF's colours,
//   E(mu) = diffuse (1 - spec_d B(mu)) + f0 S0(mu, alpha) + f90 S1(mu, alpha),
// and the three scalar terms are tabulated once (scene/albedo.cpp makes them by quadrature of
// brdf_eval's lobes) over RL_ALBEDO_MU values of mu in [0, 1] and RL_ALBEDO_ROUGH of sqrt(alpha)
// in [0, 1], read bilinearly. The table is RL_ALBEDO_FLOATS floats: B (mu), then S0 and S1
// (row sqrt(alpha), column mu). C++: albedo_table_value (scene/albedo.cpp); GLSL: a shader that
// defines RL_ALBEDO_TABLE provides albedo_table_value(k) from a uniform block.
#define RL_ALBEDO_MU 32u
#define RL_ALBEDO_ROUGH 32u
#define RL_ALBEDO_S0 RL_ALBEDO_MU
#define RL_ALBEDO_S1 (RL_ALBEDO_MU + RL_ALBEDO_MU * RL_ALBEDO_ROUGH)
#define RL_ALBEDO_FLOATS (RL_ALBEDO_MU + 2u * RL_ALBEDO_MU * RL_ALBEDO_ROUGH)

#if defined(__cplusplus) || defined(RL_ALBEDO_TABLE)
// Value k of the table (defined by scene/albedo.cpp; in GLSL by the shader, after this header).
float albedo_table_value(uint k);

// Table `base` (S0 or S1) at mu node i + fx and roughness node j + fy.
RL_INLINE float albedo_bilinear(uint base, uint i, uint j, float fx, float fy) {
  uint row0 = base + j * RL_ALBEDO_MU + i, row1 = row0 + RL_ALBEDO_MU;
  float lo = albedo_table_value(row0) * (1.0f - fx) + albedo_table_value(row0 + 1u) * fx;
  float hi = albedo_table_value(row1) * (1.0f - fx) + albedo_table_value(row1 + 1u) * fx;
  return lo * (1.0f - fy) + hi * fy;
}

// E(mu) of the BRDF b, RGB.
RL_INLINE vec3 directional_albedo(RL_IN(Brdf) b, float mu) {
  float x = clamp01(mu) * float(RL_ALBEDO_MU - 1u);
  float y = sqrt(clamp01(b.alpha)) * float(RL_ALBEDO_ROUGH - 1u);
  uint i = min(uint(x), RL_ALBEDO_MU - 2u), j = min(uint(y), RL_ALBEDO_ROUGH - 2u);
  float fx = x - float(i), fy = y - float(j);
  float bterm = albedo_table_value(i) * (1.0f - fx) + albedo_table_value(i + 1u) * fx;
  vec3 e = b.diffuse * (1.0f - b.spec_d * bterm);
  if (has_specular(b))
    e += b.f0 * albedo_bilinear(RL_ALBEDO_S0, i, j, fx, fy) + vec3(b.f90 * albedo_bilinear(RL_ALBEDO_S1, i, j, fx, fy));
  return e;
}

// unshadowed_light() for a gather sample's stand-in at p (ng geometric, n shading normal, b the
// surface's BRDF): f = E(n.wi) / pi.
RL_INLINE bool standin_light(RL_IN(ShadedLight) l, RL_IN(vec3) p, RL_IN(vec3) ng, RL_IN(vec3) n,
                             RL_IN(Brdf) b, float u0, float u1, RL_OUT(vec3) wi, RL_OUT(float) dist,
                             RL_OUT(vec3) f_li, RL_OUT(float) cos_i) {
  vec3 li;
  f_li = vec3(0.0f);
  if (!incident_light(l, p, ng, n, u0, u1, wi, dist, li, cos_i)) return false;
  vec3 f = directional_albedo(b, cos_i) * kInvPi;
  if (max_component(f) <= 0.0f) return false;
  f_li = f * li;
  return true;
}
#endif

// Light jitter

// Stratified jitter for the relighting paths' light samples, from integer hashing only so that
// both devices compute it bit for bit: point `id`, light `light`, stratum k.
RL_INLINE uint hash32(uint x) {  // lowbias32 (C. Wellons)
  x ^= x >> 16u;
  x *= 0x7feb352du;
  x ^= x >> 15u;
  x *= 0x846ca68bu;
  x ^= x >> 16u;
  return x;
}
RL_INLINE vec2 light_jitter(uint id, uint light, uint k) {
  uint s = hash32(hash32(id) ^ hash32(light * 4096u + k));
  const float kUnit = 5.9604644775390625e-8f;  // 2^-24
  return vec2(float(s >> 8u) * kUnit, float(hash32(s) >> 8u) * kUnit);
}
// The light sample (u0, u1) of stratum k of a side x side grid (rect lights; 1 for the others).
RL_INLINE vec2 light_stratum(uint id, uint light, uint k, uint side) {
  vec2 j = light_jitter(id, light, k);
  return vec2((float(k % side) + j.x) / float(side), (float(k / side) + j.y) / float(side));
}

// Progressive rect lights (a refine that accumulates a rect light's strata over frames): the
// side x side grid split into step x step passes (step divides side). Pass p (0 <= p < step^2)
// takes the (side / step)^2 strata (x, y) with x % step == p % step and y % step == p / step, so
// every pass covers the whole light and the passes together cover every stratum once; sample s
// of pass p is stratum rect_pass_stratum(s, ...). step 1, pass 0: stratum s (the whole grid).
RL_INLINE uint rect_pass_stratum(uint s, uint side, uint step, uint pass) {
  uint m = side / step;
  return ((s / m) * step + pass / step) * side + (s % m) * step + pass % step;
}
// The mean of passes 0 to `pass` from the mean of passes 0 to pass - 1 and pass `pass`'s value
// (pass > 0): after the last pass, the average over every stratum (to rounding).
RL_INLINE vec3 refine_mean(vec3 mean, vec3 value, uint pass) {
  return mean + (value - mean) * (1.0f / float(pass + 1u));
}

#ifdef __cplusplus
}  // namespace relight
#endif

#endif
