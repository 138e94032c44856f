#include "sh/sh.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/error.h"

namespace relight::sh {

namespace {

constexpr double kPi = std::numbers::pi;

void check_order(int order, const char* what) {
  if (order < 1 || order > kMaxOrder)
    fail("", what, "SH order " + std::to_string(order) + " is not in 1 … " +
                       std::to_string(kMaxOrder));
}

}  // namespace

int order_of(Eigen::Index count) {
  const auto n = static_cast<Eigen::Index>(std::llround(std::sqrt(static_cast<double>(count))));
  if (count <= 0 || n * n != count)
    fail("", "sh", std::to_string(count) + " coefficients are not n² for any order n");
  return static_cast<int>(n);
}

// Basis values -------------------------------------------------------------------------------

void evaluate_basis(int order, const Eigen::Vector3d& dir, double* out) {
  RELIGHT_ASSERT(order >= 1 && order <= kMaxOrder);
  const double x = dir.x(), y = dir.y(), z = dir.z();
  // Q_l^m = K̄_lm P_l^m(z) / sin^m θ with K̄_lm = √((2l+1)/(4π) (l−m)!/(l+m)!), so that
  // Y_lm = √2 Q_l^m Re (x + iy)^m and Y_l,−m = √2 Q_l^m Im (x + iy)^m: no division by sin θ.
  // Q_m^m = √((2m+1)/(2m)) Q_{m−1}^{m−1}, Q_{m+1}^m = √(2m+3) z Q_m^m, and for l ≥ m + 2
  // Q_l^m = a (z Q_{l−1}^m − b Q_{l−2}^m), a = √((4l²−1)/(l²−m²)), b = √(((l−1)²−m²)/(4(l−1)²−1)).
  double q_mm = std::sqrt(1 / (4 * kPi));
  double re = 1, im = 0;  // (x + iy)^m
  for (int m = 0; m < order; ++m) {
    if (m > 0) {
      q_mm *= std::sqrt((2.0 * m + 1) / (2.0 * m));
      const double re_next = re * x - im * y;
      im = re * y + im * x;
      re = re_next;
    }
    const double cos_part = m == 0 ? 1 : std::numbers::sqrt2 * re;
    const double sin_part = std::numbers::sqrt2 * im;
    auto store = [&](int l, double q) {
      out[index(l, m)] = q * cos_part;
      if (m > 0) out[index(l, -m)] = q * sin_part;
    };
    store(m, q_mm);
    if (m + 1 >= order) continue;
    double q_prev = q_mm, q = std::sqrt(2.0 * m + 3) * z * q_mm;
    store(m + 1, q);
    for (int l = m + 2; l < order; ++l) {
      const double l2 = static_cast<double>(l) * l, m2 = static_cast<double>(m) * m;
      const double a = std::sqrt((4 * l2 - 1) / (l2 - m2));
      const double b = std::sqrt(((l - 1.0) * (l - 1.0) - m2) / (4 * (l - 1.0) * (l - 1.0) - 1));
      const double q_next = a * (z * q - b * q_prev);
      q_prev = q;
      q = q_next;
      store(l, q);
    }
  }
}

Eigen::VectorXd evaluate_basis(int order, const Eigen::Vector3d& dir) {
  check_order(order, "evaluate_basis");
  Eigen::VectorXd out(coefficient_count(order));
  evaluate_basis(order, dir, out.data());
  return out;
}

double reconstruct(const Coeffs& coeffs, const Eigen::Vector3d& dir) {
  return evaluate_basis(order_of(coeffs.rows()), dir).dot(coeffs);
}

Eigen::Vector3d reconstruct(const CoeffsRgb& coeffs, const Eigen::Vector3d& dir) {
  return coeffs.transpose() * evaluate_basis(order_of(coeffs.rows()), dir);
}

// Quadrature on the sphere ------------------------------------------------------------------

SphereQuadrature gauss_sphere_quadrature(int degree) {
  if (degree < 0) fail("", "sh", "quadrature degree must be ≥ 0");
  // n Gauss–Legendre nodes integrate degree 2n − 1 in z; m equally spaced φ integrate
  // e^{ikφ} for |k| < m.
  const int n = degree / 2 + 1, m = degree + 1;
  Eigen::MatrixXd jacobi = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) {
    const double beta = k / std::sqrt(4.0 * k * k - 1);
    jacobi(k, k - 1) = jacobi(k - 1, k) = beta;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(jacobi);
  SphereQuadrature q;
  q.directions.reserve(static_cast<size_t>(n) * m);
  q.weights.reserve(static_cast<size_t>(n) * m);
  for (int j = 0; j < n; ++j) {
    const double z = solver.eigenvalues()(j);
    const double w = 2 * solver.eigenvectors()(0, j) * solver.eigenvectors()(0, j);
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    for (int k = 0; k < m; ++k) {
      const double phi = 2 * kPi * (k + 0.5) / m;
      q.directions.emplace_back(s * std::cos(phi), s * std::sin(phi), z);
      q.weights.push_back(w * 2 * kPi / m);
    }
  }
  return q;
}

Coeffs project_function(const std::function<double(const Eigen::Vector3d&)>& f, int order,
                        const SphereQuadrature& quadrature) {
  check_order(order, "project_function");
  Coeffs out = Coeffs::Zero(coefficient_count(order));
  Eigen::VectorXd basis(coefficient_count(order));
  for (size_t i = 0; i < quadrature.directions.size(); ++i) {
    evaluate_basis(order, quadrature.directions[i], basis.data());
    out += (f(quadrature.directions[i]) * quadrature.weights[i]) * basis;
  }
  return out;
}

// Lat-long maps -------------------------------------------------------------------------------

Eigen::Vector3d latlong_direction(double u, double v, double rotation) {
  const double theta = kPi * v, phi = 2 * kPi * u + rotation;
  const double s = std::sin(theta);
  return {s * std::sin(phi), std::cos(theta), -s * std::cos(phi)};
}

double latlong_texel_solid_angle(int y, int width, int height) {
  const double theta0 = kPi * y / height, theta1 = kPi * (y + 1) / height;
  return 2 * kPi / width * (std::cos(theta0) - std::cos(theta1));
}

CoeffsRgb project_latlong(const Image& map, int order, double rotation) {
  check_order(order, "project_latlong");
  if (map.width <= 0 || map.height <= 0 || map.nc() < 3)
    fail("", "environment", "a lat-long map needs a size and 3 channels (R, G, B)");
  const int count = coefficient_count(order);
  CoeffsRgb out = CoeffsRgb::Zero(count, 3);
  Eigen::VectorXd basis(count);
  // One point per texel (its centre, its exact solid angle) where the map has at least 8n x 4n
  // texels; a smaller map's texels are split into sx x sy sub-texels of that much resolution:
  // one point for a 1x1 map, on the equator, gave a 1x1 constant map band 2, 4, ... terms as
  // large as its DC term, and negative relit images.
  const int sx = std::max(1, (8 * order + map.width - 1) / map.width);
  const int sy = std::max(1, (4 * order + map.height - 1) / map.height);
  const int w = map.width * sx, h = map.height * sy;
  for (int y = 0; y < h; ++y) {
    const double d_omega = latlong_texel_solid_angle(y, w, h);
    const double v = (y + 0.5) / h;
    for (int x = 0; x < w; ++x) {
      evaluate_basis(order, latlong_direction((x + 0.5) / w, v, rotation), basis.data());
      const int tx = x / sx, ty = y / sy;
      const Eigen::RowVector3d radiance(map.at(tx, ty, 0), map.at(tx, ty, 1), map.at(tx, ty, 2));
      out.noalias() += basis * (radiance * d_omega);
    }
  }
  return out;
}

Eigen::Matrix3d environment_rotation(double rotation) {
  // Environment::radiance reads the map at azimuth φ − rotation: f_r(ω) = f_0(R_y(rotation) ω),
  // which is f_0(Rᵀω) for R = R_y(−rotation).
  const double c = std::cos(rotation), s = std::sin(rotation);
  Eigen::Matrix3d r;
  r << c, 0, -s,  //
      0, 1, 0,    //
      s, 0, c;
  return r;
}

// Rotation ------------------------------------------------------------------------------------

namespace {

// A band's block indexed by m, m' ∈ −l … l.
struct Band {
  const Eigen::MatrixXd& block;
  int l;
  double operator()(int m, int n) const { return block(m + l, n + l); }
};

// Ivanic & Ruedenberg's P^l_{i,a,b} from band 1 (`r`) and band l − 1 (`prev`).
double p_term(int i, int l, int a, int b, const Band& r, const Band& prev) {
  if (b == l) return r(i, 1) * prev(a, l - 1) - r(i, -1) * prev(a, -l + 1);
  if (b == -l) return r(i, 1) * prev(a, -l + 1) + r(i, -1) * prev(a, l - 1);
  return r(i, 0) * prev(a, b);
}

// Band l from band 1 and band l − 1: R^l_{mn} = u U + v V + w W (their Tables 1 and 2, with the
// 1998 erratum's signs). A term whose factor is 0 is skipped: its P would read outside band l−1.
Eigen::MatrixXd next_band(const Band& r, const Band& prev, int l) {
  Eigen::MatrixXd out(2 * l + 1, 2 * l + 1);
  auto p = [&](int i, int a, int b) { return p_term(i, l, a, b, r, prev); };
  for (int m = -l; m <= l; ++m) {
    const int am = std::abs(m);
    const double d = m == 0 ? 1 : 0;
    for (int n = -l; n <= l; ++n) {
      const double denom = std::abs(n) < l ? static_cast<double>(l + n) * (l - n)
                                           : static_cast<double>(2 * l) * (2 * l - 1);
      const double u = std::sqrt(static_cast<double>(l + m) * (l - m) / denom);
      const double v =
          0.5 * std::sqrt((1 + d) * (l + am - 1) * (l + am) / denom) * (1 - 2 * d);
      const double w = -0.5 * std::sqrt(std::max(0.0, (l - am - 1.0) * (l - am) / denom)) * (1 - d);
      double value = 0;
      if (u != 0) value += u * p(0, m, n);
      if (v != 0) {
        double big_v;
        if (m == 0)
          big_v = p(1, 1, n) + p(-1, -1, n);
        else if (m > 0)
          big_v = p(1, m - 1, n) * std::sqrt(m == 1 ? 2.0 : 1.0) - (m == 1 ? 0 : p(-1, -m + 1, n));
        else
          big_v =
              (m == -1 ? 0 : p(1, m + 1, n)) + p(-1, -m - 1, n) * std::sqrt(m == -1 ? 2.0 : 1.0);
        value += v * big_v;
      }
      if (w != 0) {
        const double big_w =
            m > 0 ? p(1, m + 1, n) + p(-1, -m - 1, n) : p(1, m - 1, n) - p(-1, -m + 1, n);
        value += w * big_w;
      }
      out(m + l, n + l) = value;
    }
  }
  return out;
}

}  // namespace

Rotation::Rotation(const Eigen::Matrix3d& r, int order) {
  check_order(order, "Rotation");
  if (!(r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || r.determinant() < 0)
    fail("", "Rotation", "the matrix is not a rotation (orthonormal, determinant +1)");
  bands_.reserve(order);
  bands_.push_back(Eigen::MatrixXd::Ones(1, 1));
  if (order == 1) return;
  // Band 1 is the rotation itself in the basis order (y, z, x) of (Y_1,−1, Y_10, Y_11).
  constexpr int kAxis[3] = {1, 2, 0};
  Eigen::MatrixXd band1(3, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) band1(i, j) = r(kAxis[i], kAxis[j]);
  bands_.push_back(band1);
  const Band r1{bands_[1], 1};
  for (int l = 2; l < order; ++l) bands_.push_back(next_band(r1, Band{bands_[l - 1], l - 1}, l));
}

Eigen::MatrixXd Rotation::apply(const Eigen::Ref<const Eigen::MatrixXd>& coeffs) const {
  const int k = order_of(coeffs.rows());
  if (k > order())
    fail("", "Rotation", "order " + std::to_string(k) + " coefficients, rotation built for order " +
                             std::to_string(order()));
  Eigen::MatrixXd out(coeffs.rows(), coeffs.cols());
  for (int l = 0; l < k; ++l)
    out.middleRows(l * l, 2 * l + 1).noalias() = bands_[l] * coeffs.middleRows(l * l, 2 * l + 1);
  return out;
}

Eigen::MatrixXd Rotation::matrix() const {
  const int count = coefficient_count(order());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(count, count);
  for (int l = 0; l < order(); ++l) out.block(l * l, l * l, 2 * l + 1, 2 * l + 1) = bands_[l];
  return out;
}

// Windowing -----------------------------------------------------------------------------------

Eigen::VectorXd window_factors(Window window, int order, double width) {
  check_order(order, "window");
  const double w = width > 0 ? width : order;
  Eigen::VectorXd out(order);
  for (int l = 0; l < order; ++l) {
    const double t = l / w;  // 0 at band 0, 1 at the window's edge
    switch (window) {
      case Window::None: out(l) = 1; break;
      case Window::Hann: out(l) = t < 1 ? 0.5 * (1 + std::cos(kPi * t)) : 0; break;
      case Window::Lanczos:
        out(l) = l == 0 ? 1 : (t < 1 ? std::sin(kPi * t) / (kPi * t) : 0);
        break;
    }
  }
  return out;
}

void apply_window(Window window, Eigen::Ref<Eigen::MatrixXd> coeffs, double width) {
  const int order = order_of(coeffs.rows());
  const Eigen::VectorXd factors = window_factors(window, order, width);
  for (int l = 0; l < order; ++l) coeffs.middleRows(l * l, 2 * l + 1) *= factors(l);
}

// Products ------------------------------------------------------------------------------------

Coeffs product(const Coeffs& a, const Coeffs& b, int order) {
  check_order(order, "product");
  const int na = order_of(a.rows()), nb = order_of(b.rows());
  const int widest = std::max(order, std::max(na, nb));
  check_order(widest, "product");
  // The integrand a·b·Y_i has degree (na − 1) + (nb − 1) + (order − 1) at most.
  const SphereQuadrature q = gauss_sphere_quadrature(na + nb + order - 3);
  Coeffs out = Coeffs::Zero(coefficient_count(order));
  Eigen::VectorXd basis(coefficient_count(widest));
  for (size_t i = 0; i < q.directions.size(); ++i) {
    evaluate_basis(widest, q.directions[i], basis.data());
    const double fa = basis.head(a.rows()).dot(a), fb = basis.head(b.rows()).dot(b);
    out += (fa * fb * q.weights[i]) * basis.head(out.rows());
  }
  return out;
}

}  // namespace relight::sh
