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
  if (m.base_color_texture >= 0) c *= scene.textures[m.base_color_texture].sample(m.base_color_uv.apply(uv));
  return c;
}

Brdf make_brdf(const Scene& scene, uint32_t material, Vec2 uv) {
  const Material& m = scene.materials[material];
  Vec3 base = base_color(scene, material, uv);
  float metallic = m.metallic, roughness = m.roughness;
  if (m.metallic_roughness_texture >= 0) {
    const Vec3 t = scene.textures[m.metallic_roughness_texture].sample(m.metallic_roughness_uv.apply(uv));
    roughness = clamp01(roughness * t.y);
    metallic = clamp01(metallic * t.z);
  }
  Brdf b;
  b.diffuse = base * (1 - metallic);
  b.f0 = lerp(Vec3(0.04f * m.specular), base, metallic);
  b.f90 = m.specular + (1 - m.specular) * metallic;
  b.spec_d = (1 - metallic) * m.specular;
  b.alpha = std::max(kMinAlpha, roughness * roughness);
  return b;
}

static_assert(static_cast<uint32_t>(Light::Type::Point) == LIGHT_POINT &&
              static_cast<uint32_t>(Light::Type::Spot) == LIGHT_SPOT &&
              static_cast<uint32_t>(Light::Type::Directional) == LIGHT_DIRECTIONAL &&
              static_cast<uint32_t>(Light::Type::Rect) == LIGHT_RECT, "scene/light_types.h");

namespace {

// Probability of picking the specular lobe.
float specular_probability(const Brdf& b, float nov) {
  if (!b.has_specular()) return 0;
  float fw = pow5(1 - nov);
  float ws = luminance(fresnel(b, fw));
  float wd = luminance(b.diffuse) * diffuse_share(b, fw);
  if (wd <= 0) return 1;
  return std::clamp(ws / (ws + wd), 0.1f, 0.9f);
}

}  // namespace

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

namespace {
// Heitz 2018, sampling the distribution of visible normals: a half vector, world space.
Vec3 sample_vndf(const Brdf& b, const Frame& frame, const Vec3& wo, float u1, float u2) {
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
  return frame.to_world(hl);
}
}  // namespace

BrdfSample brdf_sample(const Brdf& b, const Vec3& n, const Vec3& wo, float u0, float u1,
                       float u2) {
  BrdfSample s;
  float nov = dot(n, wo);
  if (nov <= 0) return s;
  Frame frame(n);
  float ps = specular_probability(b, nov);
  if (u0 < ps) {
    Vec3 h = sample_vndf(b, frame, wo, u1, u2);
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

BrdfSample specular_sample(const Brdf& b, const Vec3& n, const Vec3& wo, float u1, float u2) {
  BrdfSample s;
  const float nov = dot(n, wo);
  if (nov <= 0 || !b.has_specular()) return s;
  const Vec3 h = sample_vndf(b, Frame(n), wo, u1, u2);
  s.wi = normalize(h * (2 * dot(wo, h)) - wo);
  const float nol = dot(n, s.wi);
  if (nol <= 0) return s;
  // f_s cos / pdf with pdf = G1(wo) D / (4 n.wo) and f_s = F D Vis, Vis = G2 / (4 n.wo n.wi):
  // F G2 / G1 = F Vis 4 n.wo n.wi / G1.
  const float a2 = b.alpha * b.alpha, voh = clamp01(dot(wo, h));
  const float g1 = smith_g1(nov, a2);
  if (!(g1 > 0)) return s;
  s.weight = fresnel(b, pow5(1 - voh)) * (smith_vis(nol, nov, a2) * 4 * nov * nol / g1);
  s.pdf = g1 * ggx_d(clamp01(dot(n, h)), a2) / (4 * nov);
  s.valid = is_finite(s.weight) && s.pdf > 0;
  return s;
}

ShadedLight shaded_light(const Light& l) {
  ShadedLight s;
  s.type = static_cast<uint32_t>(l.type);
  s.position = l.position;
  s.direction = l.direction;
  s.scaled = l.scaled();
  if (l.type == Light::Type::Spot) {
    s.cos_outer = std::cos(l.cone_angle);
    s.cos_inner = std::cos(l.cone_angle * (1 - l.softness));
  }
  s.rect_u = l.rect_u;
  s.rect_v = l.rect_v;
  return s;
}

float spot_falloff(const Light& l, const Vec3& light_to_point) {
  ShadedLight s;  // (the cone of any light, not only of a spot as shaded_light gives it)
  s.direction = l.direction;
  s.cos_outer = std::cos(l.cone_angle);
  s.cos_inner = std::cos(l.cone_angle * (1 - l.softness));
  return spot_falloff(s, light_to_point);
}

LightSample sample_light(const Light& l, const Vec3& p, float u0, float u1) {
  LightSample s;
  s.valid = sample_light(shaded_light(l), p, u0, u1, s.wi, s.distance, s.radiance);
  return s;
}

}  // namespace relight
