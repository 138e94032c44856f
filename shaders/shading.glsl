// The shading math of src/scene/shading.{h,cpp} and src/scene/direct.h, term by term: GGX/Smith
// BRDF with Schlick Fresnel, the light model, glTF spot falloff, light jitter. Any change
// there must be made here too; GPU-vs-CPU tests hold them together.
#ifndef RELIGHT_SHADING_GLSL
#define RELIGHT_SHADING_GLSL

const float kPi = 3.14159265358979323846;
const float kInvPi = 0.31830988618379067154;
float inf() { return uintBitsToFloat(0x7f800000u); }
// Whether the BRDF's specular lobe can be non-zero anywhere (a shader may define it from a
// specialization constant).
#ifndef ANY_SPECULAR
#define ANY_SPECULAR true
#endif

float clamp01(float v) { return min(1.0, max(0.0, v)); }
float max_component(vec3 v) { return max(v.x, max(v.y, v.z)); }
vec3 safe_normalize(vec3 v) { float l = length(v); return l > 0.0 ? v / l : vec3(0.0); }
float pow5(float x) { float x2 = x * x; return x2 * x2 * x; }

struct Brdf {
  vec3 diffuse;
  vec3 f0;
  float f90;
  float spec_d;
  float alpha;
};
bool has_specular(Brdf b) { return b.f90 > 0.0 || max_component(b.f0) > 0.0; }

float ggx_d(float noh, float a2) {
  float d = noh * noh * (a2 - 1.0) + 1.0;
  return a2 / (kPi * d * d);
}
float smith_vis(float nol, float nov, float a2) {
  float gv = nol * sqrt(nov * nov * (1.0 - a2) + a2);
  float gl = nov * sqrt(nol * nol * (1.0 - a2) + a2);
  float s = gv + gl;
  return s > 0.0 ? 0.5 / s : 0.0;
}

vec3 brdf_eval(Brdf b, vec3 n, vec3 wo, vec3 wi) {
  float nol = dot(n, wi), nov = dot(n, wo);
  if (nol <= 0.0 || nov <= 0.0) return vec3(0.0);
  vec3 h = safe_normalize(wo + wi);
  float voh = clamp01(dot(wo, h));
  float fw = pow5(1.0 - voh);
  vec3 f = b.diffuse * (kInvPi * (1.0 - b.spec_d * (0.04 + 0.96 * fw)));
  if (ANY_SPECULAR && has_specular(b)) {
    float a2 = b.alpha * b.alpha;
    vec3 F = b.f0 + (vec3(b.f90) - b.f0) * fw;
    f += F * (ggx_d(clamp01(dot(n, h)), a2) * smith_vis(nol, nov, a2));
  }
  return f;
}

float spot_falloff(GpuLight l, vec3 light_to_point) {
  float scale = 1.0 / max(1e-3, l.cos_inner - l.cos_outer);
  float offset = -l.cos_outer * scale;
  float t = clamp01(dot(l.direction, light_to_point) * scale + offset);
  return t * t;
}

// sample_light(): wi, distance, L_i / pdf; valid when the radiance is positive.
bool sample_light(GpuLight l, vec3 p, float u0, float u1, out vec3 wi, out float dist,
                  out vec3 radiance) {
  const float kMaxRadiance = 1e24;  // as on the CPU (src/scene/shading.cpp): no distance floor
  wi = vec3(0.0);
  dist = 0.0;
  radiance = vec3(0.0);
  if (l.type == LIGHT_POINT || l.type == LIGHT_SPOT) {
    vec3 d = l.position - p;
    float d2 = dot(d, d);
    if (!(d2 > 0.0)) return false;
    dist = sqrt(d2);
    wi = d / dist;
    float att = l.type == LIGHT_SPOT ? spot_falloff(l, -wi) : 1.0;
    if (att <= 0.0) return false;
    radiance = l.scaled * (att / d2);
  } else if (l.type == LIGHT_DIRECTIONAL) {
    wi = -l.direction;
    dist = inf();
    radiance = l.scaled;
  } else {
    vec3 q = l.position + l.rect_u * (u0 - 0.5) + l.rect_v * (u1 - 0.5);
    vec3 d = q - p;
    float d2 = dot(d, d);
    if (!(d2 > 0.0)) return false;
    dist = sqrt(d2);
    wi = d / dist;
    float cos_l = -dot(wi, l.direction);
    if (cos_l <= 0.0) return false;
    float area = length(cross(l.rect_u, l.rect_v));
    radiance = l.scaled * (cos_l * area / d2);
  }
  if (!(max_component(radiance) > 0.0 && max_component(radiance) <= kMaxRadiance)) {
    radiance = vec3(0.0);
    return false;
  }
  return true;
}

uint hash32(uint x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}
vec2 light_jitter(uint id, uint light, uint k) {
  uint s = hash32(hash32(id) ^ hash32(light * 4096u + k));
  return vec2(float(s >> 8) * exp2(-24.0), float(hash32(s) >> 8) * exp2(-24.0));
}

#endif
