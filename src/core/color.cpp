#include "core/color.h"

#include <cmath>

namespace relight {

namespace {
// CIE 1931 2-degree colour matching functions, multi-lobe Gaussian fit of Wyman, Sloan and
// Shirley (JCGT 2013). lambda in nm.
double g(double x, double mu, double s1, double s2) {
  double t = (x - mu) / (x < mu ? s1 : s2);
  return std::exp(-0.5 * t * t);
}
double cie_x(double l) {
  return 1.056 * g(l, 599.8, 37.9, 31.0) + 0.362 * g(l, 442.0, 16.0, 26.7) -
         0.065 * g(l, 501.1, 20.4, 26.2);
}
double cie_y(double l) { return 0.821 * g(l, 568.8, 46.9, 40.5) + 0.286 * g(l, 530.9, 16.3, 31.1); }
double cie_z(double l) { return 1.217 * g(l, 437.0, 11.8, 36.0) + 0.681 * g(l, 459.0, 26.0, 13.8); }

// Planck's law, spectral radiance up to a constant factor (the result is normalized).
double planck(double lambda_nm, double kelvin) {
  const double c2 = 1.4387769e-2;  // m*K
  double l = lambda_nm * 1e-9;
  return 1.0 / (l * l * l * l * l * (std::exp(c2 / (l * kelvin)) - 1.0));
}
}  // namespace

Vec3 blackbody_rgb(float kelvin) {
  double X = 0, Y = 0, Z = 0;
  for (double l = 360; l <= 830; l += 1) {
    double p = planck(l, kelvin);
    X += p * cie_x(l);
    Y += p * cie_y(l);
    Z += p * cie_z(l);
  }
  X /= Y;
  Z /= Y;
  Y = 1;
  // XYZ (D65) -> linear Rec.709.
  double r = 3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z;
  double gg = -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z;
  double b = 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z;
  Vec3 c(static_cast<float>(std::max(0.0, r)), static_cast<float>(std::max(0.0, gg)),
         static_cast<float>(std::max(0.0, b)));
  return c / luminance(c);
}

float srgb_to_linear(float v) {
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

}  // namespace relight
