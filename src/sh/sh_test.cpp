// Known answers for the SH toolkit (sh/sh.h) and R&H irradiance (sh/irradiance.h). Tolerances
// that depend on a lat-long map's resolution were measured; each says what it measured.
#include <gtest/gtest.h>

#include <filesystem>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <utility>

#include <Eigen/Geometry>

#include "core/error.h"
#include "core/rng.h"
#include "scene/scene.h"
#include "sh/irradiance.h"
#include "sh/known_envs.h"
#include "sh/sh.h"

namespace relight::sh {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3d random_direction(Rng& rng) {
  // Uniform on the sphere: z uniform in [−1, 1], φ uniform.
  const double z = 2.0 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform();
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  return {s * std::cos(phi), s * std::sin(phi), z};
}

Coeffs random_coeffs(int order, Rng& rng) {
  Coeffs c(coefficient_count(order));
  for (auto& v : c) v = 2.0 * rng.uniform() - 1;
  return c;
}

// A rotation about a random (never axis-aligned in general) axis by a random angle.
Eigen::Matrix3d random_rotation(Rng& rng) {
  return Eigen::AngleAxisd(2 * kPi * rng.uniform(), random_direction(rng)).toRotationMatrix();
}

Eigen::Matrix3d axis_rotation(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

// Fibonacci-spiral directions: an even cover of the sphere.
std::vector<Eigen::Vector3d> fibonacci_directions(int count) {
  std::vector<Eigen::Vector3d> out;
  const double golden = kPi * (3 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double z = 1 - (i + 0.5) * 2 / count, s = std::sqrt(1 - z * z);
    out.emplace_back(s * std::cos(golden * i), s * std::sin(golden * i), z);
  }
  return out;
}

// A lat-long map (rotation 0, texel centres) of an expansion's value.
Image map_of(const Coeffs& c, int width, int height) {
  return latlong_from_function(width, height, [&](const Eigen::Vector3d& w) {
    return Vec3(static_cast<float>(reconstruct(c, w)));
  });
}

// Basis -----------------------------------------------------------------------------------

TEST(ShBasis, LowBandsAreTheClosedFormsWithoutCondonShortleyPhase) {
  Rng rng(1, 0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d d = random_direction(rng);
    const double x = d.x(), y = d.y(), z = d.z();
    const Eigen::VectorXd b = evaluate_basis(3, d);
    const double c0 = 0.5 / std::sqrt(kPi), c1 = std::sqrt(3 / (4 * kPi));
    const double c2 = 0.5 * std::sqrt(15 / kPi), c20 = 0.25 * std::sqrt(5 / kPi);
    const double expected[9] = {c0,         c1 * y,         c1 * z,
                                c1 * x,     c2 * x * y,     c2 * y * z,
                                c20 * (3 * z * z - 1), c2 * x * z, 0.5 * c2 * (x * x - y * y)};
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(b(k), expected[k], 1e-14) << "index " << k;
  }
}

TEST(ShBasis, IsFiniteAndExactAtThePoles) {
  for (double sign : {1.0, -1.0}) {
    const Eigen::VectorXd b = evaluate_basis(12, Eigen::Vector3d(0, 0, sign));
    for (int l = 0; l < 12; ++l)
      for (int m = -l; m <= l; ++m) {
        const double expected = m == 0 ? std::sqrt((2 * l + 1) / (4 * kPi)) * std::pow(sign, l) : 0;
        EXPECT_NEAR(b(index(l, m)), expected, 1e-13) << "l " << l << " m " << m;
      }
  }
}

TEST(ShBasis, IsOrthonormalUnderExactQuadrature) {
  // Order 12: Y_i Y_j has degree ≤ 22.
  const int order = 12, count = coefficient_count(order);
  const SphereQuadrature q = gauss_sphere_quadrature(2 * (order - 1));
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(count, count);
  double weight_sum = 0;
  for (size_t i = 0; i < q.directions.size(); ++i) {
    const Eigen::VectorXd b = evaluate_basis(order, q.directions[i]);
    gram.noalias() += q.weights[i] * b * b.transpose();
    weight_sum += q.weights[i];
  }
  EXPECT_NEAR(weight_sum, 4 * kPi, 1e-12);
  const double err = (gram - Eigen::MatrixXd::Identity(count, count)).cwiseAbs().maxCoeff();
  std::printf("orthonormality, Gauss quadrature, order 12: max |G - I| = %.2e\n", err);
  EXPECT_LT(err, 1e-12);
}

TEST(ShBasis, IsOrthonormalUnderTheLatLongTexelQuadrature) {
  // project_latlong's weights (texel centres, exact texel solid angles) at 512 × 256, order 12.
  // Measured max |G − I| = 4.6e-5 (midpoint rule in θ: it falls as 1/height²).
  const int order = 12, count = coefficient_count(order), width = 512, height = 256;
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(count, count);
  Eigen::MatrixXd row(width, count);  // one map row's basis values, a texel per matrix row
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      row.row(x) = evaluate_basis(order, latlong_direction((x + 0.5) / width, (y + 0.5) / height));
    gram.noalias() += latlong_texel_solid_angle(y, width, height) * row.transpose() * row;
  }
  const double err = (gram - Eigen::MatrixXd::Identity(count, count)).cwiseAbs().maxCoeff();
  std::printf("orthonormality, 512x256 lat-long, order 12: max |G - I| = %.2e\n", err);
  EXPECT_LT(err, 6e-5);
}

TEST(ShBasis, OrderOfRejectsNonSquares) {
  EXPECT_EQ(order_of(100), 10);
  EXPECT_THROW(order_of(10), Error);
  EXPECT_THROW(order_of(0), Error);
}

// Projection ------------------------------------------------------------------------------

TEST(ShProjection, ExactQuadratureRecoversBandLimitedFunctions) {
  Rng rng(2, 0);
  for (int order = 3; order <= 12; ++order) {
    const Coeffs c = random_coeffs(order, rng);
    const Coeffs p = project_function([&](const Eigen::Vector3d& w) { return reconstruct(c, w); },
                                      order, gauss_sphere_quadrature(2 * (order - 1)));
    EXPECT_LT((p - c).cwiseAbs().maxCoeff(), 1e-12) << "order " << order;
  }
}

TEST(ShProjection, LatLongProjectionRecoversBandLimitedFunctions) {
  // A 1024 × 512 map sampled at texel centres from random coefficients (each in [−1, 1]),
  // projected: max |recovered − original| / max |original|. Measured: 2.5e-6 (order 3),
  // 4.7e-6 (5), 6.1e-6 (8), 2.5e-5 (10): the midpoint rule in θ, growing with l, ∝ 1/height².
  Rng rng(3, 0);
  const std::pair<int, double> cases[] = {{3, 3e-6}, {5, 6e-6}, {8, 8e-6}, {10, 3e-5}};
  for (const auto& [order, tolerance] : cases) {
    const Coeffs c = random_coeffs(order, rng);
    const CoeffsRgb p = project_latlong(map_of(c, 1024, 512), order);
    const double err = (p.col(0) - c).cwiseAbs().maxCoeff() / c.cwiseAbs().maxCoeff();
    std::printf("lat-long 1024x512 projection, order %d: max relative coefficient error %.2e\n",
                order, err);
    EXPECT_LT(err, tolerance) << "order " << order;
    EXPECT_EQ(p.col(1), p.col(0));
  }
}

TEST(ShProjection, ConstantMapProjectsExactly) {
  const CoeffsRgb p = project_latlong(constant_environment(64, 32, Vec3(1, 2, 3)), 4);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p(0, c), (c + 1) * std::sqrt(4 * kPi), 1e-12);
  // Bands ≥ 1 of a constant: exactly 0 for m ≠ 0 and odd l (symmetry), O(1/height²) otherwise
  // (measured 8.3e-3 at 64 × 32 in the channel of radiance 3, whose DC term is 10.6).
  EXPECT_LT(p.bottomRows(15).cwiseAbs().maxCoeff(), 9e-3);
}

