#include "scene/shading.h"

#include "core/error.h"

namespace relight {

ShadingRate parse_shading_rate(const std::string& name, const std::string& file, const std::string& key) {
  if (name == "sample") return ShadingRate::Sample;
  if (name == "pixel") return ShadingRate::Pixel;
  fail(file, key, "'" + name + "' is not one of sample, pixel");
}

const char* shading_rate_name(ShadingRate rate) { return rate == ShadingRate::Pixel ? "pixel" : "sample"; }

uint32_t check_shadow_map_size(int64_t size, const std::string& file, const std::string& key) {
  if (size < kMinShadowMapSize || size > kMaxShadowMapSize)
    fail(file, key, std::to_string(size) + " is outside [" + std::to_string(kMinShadowMapSize) + ", " +
                        std::to_string(kMaxShadowMapSize) + "] (texels per side of a shadow map)");
  return static_cast<uint32_t>(size);
}

Vec3 base_color(const Scene& scene, uint32_t material, Vec2 uv) {
  const Material& m = scene.materials[material];
  Vec3 c = m.base_color;
  if (m.base_color_texture >= 0) c *= scene.textures[m.base_color_texture].sample(uv);
  return c;
}

Brdf make_brdf(const Scene& scene, uint32_t material, Vec2 uv) {
  const Material& m = scene.materials[material];
  Vec3 base = base_color(scene, material, uv);
  Brdf b;
  b.diffuse = base * (1 - m.metallic);
  b.f0 = lerp(Vec3(0.04f * m.specular), base, m.metallic);
  b.f90 = m.specular + (1 - m.specular) * m.metallic;
  b.spec_d = (1 - m.metallic) * m.specular;
  b.alpha = std::max(kMinAlpha, m.roughness * m.roughness);
  return b;
}

namespace {

inline float pow5(float x) {
  float x2 = x * x;
  return x2 * x2 * x;
}

inline float ggx_d(float noh, float a2) {
  float d = noh * noh * (a2 - 1) + 1;
  return a2 / (kPi * d * d);
}

// Height-correlated Smith visibility term: G2 / (4 n.l n.v).
inline float smith_vis(float nol, float nov, float a2) {
  float gv = nol * std::sqrt(nov * nov * (1 - a2) + a2);
  float gl = nov * std::sqrt(nol * nol * (1 - a2) + a2);
  float s = gv + gl;
  return s > 0 ? 0.5f / s : 0;
}

inline float smith_g1(float nov, float a2) {
  return 2 * nov / (nov + std::sqrt(a2 + (1 - a2) * nov * nov));
}

// Probability of picking the specular lobe.
float specular_probability(const Brdf& b, float nov) {
  if (!b.has_specular()) return 0;
  float fw = pow5(1 - nov);
  float ws = luminance(b.f0 + (Vec3(b.f90) - b.f0) * fw);
  float wd = luminance(b.diffuse) * (1 - b.spec_d * (0.04f + 0.96f * fw));
  if (wd <= 0) return 1;
  return std::clamp(ws / (ws + wd), 0.1f, 0.9f);
}

}  // namespace

Vec3 brdf_eval(const Brdf& b, const Vec3& n, const Vec3& wo, const Vec3& wi) {
  float nol = dot(n, wi), nov = dot(n, wo);
  if (nol <= 0 || nov <= 0) return Vec3(0);
  Vec3 h = normalize(wo + wi);
  float voh = clamp01(dot(wo, h));
  float fw = pow5(1 - voh);
  Vec3 f = b.diffuse * (kInvPi * (1 - b.spec_d * (0.04f + 0.96f * fw)));
  if (b.has_specular()) {
    float a2 = b.alpha * b.alpha;
    Vec3 F = b.f0 + (Vec3(b.f90) - b.f0) * fw;
    f += F * (ggx_d(clamp01(dot(n, h)), a2) * smith_vis(nol, nov, a2));
  }
  return f;
}

float brdf_pdf(const Brdf& b, const Vec3& n, const Vec3& wo, const Vec3& wi) {
  float nol = dot(n, wi), nov = dot(n, wo);
  if (nol <= 0 || nov <= 0) return 0;
  float ps = specular_probability(b, nov);
  float pdf = (1 - ps) * nol * kInvPi;
  if (ps > 0) {
    float a2 = b.alpha * b.alpha;
    Vec3 h = normalize(wo + wi);
    // VNDF: pdf(wi) = G1(wo) D(h) / (4 n.wo)
    pdf += ps * smith_g1(nov, a2) * ggx_d(clamp01(dot(n, h)), a2) / (4 * nov);
  }
  return pdf;
}

BrdfSample brdf_sample(const Brdf& b, const Vec3& n, const Vec3& wo, float u0, float u1,
                       float u2) {
  BrdfSample s;
  float nov = dot(n, wo);
  if (nov <= 0) return s;
  Frame frame(n);
  float ps = specular_probability(b, nov);
  if (u0 < ps) {
    // Heitz 2018, sampling the distribution of visible normals.
    Vec3 v = frame.to_local(wo);
    Vec3 vh = normalize(Vec3(b.alpha * v.x, b.alpha * v.y, v.z));
    float lensq = vh.x * vh.x + vh.y * vh.y;
    Vec3 t1 = lensq > 0 ? Vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : Vec3(1, 0, 0);
    Vec3 t2 = cross(vh, t1);
    float r = std::sqrt(u1), phi = 2 * kPi * u2;
    float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
    float sh = 0.5f * (1 + vh.z);
    p2 = (1 - sh) * std::sqrt(std::max(0.0f, 1 - p1 * p1)) + sh * p2;
    Vec3 nh = t1 * p1 + t2 * p2 + vh * std::sqrt(std::max(0.0f, 1 - p1 * p1 - p2 * p2));
    Vec3 hl = normalize(Vec3(b.alpha * nh.x, b.alpha * nh.y, std::max(1e-6f, nh.z)));
    Vec3 h = frame.to_world(hl);
    s.wi = h * (2 * dot(wo, h)) - wo;
  } else {
    float r = std::sqrt(u1), phi = 2 * kPi * u2;
    Vec3 l(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u1)));
    s.wi = frame.to_world(l);
  }
  s.wi = normalize(s.wi);
  float nol = dot(n, s.wi);
  if (nol <= 0) return s;
  s.pdf = brdf_pdf(b, n, wo, s.wi);
  if (!(s.pdf > 0) || !std::isfinite(s.pdf)) return s;
  s.weight = brdf_eval(b, n, wo, s.wi) * (nol / s.pdf);
  s.valid = is_finite(s.weight);
  return s;
}

