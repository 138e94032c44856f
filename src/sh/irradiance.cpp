#include "sh/irradiance.h"

#include <cmath>
#include <numbers>

#include "core/error.h"

namespace relight::sh {

double clamped_cosine_band(int l) {
  constexpr double kPi = std::numbers::pi;
  if (l == 0) return kPi;
  if (l == 1) return 2 * kPi / 3;
  if (l % 2 == 1) return 0;
  // Â_l = 2π (−1)^{l/2 − 1} / ((l + 2)(l − 1)) · l! / (2^l ((l/2)!)²); the last factor is
  // C(l, l/2) / 2^l, built as a running product to stay in range.
  double binomial_over_power = 1;
  for (int k = 1; k <= l / 2; ++k) binomial_over_power *= (l / 2.0 + k) / (4.0 * k);
  const double sign = (l / 2) % 2 == 1 ? 1 : -1;
  return 2 * kPi * sign / ((l + 2.0) * (l - 1.0)) * binomial_over_power;
}

CoeffsRgb irradiance_coefficients(const CoeffsRgb& radiance) {
  const int order = order_of(radiance.rows());
  CoeffsRgb out = CoeffsRgb::Zero(9, 3);
  for (int l = 0; l < std::min(order, 3); ++l)
    out.middleRows(l * l, 2 * l + 1) =
        clamped_cosine_band(l) * radiance.middleRows(l * l, 2 * l + 1);
  return out;
}

CoeffsRgb irradiance_coefficients(const Image& map, double rotation) {
  return irradiance_coefficients(project_latlong(map, 3, rotation));
}

Eigen::Vector3d irradiance(const CoeffsRgb& irradiance_coeffs, const Eigen::Vector3d& normal) {
  return reconstruct(irradiance_coeffs, normal);
}

std::vector<Eigen::Vector3d> irradiance_brute_force(const Image& map,
                                                    const std::vector<Eigen::Vector3d>& normals,
                                                    double rotation) {
  if (map.width <= 0 || map.height <= 0 || map.nc() < 3)
    fail("", "environment", "a lat-long map needs a size and 3 channels (R, G, B)");
  std::vector<Eigen::Vector3d> out(normals.size(), Eigen::Vector3d::Zero());
  for (int y = 0; y < map.height; ++y) {
    const double d_omega = latlong_texel_solid_angle(y, map.width, map.height);
    const double v = (y + 0.5) / map.height;
    for (int x = 0; x < map.width; ++x) {
      const Eigen::Vector3d omega = latlong_direction((x + 0.5) / map.width, v, rotation);
      const Eigen::Vector3d radiance =
          Eigen::Vector3d(map.at(x, y, 0), map.at(x, y, 1), map.at(x, y, 2)) * d_omega;
      for (size_t i = 0; i < normals.size(); ++i) {
        const double cosine = normals[i].dot(omega);
        if (cosine > 0) out[i] += cosine * radiance;
      }
    }
  }
  return out;
}

}  // namespace relight::sh