// A map smaller than 8n x 4n is projected at that resolution (each texel split): a 1x1, 3x1 or
// 1x3 constant map, one point per texel, had band-2 terms as large as its DC term (negative
// relit images).
TEST(ShProjection, TinyConstantMapsProjectToTheConstant) {
  const int order = 8;
  for (const auto& [w, h] : {std::pair{1, 1}, std::pair{3, 1}, std::pair{1, 3}, std::pair{2, 2}}) {
    const CoeffsRgb p = project_latlong(constant_environment(w, h, Vec3(1, 2, 3)), order);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p(0, c), (c + 1) * std::sqrt(4 * kPi), 1e-9) << w << "x" << h;
    const double rest = p.bottomRows(p.rows() - 1).cwiseAbs().maxCoeff();
    std::printf("%dx%d constant map, order %d: largest band >= 1 term %.2e (DC %.2f)\n", w, h, order, rest, p(0, 2));
    EXPECT_LT(rest, 1e-2 * p(0, 2)) << w << "x" << h;
  }
}

TEST(ShProjection, LatLongDirectionIsEnvironmentRadiancesInverse) {
  // Every texel's own value comes back from Environment::radiance at its centre, with a rotation.
  const int width = 64, height = 32;
  Environment env;
  env.image = Image(width, height, {"R", "G", "B"});
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int c = 0; c < 3; ++c) env.image.at(x, y, c) = static_cast<float>(x + width * y + c);
  env.rotation = 0.7f;
  env.intensity = 2;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d d =
          latlong_direction((x + 0.5) / width, (y + 0.5) / height, env.rotation);
      const Vec3 l = env.radiance(Vec3(static_cast<float>(d.x()), static_cast<float>(d.y()),
                                       static_cast<float>(d.z())));
      ASSERT_EQ(l.x, 2.0f * static_cast<float>(x + width * y)) << x << ", " << y;
      ASSERT_EQ(l.z, 2.0f * static_cast<float>(x + width * y + 2)) << x << ", " << y;
    }
  // u = 0 at −Z, increasing towards +X, v = 0 at +Y.
  EXPECT_NEAR((latlong_direction(0, 0.5) - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-15);
  EXPECT_NEAR((latlong_direction(0.25, 0.5) - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((latlong_direction(0.3, 0) - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-15);
}

TEST(ShProjection, AgreesWithEnvironmentRadianceOnAnAsymmetricMap) {
  // A smooth map with no mirror symmetry (a different pattern per channel, band ≤ 2), read by
  // Environment::radiance (nearest texel, its rotation and intensity) at random directions and
  // reconstructed from project_latlong (same rotation) and from the rotation-0 coefficients
  // rotated by environment_rotation. A flipped azimuth, a shifted u origin or a rotation of the
  // wrong sign is off by ~0.5; the nearest-texel lookup alone by 7.1e-3 (measured) at 512 × 256.
  auto pattern = [](const Eigen::Vector3d& w) {
    return Vec3(static_cast<float>(1 + 0.5 * w.x() + 0.3 * w.z() - 0.2 * w.x() * w.z()),
                static_cast<float>(1 + 0.4 * w.x() * w.y() - 0.3 * w.z()),
                static_cast<float>(1 + 0.6 * w.y() + 0.2 * w.x()));
  };
  Environment env;
  env.image = latlong_from_function(512, 256, pattern);
  env.rotation = 1.1f;
  env.intensity = 1.5f;
  const CoeffsRgb direct = project_latlong(env.image, 3, env.rotation) * env.intensity;
  const CoeffsRgb rotated =
      Rotation(environment_rotation(env.rotation), 3).apply(project_latlong(env.image, 3)) *
      env.intensity;
  Rng rng(4, 0);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d d = random_direction(rng);
    const Vec3 l = env.radiance(Vec3(static_cast<float>(d.x()), static_cast<float>(d.y()),
                                     static_cast<float>(d.z())));
    const Eigen::Vector3d expected(l.x, l.y, l.z);
    worst = std::max(worst, (reconstruct(direct, d) - expected).cwiseAbs().maxCoeff());
    worst = std::max(worst, (reconstruct(rotated, d) - expected).cwiseAbs().maxCoeff());
  }
  std::printf("projection vs Environment::radiance: max abs error %.2e (values ~1.5)\n", worst);
  EXPECT_LT(worst, 0.01);
}

// Rotation --------------------------------------------------------------------------------

TEST(ShRotation, RotatedCoefficientsEvaluateToTheRotatedFunction) {
  // f_R(ω) = f(Rᵀω), point by point, orders 2 … 12, random axes and angles.
  // Measured max |error| 2.1e-14 (coefficients in [−1, 1]).
  Rng rng(5, 0);
  double worst = 0;
  for (int order = 2; order <= 12; ++order) {
    const Eigen::Matrix3d r = random_rotation(rng);
    const Coeffs c = random_coeffs(order, rng);
    const Coeffs rc = Rotation(r, order).apply(c);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d d = random_direction(rng);
      worst = std::max(worst, std::abs(reconstruct(rc, d) - reconstruct(c, r.transpose() * d)));
    }
  }
  std::printf("rotated coefficients vs rotated function, orders 2-12: max abs error %.2e\n", worst);
  EXPECT_LT(worst, 1e-13);
}

TEST(ShRotation, MatchesReprojectionOfTheRotatedFunction) {
  // Rotating the coefficients equals projecting the rotated function (exact quadrature): 90°
  // about each axis and random rotations, orders up to 10. Measured max error 2.4e-14 relative
  // to the largest coefficient.
  Rng rng(6, 0);
  std::vector<Eigen::Matrix3d> rotations = {axis_rotation(0, kPi / 2), axis_rotation(1, kPi / 2),
                                            axis_rotation(2, kPi / 2)};
  for (int i = 0; i < 4; ++i) rotations.push_back(random_rotation(rng));
  double worst = 0;
  for (int order : {2, 3, 5, 8, 10}) {
    const SphereQuadrature q = gauss_sphere_quadrature(2 * (order - 1));
    for (const Eigen::Matrix3d& r : rotations) {
      const Coeffs c = random_coeffs(order, rng);
      const Coeffs reprojected = project_function(
          [&](const Eigen::Vector3d& w) { return reconstruct(c, r.transpose() * w); }, order, q);
      const Coeffs rotated = Rotation(r, order).apply(c);
      worst = std::max(worst, (rotated - reprojected).cwiseAbs().maxCoeff() /
                                  c.cwiseAbs().maxCoeff());
    }
  }
  std::printf("rotation vs re-projection (orders 2-10): max relative error %.2e\n", worst);
  EXPECT_LT(worst, 1e-13);
}

TEST(ShRotation, MatchesReprojectionOfARotatedLatLongMap) {
  // The same through the lat-long path: a band-limited map sampled rotated, projected at
  // 1024 × 512. Measured max error 1.6e-5, 1.5e-5, 3.0e-5 (about x, y, z) of the largest
  // coefficient at order 8: the projection's own error (LatLongProjectionRecovers…).
  Rng rng(7, 0);
  const int order = 8;
  const Coeffs c = random_coeffs(order, rng);
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Matrix3d r = axis_rotation(axis, kPi / 2);
    const Image map = latlong_from_function(1024, 512, [&](const Eigen::Vector3d& w) {
      return Vec3(static_cast<float>(reconstruct(c, r.transpose() * w)));
    });
    const Coeffs reprojected = project_latlong(map, order).col(0);
    const Coeffs rotated = Rotation(r, order).apply(c);
    const double err = (rotated - reprojected).cwiseAbs().maxCoeff() / c.cwiseAbs().maxCoeff();
    std::printf("rotation 90 deg about axis %d vs lat-long re-projection, order 8: %.2e\n", axis,
                err);
    EXPECT_LT(err, 4e-5) << "axis " << axis;
  }
}

