#include "scene/albedo.h"

#include <array>

namespace relight {

namespace {

constexpr uint32_t kMu = RL_ALBEDO_MU, kRough = RL_ALBEDO_ROUGH;
constexpr int kStrata = 48;  // kStrata^2 quadrature samples a table entry

// The mu of node i; the grazing node is integrated just above 0 (at exactly 0 there is no
// hemisphere to reflect into; the integrals are continuous there).
double node_mu(uint32_t i) { return std::max(1e-4, double(i) / (kMu - 1)); }
// The alpha of roughness node j: sqrt(alpha) = j / (kRough - 1), at least kMinAlpha as every
// Brdf's.
double node_alpha(uint32_t j) { return std::max(double(kMinAlpha), std::pow(double(j) / (kRough - 1), 2.0)); }

Vec3 outgoing(double mu) { return Vec3(static_cast<float>(std::sqrt(1 - mu * mu)), 0, static_cast<float>(mu)); }

// B(mu) = integral of F_d(wo.h) cos / pi: the diffuse lobe's loss at spec_d = 1 (diffuse_share).
float integrate_b(double mu) {
  const Vec3 wo = outgoing(mu);
  Brdf unit;
  unit.spec_d = 1;
  double sum = 0;
  for (int a = 0; a < kStrata; ++a)
    for (int c = 0; c < kStrata; ++c) {
      double u1 = (a + 0.5) / kStrata, u2 = (c + 0.5) / kStrata;
      double r = std::sqrt(u1), phi = 2 * kPi * u2;
      Vec3 wi(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
              static_cast<float>(std::sqrt(std::max(0.0, 1 - u1))));
      Vec3 h = normalize(wo + wi);
      sum += 1 - diffuse_share(unit, pow5(1 - clamp01(dot(wo, h))));  // f cos / pdf, pdf = cos / pi
    }
  return static_cast<float>(sum / (kStrata * kStrata));
}

// S0, S1 over visible normals around n = z. A sample's weight f cos / pdf is F G2 / G1(wo),
// G2 = 4 n.wi n.wo smith_vis; S0 takes the (1 - fw) part of F, S1 the fw part.
void integrate_s(double mu, double alpha, float& s0, float& s1) {
  const Vec3 wo = outgoing(mu);
  const float nov = wo.z, a = static_cast<float>(alpha), a2 = a * a;
  const Vec3 vh = normalize(Vec3(a * wo.x, a * wo.y, wo.z));
  const float lensq = vh.x * vh.x + vh.y * vh.y;
  const Vec3 t1 = lensq > 0 ? Vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : Vec3(1, 0, 0);
  const Vec3 t2 = cross(vh, t1);
  const float g1 = smith_g1(nov, a2);
  double sum0 = 0, sum1 = 0;
  for (int i = 0; i < kStrata; ++i)
    for (int k = 0; k < kStrata; ++k) {
      float u1 = (i + 0.5f) / kStrata, u2 = (k + 0.5f) / kStrata;
      float r = std::sqrt(u1), phi = 2 * kPi * u2;
      float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
      float sh = 0.5f * (1 + vh.z);
      p2 = (1 - sh) * std::sqrt(std::max(0.0f, 1 - p1 * p1)) + sh * p2;
      Vec3 nh = t1 * p1 + t2 * p2 + vh * std::sqrt(std::max(0.0f, 1 - p1 * p1 - p2 * p2));
      Vec3 h = normalize(Vec3(a * nh.x, a * nh.y, std::max(1e-6f, nh.z)));
      Vec3 wi = h * (2 * dot(wo, h)) - wo;
      float nol = wi.z;
      if (nol <= 0) continue;
      double fw = pow5(1 - clamp01(dot(wo, h)));
      double w = 4.0 * smith_vis(nol, nov, a2) * nol * nov / g1;
      sum0 += (1 - fw) * w;
      sum1 += fw * w;
    }
  s0 = static_cast<float>(sum0 / (kStrata * kStrata));
  s1 = static_cast<float>(sum1 / (kStrata * kStrata));
}

using Table = std::array<float, RL_ALBEDO_FLOATS>;

Table make_table() {
  Table t{};
  for (uint32_t i = 0; i < kMu; ++i) {
    t[i] = integrate_b(node_mu(i));
    for (uint32_t j = 0; j < kRough; ++j)
      integrate_s(node_mu(i), node_alpha(j), t[RL_ALBEDO_S0 + j * kMu + i], t[RL_ALBEDO_S1 + j * kMu + i]);
  }
  return t;
}

const Table& table() {
  static const Table t = make_table();  // (thread-safe: made once, on first use)
  return t;
}

}  // namespace

float albedo_table_value(uint32_t k) { return table()[k]; }

const float* albedo_table() { return table().data(); }

Vec3 hemispherical_albedo(const Brdf& b) {
  if (!b.has_specular() && b.spec_d == 0) return b.diffuse;  // Lambertian: E = diffuse at every mu
  // 2 * integral of E(mu) mu dmu by 8-point Gauss-Legendre on [0, 1] (E is smooth in mu; the
  // table's own bilinear steps are far below the rule's error).
  static constexpr double x[8] = {0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751,
                                  0.5917173212478249, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681};
  static constexpr double w[8] = {0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810,
                                  0.1813418916891810, 0.1568533229389436, 0.1111905172266872, 0.0506142681451881};
  Vec3 sum(0);
  for (int k = 0; k < 8; ++k) sum += directional_albedo(b, static_cast<float>(x[k])) * static_cast<float>(2 * w[k] * x[k]);
  return sum;
}

Vec3 standin_spread(const Brdf& b, float mu_o) {
  if (!b.has_specular() && b.spec_d == 0) return Vec3(1);  // Lambertian: uniform, exactly
  const Vec3 e = directional_albedo(b, mu_o), avg = hemispherical_albedo(b);
  Vec3 s;
  for (int c = 0; c < 3; ++c) s[c] = avg[c] > 0 ? e[c] / avg[c] : 1.0f;
  return s;
}

Vec3 directional_albedo_reference(const Brdf& b, float mu, int n) {
  const Vec3 nrm(0, 0, 1), wo = outgoing(mu);
  double acc[3] = {0, 0, 0};
  for (int a = 0; a < n; ++a)
    for (int c = 0; c < n; ++c) {
      double z = (a + 0.5) / n, phi = 2 * kPi * (c + 0.5) / n;
      double r = std::sqrt(std::max(0.0, 1 - z * z));
      Vec3 wi(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
      Vec3 f = brdf_eval(b, nrm, wo, wi) * (wi.z * 2 * kPi);  // f cos / pdf, pdf = 1 / (2 pi)
      for (int k = 0; k < 3; ++k) acc[k] += f[k];
    }
  double inv = 1.0 / (double(n) * n);
  return Vec3(static_cast<float>(acc[0] * inv), static_cast<float>(acc[1] * inv), static_cast<float>(acc[2] * inv));
}

}  // namespace relight
