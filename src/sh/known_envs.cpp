#include "sh/known_envs.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "sh/sh.h"

namespace relight::sh {

Image latlong_from_function(int width, int height,
                            const std::function<Vec3(const Eigen::Vector3d&)>& radiance,
                            int supersample) {
  if (width <= 0 || height <= 0 || supersample <= 0)
    fail("", "environment", "a lat-long map needs a positive size and supersampling");
  Image image(width, height, {"R", "G", "B"});
  const int s = supersample;
  for (int y = 0; y < height; ++y) {
    const double z0 = std::cos(std::numbers::pi * y / height);
    const double z1 = std::cos(std::numbers::pi * (y + 1) / height);
    for (int x = 0; x < width; ++x) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int j = 0; j < s; ++j) {
        // Sub-rows equally spaced in cos θ (s = 1: the texel centre's θ, as project_latlong).
        const double v = s == 1 ? (y + 0.5) / height
                                : std::acos(z0 + (z1 - z0) * (j + 0.5) / s) / std::numbers::pi;
        for (int i = 0; i < s; ++i) {
          const Vec3 l = radiance(latlong_direction((x + (i + 0.5) / s) / width, v));
          sum += Eigen::Vector3d(l.x, l.y, l.z);
        }
      }
      sum /= static_cast<double>(s) * s;
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = static_cast<float>(sum(c));
    }
  }
  return image;
}

Image constant_environment(int width, int height, const Vec3& radiance) {
  return latlong_from_function(width, height, [&](const Eigen::Vector3d&) { return radiance; });
}

Image disc_environment(int width, int height, const Eigen::Vector3d& direction, double radius,
                       const Vec3& radiance, const Vec3& background, int supersample) {
  if (width <= 0 || height <= 0 || supersample <= 0)
    fail("", "environment", "a lat-long map needs a positive size and supersampling");
  const Eigen::Vector3d centre = direction.normalized();
  const double cos_radius = std::cos(radius);
  auto inside = [&](const Eigen::Vector3d& w) { return w.dot(centre) >= cos_radius; };
  Image image(width, height, {"R", "G", "B"});
  const int s = supersample;
  for (int y = 0; y < height; ++y) {
    const double theta0 = std::numbers::pi * y / height;
    const double theta1 = std::numbers::pi * (y + 1) / height;
    const double z0 = std::cos(theta0), z1 = std::cos(theta1);
    // Every point of a texel lies within `reach` (radians, along θ then φ) of its centre.
    const double sin_max = theta0 < std::numbers::pi / 2 && theta1 > std::numbers::pi / 2
                               ? 1.0
                               : std::max(std::sin(theta0), std::sin(theta1));
    const double reach = 0.5 * (theta1 - theta0) + std::numbers::pi / width * sin_max;
    for (int x = 0; x < width; ++x) {
      const double angle = std::acos(std::clamp(
          centre.dot(latlong_direction((x + 0.5) / width, (y + 0.5) / height)), -1.0, 1.0));
      double covered;
      if (angle + reach < radius) {
        covered = 1;
      } else if (angle - reach > radius) {
        covered = 0;
      } else {  // on the edge: the share of s × s equal-solid-angle sub-samples inside
        int count = 0;
        for (int j = 0; j < s; ++j) {
          const double v = std::acos(z0 + (z1 - z0) * (j + 0.5) / s) / std::numbers::pi;
          for (int i = 0; i < s; ++i)
            count += inside(latlong_direction((x + (i + 0.5) / s) / width, v)) ? 1 : 0;
        }
        covered = static_cast<double>(count) / (s * s);
      }
      const Vec3 l = background + (radiance - background) * static_cast<float>(covered);
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = l[c];
    }
  }
  return image;
}

Image sky_gradient_environment(int width, int height, const Vec3& bottom, const Vec3& top) {
  // Linear in ω_y: the mean over a texel is the value at its mean cos θ, which 2 sub-rows give.
  return latlong_from_function(
      width, height,
      [&](const Eigen::Vector3d& w) {
        return bottom + (top - bottom) * static_cast<float>((1 + w.y()) / 2);
      },
      2);
}

}  // namespace relight::sh