TEST(ShRotation, ComposesInvertsAndIsOrthogonal) {
  Rng rng(8, 0);
  const int order = 10, count = coefficient_count(order);
  const Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(count, count);
  for (int i = 0; i < 5; ++i) {
    const Eigen::Matrix3d a = random_rotation(rng), b = random_rotation(rng);
    const Eigen::MatrixXd ma = Rotation(a, order).matrix(), mb = Rotation(b, order).matrix();
    EXPECT_LT((Rotation(a * b, order).matrix() - ma * mb).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((Rotation(a.transpose(), order).matrix() * ma - identity).cwiseAbs().maxCoeff(),
              1e-12);
    EXPECT_LT((ma.transpose() * ma - identity).cwiseAbs().maxCoeff(), 1e-12);
  }
  const Eigen::MatrixXd unit = Rotation(Eigen::Matrix3d::Identity(), order).matrix();
  EXPECT_LT((unit - identity).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(ShRotation, PreservesEachBandsEnergy) {
  Rng rng(9, 0);
  const int order = 10;
  const Coeffs c = random_coeffs(order, rng);
  const Coeffs rc = Rotation(random_rotation(rng), order).apply(c);
  for (int l = 0; l < order; ++l)
    EXPECT_NEAR(rc.segment(l * l, 2 * l + 1).norm(), c.segment(l * l, 2 * l + 1).norm(), 1e-12)
        << "band " << l;
}

TEST(ShRotation, RotatesManyVectorsAndLowerOrders) {
  Rng rng(10, 0);
  const Eigen::Matrix3d r = random_rotation(rng);
  const Rotation rotation(r, 8);
  Eigen::MatrixXd many(coefficient_count(5), 6);
  for (int k = 0; k < 6; ++k) many.col(k) = random_coeffs(5, rng);
  const Eigen::MatrixXd rotated = rotation.apply(many);
  for (int k = 0; k < 6; ++k)
    EXPECT_LT((rotated.col(k) - Rotation(r, 5).apply(Coeffs(many.col(k)))).cwiseAbs().maxCoeff(),
              1e-14);
  EXPECT_THROW(Rotation(r, 4).apply(many), Error);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(0, 0) = -1;
  EXPECT_THROW(Rotation(reflection, 3), Error);
}

TEST(ShRotation, EnvironmentRotationShiftsTheMapsAzimuth) {
  // A rotation by a whole number of texels is a pure shift of the texels: exact to rounding.
  Rng rng(11, 0);
  const Image map = map_of(random_coeffs(6, rng), 128, 64);
  const double r = 2 * kPi * 13 / 128;
  const CoeffsRgb shifted = project_latlong(map, 6, r);
  const CoeffsRgb rotated = Rotation(environment_rotation(r), 6).apply(project_latlong(map, 6));
  EXPECT_LT((shifted - rotated).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ShKnownEnvironments, DiscEqualsItsSupersampledDefinition) {
  // disc_environment sub-samples only the texels its edge may cross: the same image as
  // sub-sampling every texel.
  const Eigen::Vector3d centre(0.2, -0.9, 0.3);
  const double radius = 12 * kPi / 180;
  const Image fast = disc_environment(128, 64, centre, radius, Vec3(5, 6, 7), Vec3(1, 0, 0.5f), 8);
  const Image full = latlong_from_function(128, 64, [&](const Eigen::Vector3d& w) {
    return w.dot(centre.normalized()) >= std::cos(radius) ? Vec3(5, 6, 7) : Vec3(1, 0, 0.5f);
  }, 8);
  ASSERT_EQ(fast.data.size(), full.data.size());
  for (size_t i = 0; i < fast.data.size(); ++i) ASSERT_FLOAT_EQ(fast.data[i], full.data[i]) << i;
  // A pole inside the disc and one outside: rows of a single value.
  const Image polar = disc_environment(64, 32, Eigen::Vector3d(0, 1, 0), 0.3, Vec3(2), Vec3(0));
  EXPECT_EQ(polar.at(17, 0, 1), 2.0f);
  EXPECT_EQ(polar.at(5, 31, 1), 0.0f);
}

// Windowing -------------------------------------------------------------------------------

TEST(ShWindow, FactorsAreTheStatedOnes) {
  const Eigen::VectorXd none = window_factors(Window::None, 5);
  const Eigen::VectorXd hann = window_factors(Window::Hann, 5);
  const Eigen::VectorXd lanczos = window_factors(Window::Lanczos, 5);
  EXPECT_EQ(none, Eigen::VectorXd::Ones(5));
  EXPECT_DOUBLE_EQ(hann(0), 1);
  EXPECT_NEAR(hann(2), 0.5 * (1 + std::cos(kPi * 0.4)), 1e-15);
  EXPECT_DOUBLE_EQ(lanczos(0), 1);
  EXPECT_NEAR(lanczos(3), std::sin(kPi * 0.6) / (kPi * 0.6), 1e-15);
  for (int l = 1; l < 5; ++l) {
    EXPECT_LT(hann(l), hann(l - 1));
    EXPECT_LT(lanczos(l), lanczos(l - 1));
    EXPECT_GT(hann(l), 0);
  }
  EXPECT_GT(window_factors(Window::Hann, 5, 10)(4), hann(4));  // wider: smooths less
}

TEST(ShWindow, HannAndLanczosReduceTheRingingOfASharpDisc) {
  // A 15° disc of radiance 1 on black, order 10: the reconstruction's most negative value over
  // the sphere. Measured: none −0.0831, Lanczos −0.0107, Hann −0.0065; the windows keep the DC
  // term (the mean) unchanged.
  const Image disc = disc_environment(256, 128, Eigen::Vector3d(0.3, 0.8, -0.5),
                                      15 * kPi / 180, Vec3(1));
  const CoeffsRgb raw = project_latlong(disc, 10);
  const std::vector<Eigen::Vector3d> dirs = fibonacci_directions(20000);
  auto most_negative = [&](const CoeffsRgb& c) {
    double lowest = 0;
    for (const auto& d : dirs) lowest = std::min(lowest, reconstruct(c, d)(0));
    return lowest;
  };
  const double none = most_negative(raw);
  double windowed[2];
  const Window windows[2] = {Window::Hann, Window::Lanczos};
  for (int i = 0; i < 2; ++i) {
    CoeffsRgb c = raw;
    apply_window(windows[i], c);
    EXPECT_EQ(c(0, 0), raw(0, 0));
    windowed[i] = most_negative(c);
  }
  std::printf("disc ringing, order 10: most negative none %.4f, Hann %.4f, Lanczos %.4f\n", none,
              windowed[0], windowed[1]);
  EXPECT_LT(none, -0.075);
  EXPECT_GT(windowed[0], 0.1 * none);
  EXPECT_GT(windowed[1], 0.15 * none);
}

// Products --------------------------------------------------------------------------------

TEST(ShProduct, IsExactForBandLimitedFactors) {
  // The product of orders 4 and 5 lies in order 8: its projection evaluates to a·b everywhere.
  Rng rng(12, 0);
  const Coeffs a = random_coeffs(4, rng), b = random_coeffs(5, rng);
  const Coeffs ab = product(a, b, 8);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d d = random_direction(rng);
    EXPECT_NEAR(reconstruct(ab, d), reconstruct(a, d) * reconstruct(b, d), 1e-12);
  }
  // Truncated products: symmetric in a and b, and ∫ a b c the same in any grouping.
  const Coeffs c = random_coeffs(3, rng);
  EXPECT_LT((product(a, b, 3) - product(b, a, 3)).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_NEAR(product(a, b, 3).dot(c), product(b, c, 4).dot(a), 1e-12);
  // The constant 1 (Y_00 = 1/√(4π)) is the identity.
  Coeffs one = Coeffs::Zero(1);
  one(0) = std::sqrt(4 * kPi);
  EXPECT_LT((product(one, b, 5) - b).cwiseAbs().maxCoeff(), 1e-13);
  // (Y_10)² = (3/4π) z² = 1/√(4π) Y_00 + (1/√(5π)) Y_20.
  Coeffs y10 = Coeffs::Zero(4);
  y10(index(1, 0)) = 1;
  const Coeffs sq = product(y10, y10, 3);
  EXPECT_NEAR(sq(0), 1 / std::sqrt(4 * kPi), 1e-14);
  EXPECT_NEAR(sq(index(2, 0)), 1 / std::sqrt(5 * kPi), 1e-14);
  EXPECT_NEAR(sq.norm(), std::hypot(sq(0), sq(index(2, 0))), 1e-14);
}

// Irradiance ------------------------------------------------------------------------------

TEST(ShIrradiance, ClampedCosineBandsAreRamamoorthiHanrahans) {
  EXPECT_DOUBLE_EQ(clamped_cosine_band(0), kPi);
  EXPECT_DOUBLE_EQ(clamped_cosine_band(1), 2 * kPi / 3);
  EXPECT_DOUBLE_EQ(clamped_cosine_band(2), kPi / 4);
  EXPECT_EQ(clamped_cosine_band(3), 0);
  EXPECT_NEAR(clamped_cosine_band(4), -kPi / 24, 1e-15);
  // Funk–Hecke: Â_l = √(4π/(2l+1)) · 2π ∫₀¹ z Y_l0(z) dz, here by the midpoint rule in z.
  const int steps = 100000;
  Eigen::VectorXd integral = Eigen::VectorXd::Zero(coefficient_count(9));
  for (int i = 0; i < steps; ++i) {
    const double z = (i + 0.5) / steps;
    const Eigen::Vector3d w(std::sqrt(1 - z * z), 0, z);
    integral += (2 * kPi * z / steps) * evaluate_basis(9, w);
  }
  for (int l = 0; l < 9; ++l)
    EXPECT_NEAR(clamped_cosine_band(l), std::sqrt(4 * kPi / (2 * l + 1)) * integral(index(l, 0)),
                1e-8)
        << "band " << l;
}

TEST(ShIrradiance, ConstantEnvironmentGivesPiL) {
  const Vec3 l(0.5f, 1.0f, 2.0f);
  const Image map = constant_environment(128, 64, l);
  const CoeffsRgb e = irradiance_coefficients(map);
  const std::vector<Eigen::Vector3d> normals = fibonacci_directions(200);
  const std::vector<Eigen::Vector3d> brute = irradiance_brute_force(map, normals);
  double worst_sh = 0, worst_brute = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    const Eigen::Vector3d expected = kPi * Eigen::Vector3d(l.x, l.y, l.z);
    worst_sh = std::max(worst_sh, ((irradiance(e, normals[i]) - expected).array() /
                                   expected.array()).abs().maxCoeff());
    worst_brute = std::max(worst_brute,
                           ((brute[i] - expected).array() / expected.array()).abs().maxCoeff());
  }
  std::printf("constant environment, 128x64: max relative error 9-term %.2e, brute force %.2e\n",
              worst_sh, worst_brute);
  // Measured 1.2e-4 (9-term) and 1.5e-4 (brute force); the issue asks for 0.5 %.
  EXPECT_LT(worst_sh, 2e-4);
  EXPECT_LT(worst_brute, 2e-4);
}

TEST(ShIrradiance, SkyGradientMatchesItsClosedForm) {
  // Linear in y, so bands 0–1 only and the 9 terms are exact:
  // E = π (t + b)/2 + (2π/3)(t − b)/2 n_y.
  const Vec3 bottom(0.1f, 0.2f, 0.3f), top(1.0f, 2.0f, 3.0f);
  const Image map = sky_gradient_environment(256, 128, bottom, top);
  const CoeffsRgb e = irradiance_coefficients(map);
  const std::vector<Eigen::Vector3d> normals = fibonacci_directions(300);
  const std::vector<Eigen::Vector3d> brute = irradiance_brute_force(map, normals);
  double worst_sh = 0, worst_brute = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    Eigen::Vector3d expected;
    for (int c = 0; c < 3; ++c)
      expected(c) = kPi * (top[c] + bottom[c]) / 2 + 2 * kPi / 3 * (top[c] - bottom[c]) / 2 *
                                                          normals[i].y();
    worst_sh = std::max(worst_sh, ((irradiance(e, normals[i]) - expected).array() /
                                   expected.array()).abs().maxCoeff());
    worst_brute = std::max(worst_brute,
                           ((brute[i] - expected).array() / expected.array()).abs().maxCoeff());
  }
  std::printf("sky gradient, 256x128: max relative error 9-term %.2e, brute force %.2e\n",
              worst_sh, worst_brute);
  // Measured 9.7e-5 (9-term) and 1.0e-4 (brute force).
  EXPECT_LT(worst_sh, 1.5e-4);
  EXPECT_LT(worst_brute, 1.5e-4);
}

TEST(ShIrradiance, CosineLobeEnvironmentMatchesItsClosedForm) {
  // L(ω) = max(0, a·ω): E(n) = (2/3)((π − γ) cos γ + sin γ), γ the angle between n and a.
  const Eigen::Vector3d a = Eigen::Vector3d(0.2, 0.9, -0.4).normalized();
  const Image map = latlong_from_function(512, 256, [&](const Eigen::Vector3d& w) {
    return Vec3(static_cast<float>(std::max(0.0, a.dot(w))));
  }, 4);
  const CoeffsRgb e = irradiance_coefficients(map);
  const std::vector<Eigen::Vector3d> normals = fibonacci_directions(300);
  const std::vector<Eigen::Vector3d> brute = irradiance_brute_force(map, normals);
  double worst_sh = 0, worst_brute = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    const double g = std::acos(std::clamp(a.dot(normals[i]), -1.0, 1.0));
    const double expected = 2.0 / 3 * ((kPi - g) * std::cos(g) + std::sin(g));
    if (expected < 0.1) continue;  // relative error is meaningless near the dark side
    worst_sh = std::max(worst_sh, std::abs(irradiance(e, normals[i])(0) - expected) / expected);
    worst_brute = std::max(worst_brute, std::abs(brute[i](0) - expected) / expected);
  }
  std::printf("cosine lobe, 512x256: max relative error 9-term %.2e, brute force %.2e\n",
              worst_sh, worst_brute);
  // Measured 7.0e-5 (brute force) and 5.0 % (9-term: the lobe's bands ≥ 4, largest where E is
  // small; at n = a the missing bands are Σ Â_l²(2l+1)/4π ≈ 0.8 % of E).
  EXPECT_LT(worst_brute, 1e-4);
  EXPECT_LT(worst_sh, 0.055);
}

TEST(ShIrradiance, DiscBruteForceMatchesItsClosedForm) {
  // A 10° disc seen whole (n·c ≥ cos 80°): E = π sin²(10°) (n·c) L.
  const Eigen::Vector3d centre = Eigen::Vector3d(-0.4, 0.7, 0.6).normalized();
  const double radius = 10 * kPi / 180;
  const Image map = disc_environment(1024, 512, centre, radius, Vec3(50));
  Rng rng(13, 0);
  std::vector<Eigen::Vector3d> normals;
  while (normals.size() < 100) {
    const Eigen::Vector3d n = random_direction(rng);
    if (n.dot(centre) > std::cos(kPi / 2 - radius) + 0.05) normals.push_back(n);
  }
  const std::vector<Eigen::Vector3d> brute = irradiance_brute_force(map, normals);
  double worst = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    const double expected = kPi * std::pow(std::sin(radius), 2) * normals[i].dot(centre) * 50;
    worst = std::max(worst, std::abs(brute[i](0) - expected) / expected);
  }
  std::printf("disc 10 deg, 1024x512: brute force max relative error %.2e\n", worst);
  EXPECT_LT(worst, 1e-4);  // measured 4.2e-5
}