float spot_falloff(const Light& l, const Vec3& light_to_point) {
  float cos_outer = std::cos(l.cone_angle);
  float cos_inner = std::cos(l.cone_angle * (1 - l.softness));
  float scale = 1.0f / std::max(1e-3f, cos_inner - cos_outer);
  float offset = -cos_outer * scale;
  float t = clamp01(dot(l.direction, light_to_point) * scale + offset);
  return t * t;
}

LightSample sample_light(const Light& l, const Vec3& p, float u0, float u1) {
  LightSample s;
  // A light so close to the point that its radiance there would leave the range frames are
  // computed in contributes nothing rather than an infinity. A bound on the radiance, not on the
  // distance, so that it holds at any scene scale (a 56 nm box as a 560,000 km one).
  constexpr float kMaxRadiance = 1e24f;
  switch (l.type) {
    case Light::Type::Point:
    case Light::Type::Spot: {
      Vec3 d = l.position - p;
      float d2 = length2(d);
      if (!(d2 > 0)) return s;
      s.distance = std::sqrt(d2);
      s.wi = d / s.distance;
      float att = l.type == Light::Type::Spot ? spot_falloff(l, -s.wi) : 1.0f;
      if (att <= 0) return s;
      s.radiance = l.scaled() * (att / d2);  // I / r^2
      break;
    }
    case Light::Type::Directional:
      s.wi = -l.direction;
      s.distance = INFINITY;
      s.radiance = l.scaled();  // E at normal incidence
      break;
    case Light::Type::Rect: {
      Vec3 q = l.position + l.rect_u * (u0 - 0.5f) + l.rect_v * (u1 - 0.5f);
      Vec3 d = q - p;
      float d2 = length2(d);
      if (!(d2 > 0)) return s;
      s.distance = std::sqrt(d2);
      s.wi = d / s.distance;
      float cos_l = -dot(s.wi, l.direction);
      if (cos_l <= 0) return s;  // one-sided emitter
      float area = length(cross(l.rect_u, l.rect_v));
      s.radiance = l.scaled() * (cos_l * area / d2);  // L cos_l / (r^2 pdf_A)
      break;
    }
  }
  s.valid = max_component(s.radiance) > 0 && max_component(s.radiance) <= kMaxRadiance;
  if (!s.valid) s.radiance = Vec3(0);
  return s;
}

}  // namespace relight
