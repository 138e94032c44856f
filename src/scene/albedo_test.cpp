#include <gtest/gtest.h>

#include <cmath>

#include "scene/albedo.h"

namespace relight {
namespace {

Brdf dielectric(float base, float roughness) {
  Brdf b;
  b.diffuse = Vec3(base);
  b.f0 = Vec3(0.04f);
  b.f90 = 1;
  b.spec_d = 1;
  b.alpha = std::max(kMinAlpha, roughness * roughness);
  return b;
}

Brdf metal(float f0, float roughness) {
  Brdf b;
  b.f0 = Vec3(f0);
  b.f90 = 1;
  b.alpha = std::max(kMinAlpha, roughness * roughness);
  return b;
}

// The tables against brute-force integration of brdf_eval itself (uniform hemisphere, 1000^2
// strata), where the lobe is wide enough for uniform strata to resolve it (roughness >= 0.3):
// measured within 0.16 %.
TEST(DirectionalAlbedo, TablesAreTheIntegralOfTheBrdf) {
  for (float roughness : {1.0f, 0.6f, 0.3f})
    for (float mu : {1.0f, 0.62f, 0.33f, 0.15f})
      for (const Brdf& b : {dielectric(0.5f, roughness), dielectric(0.0f, roughness), metal(0.9f, roughness)}) {
        const float table = directional_albedo(b, mu).x, brute = directional_albedo_reference(b, mu, 1000).x;
        EXPECT_NEAR(table / brute, 1.0, 3e-3) << "roughness " << roughness << " mu " << mu << " f0 " << b.f0.x
                                              << " diffuse " << b.diffuse.x;
      }
}

// A near-mirror (alpha at its minimum) reflects the Fresnel of its incidence, f0 + (f90 - f0) (1 - mu)^5:
// visible-normal quadrature integrates the narrow lobe that uniform strata would miss.
TEST(DirectionalAlbedo, ANearMirrorReflectsItsFresnel) {
  for (float mu : {1.0f, 0.7f, 0.4f, 0.2f}) {
    const Brdf b = metal(0.6f, 0.0f);
    const float fresnel = 0.6f + 0.4f * std::pow(1 - mu, 5.0f);
    EXPECT_NEAR(directional_albedo(b, mu).x / fresnel, 1.0, 5e-3) << "mu " << mu;
  }
}

// Lambertian (specular 0): E = diffuse at every incidence, so the stand-in is the surface
// exactly, and its spread over directions is uniform.
TEST(DirectionalAlbedo, LambertIsItsDiffuseColourEverywhere) {
  Brdf b;
  b.diffuse = Vec3(0.7f, 0.3f, 0.1f);
  for (float mu : {1.0f, 0.5f, 0.01f}) {
    const Vec3 e = directional_albedo(b, mu), s = standin_spread(b, mu);
    for (int c = 0; c < 3; ++c) {
      EXPECT_FLOAT_EQ(e[c], b.diffuse[c]);
      EXPECT_NEAR(s[c], 1.0f, 1e-6f);
    }
  }
  const Vec3 h = hemispherical_albedo(b);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(h[c], b.diffuse[c], 1e-5f);
}

// The stand-in's spread keeps energy: its cosine-weighted mean over the hemisphere is 1.
TEST(DirectionalAlbedo, TheSpreadKeepsEnergy) {
  for (const Brdf& b : {dielectric(0.2f, 1.0f), dielectric(0.8f, 0.2f), metal(0.9f, 0.5f), metal(0.5f, 0.05f)}) {
    double sum = 0;
    const int n = 4000;
    for (int k = 0; k < n; ++k) {
      const float mu = (k + 0.5f) / n;
      sum += standin_spread(b, mu).x * mu;
    }
    EXPECT_NEAR(2 * sum / n, 1.0, 2e-3) << "alpha " << b.alpha << " f0 " << b.f0.x;
  }
}

// glTF's default material (dielectric, roughness 1) at base colour 0.2: the specular lobe's
// Smith shadowing leaves it 0.21 on average, not the 0.27 of a lobe that reflects everything.
TEST(DirectionalAlbedo, TheDefaultGltfMaterialIsNotBrightenedByItsSpecularLobe) {
  const Vec3 h = hemispherical_albedo(dielectric(0.2f, 1.0f));
  EXPECT_NEAR(h.x, 0.2103, 0.002);
}

}  // namespace
}  // namespace relight