// The 9-term irradiance of a sky against brute force over 2000 normals at 512 × 256: a blue sky
// brightening to the zenith over a ground of albedo ~0.2 that it lights, plus `sun(cosine of the
// angle to the sun)`, the sun 35° above the horizon. Errors in luminance: relative to each
// normal's irradiance (mean and largest), and the largest relative to the mean irradiance over
// all normals.
struct IrradianceError {
  double mean, max, max_of_mean;
};
IrradianceError map_irradiance_error(const Image& map);
IrradianceError sky_irradiance_error(const std::function<float(double)>& sun) {
  const Eigen::Vector3d sun_dir = Eigen::Vector3d(0.5, std::sin(35 * kPi / 180), -0.6).normalized();
  const Image map = latlong_from_function(512, 256, [&](const Eigen::Vector3d& w) {
    const Vec3 sky = w.y() < 0 ? Vec3(0.25f, 0.22f, 0.2f)
                               : Vec3(0.6f, 0.8f, 1.2f) * static_cast<float>(1 - w.y()) +
                                     Vec3(0.3f, 0.5f, 1.0f) * static_cast<float>(w.y());
    return sky + Vec3(1.0f, 0.95f, 0.88f) * sun(w.dot(sun_dir));
  }, 4);
  return map_irradiance_error(map);
}

IrradianceError map_irradiance_error(const Image& map) {
  const CoeffsRgb e = irradiance_coefficients(map);
  const std::vector<Eigen::Vector3d> normals = fibonacci_directions(2000);
  const std::vector<Eigen::Vector3d> brute = irradiance_brute_force(map, normals);
  auto lum = [](const Eigen::Vector3d& c) { return 0.2126 * c(0) + 0.7152 * c(1) + 0.0722 * c(2); };
  double sum = 0, worst = 0, worst_abs = 0, sum_e = 0;
  for (size_t i = 0; i < normals.size(); ++i) {
    const double err = std::abs(lum(irradiance(e, normals[i])) - lum(brute[i]));
    sum += err / lum(brute[i]);
    worst = std::max(worst, err / lum(brute[i]));
    worst_abs = std::max(worst_abs, err);
    sum_e += lum(brute[i]);
  }
  const double n = static_cast<double>(normals.size());
  return {sum / n, worst, worst_abs / (sum_e / n)};
}

TEST(ShIrradiance, NineTermsAgainstBruteForceOnAHazySky) {
  // A smooth glow around the sun, radiance 6 cos¹⁶ (half width 17°): a low-frequency map.
  // Measured: mean 2.19 %, max 8.50 %, max 4.52 % of the mean irradiance (the largest relative
  // errors face the ground, away from the glow).
  const IrradianceError err = sky_irradiance_error(
      [](double c) { return c > 0 ? 6 * static_cast<float>(std::pow(c, 16)) : 0.0f; });
  std::printf("hazy sky, 9-term vs brute force: mean %.2f %%, max %.2f %%, max %.2f %% of mean E\n",
              100 * err.mean, 100 * err.max, 100 * err.max_of_mean);
  EXPECT_LT(err.mean, 0.024);
  EXPECT_LT(err.max, 0.09);
  EXPECT_LT(err.max_of_mean, 0.05);
}

TEST(ShIrradiance, NineTermsAgainstBruteForceOnAClearSkyWithASun) {
  // A 3° sun disc of radiance 400 (irradiance π sin²3° · 400 = 3.4 facing it): the clamped cosine's
  // bands ≥ 4 matter, most on the side facing away from the sun, where the brute-force
  // irradiance is only the ground's and the sky's. Measured: mean 6.47 %, max 30.65 %, max
  // 12.57 % of the mean irradiance: the 9 terms are a preview for such maps.
  const double cos_radius = std::cos(3 * kPi / 180);
  const IrradianceError err =
      sky_irradiance_error([&](double c) { return c >= cos_radius ? 400.0f : 0.0f; });
  std::printf("clear sky + sun, 9-term vs brute force: mean %.2f %%, max %.2f %%, max %.2f %% of "
              "mean E\n", 100 * err.mean, 100 * err.max, 100 * err.max_of_mean);
  EXPECT_LT(err.mean, 0.07);
  EXPECT_LT(err.max, 0.33);
  EXPECT_LT(err.max_of_mean, 0.135);
}

// Ramamoorthi & Hanrahan's 9 terms against brute force on real HDR maps: the CC0 lat-long maps
// of Debian's blender-data (scripts/bootstrap.sh installs it; skipped without it), at their
// own resolution, luminance, 2000 normals. Measured (mean / max / max as a share of the mean
// irradiance) in kRealMaps; each bound is 10 % above its measured value.
struct RealMap {
  const char* name;
  double mean, max, max_of_mean;  // measured
};
// These maps hold small bright sources (windows, lamps, a low sun): bands 3 and up of the
// clamped cosine matter, most for normals facing away from them (the large relative maxima are
// dim normals: see the share of the mean). Ramamoorthi & Hanrahan's ≈ 1 % was on light probes
// whose irradiance is smoother; only sunset comes near it here.
constexpr RealMap kRealMaps[] = {
    {"interior", 0.0496, 0.4612, 0.1245}, {"courtyard", 0.0471, 0.3445, 0.0952}, {"sunset", 0.0159, 0.1462, 0.0358},
    {"city", 0.0671, 0.2889, 0.1127},     {"forest", 0.0502, 0.4360, 0.0902},    {"night", 0.0592, 3.6494, 0.1730},
    {"studio", 0.0868, 0.6436, 0.2359},   {"sunrise", 0.2638, 2.1361, 0.2431}};
class ShIrradianceRealMaps : public ::testing::TestWithParam<RealMap> {};
TEST_P(ShIrradianceRealMaps, NineTermsAgainstBruteForce) {
  const std::string path = std::string("/usr/share/blender/datafiles/studiolights/world/") + GetParam().name + ".exr";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not installed (blender-data)";
  const Image map = read_exr(path);
  const IrradianceError err = map_irradiance_error(map);
  std::printf("%s (%dx%d), 9-term vs brute force: mean %.2f %%, max %.2f %%, max %.2f %% of mean E\n",
              GetParam().name, map.width, map.height, 100 * err.mean, 100 * err.max, 100 * err.max_of_mean);
  EXPECT_LT(err.mean, GetParam().mean * 1.1 + 1e-4);
  EXPECT_LT(err.max, GetParam().max * 1.1 + 1e-4);
  EXPECT_LT(err.max_of_mean, GetParam().max_of_mean * 1.1 + 1e-4);
}
INSTANTIATE_TEST_SUITE_P(Blender, ShIrradianceRealMaps, ::testing::ValuesIn(kRealMaps),
                         [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace relight::sh
