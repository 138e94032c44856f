#pragma once
// Real spherical harmonics: evaluation, projection (lat-long maps, exact quadrature), rotation,
// windowing and products. docs/DESIGN.md, "Environment lighting", says how they are used.
//
// Convention, the one every function here (and sh/irradiance.h) uses:
//   * Order n holds bands l = 0 … n−1: n² coefficients, coefficient (l, m) at index l(l+1)+m.
//   * Orthonormal real SH (∫ Y_i Y_j dω = δ_ij over the unit sphere) WITHOUT the Condon–Shortley
//     phase, polar axis +Z of the direction as given (world space: +Y up is not the polar axis),
//     φ = atan2(y, x):
//       Y_l0 = K_l0 P_l^0(z),  Y_lm = √2 K_lm P_l^m(z) cos(mφ),  Y_l,−m = √2 K_lm P_l^m(z) sin(mφ)
//     for m > 0, K_lm = √((2l+1)/(4π) · (l−m)!/(l+m)!), P_l^m(z) = (1−z²)^{m/2} dᵐP_l/dzᵐ ≥ 0 near
//     the pole. Band 1 is therefore (Y_1,−1, Y_10, Y_11) = √(3/(4π)) · (y, z, x).
//   * A rotation R carries a function along: the rotated function is f_R(ω) = f(Rᵀω), and
//     Rotation(R) maps f's coefficients to f_R's.
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "core/image.h"

namespace relight::sh {

// One function's coefficients (n² rows), and an RGB function's (n² × 3, column c = channel c).
using Coeffs = Eigen::VectorXd;
using CoeffsRgb = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// The largest order evaluate_basis() accepts (its recurrences are stable far beyond this).
inline constexpr int kMaxOrder = 64;

inline constexpr int coefficient_count(int order) { return order * order; }
inline constexpr int index(int l, int m) { return l * (l + 1) + m; }
// The order whose coefficient count is `count`; throws Error when `count` is not a square > 0.
int order_of(Eigen::Index count);

// Basis values -------------------------------------------------------------------------------

// All n² basis values at the unit direction `dir` into out[0 … n²−1]. Normalised associated
// Legendre recurrences (in z, with the (x + iy)^m factor carrying the azimuth): no division by
// sin θ, exact at the poles. `dir` must be unit length; order in 1 … kMaxOrder.
void evaluate_basis(int order, const Eigen::Vector3d& dir, double* out);
Eigen::VectorXd evaluate_basis(int order, const Eigen::Vector3d& dir);

// The expansion's value at `dir` (its order is coeffs.rows()'s).
double reconstruct(const Coeffs& coeffs, const Eigen::Vector3d& dir);
Eigen::Vector3d reconstruct(const CoeffsRgb& coeffs, const Eigen::Vector3d& dir);

// Quadrature on the sphere ------------------------------------------------------------------

// Gauss–Legendre nodes in z times equally spaced φ: exact (to rounding) for every polynomial on
// the sphere of degree ≤ `degree`, i.e. for ∫ f g when f's and g's bands add up to ≤ degree.
// The Legendre nodes are the eigenvalues of the Jacobi matrix (Golub–Welsch, Eigen's solver).
struct SphereQuadrature {
  std::vector<Eigen::Vector3d> directions;
  std::vector<double> weights;  // sum 4π
};
SphereQuadrature gauss_sphere_quadrature(int degree);

// ∫ f Y_i dω for i < n², by `quadrature` (exact when f is band-limited and the quadrature's
// degree ≥ f's highest band + order − 1).
Coeffs project_function(const std::function<double(const Eigen::Vector3d&)>& f, int order,
                        const SphereQuadrature& quadrature);

// Lat-long maps -------------------------------------------------------------------------------
// The layout of scene/scene.h's Environment and Environment::radiance: +Y up, row 0 at +Y, u = 0
// at −Z increasing towards +X, texel (x, y) covering u ∈ [x, x+1)/W, v ∈ [y, y+1)/H, with
// θ = π v from +Y and `rotation` (radians about +Y) added to the azimuth of every texel.

// The direction at (u, v) ∈ [0, 1]² of a map with `rotation`: Environment::radiance's inverse.
Eigen::Vector3d latlong_direction(double u, double v, double rotation = 0);
// The exact solid angle of any texel of row y of a width × height map: (2π/W)(cos θ₀ − cos θ₁).
double latlong_texel_solid_angle(int y, int width, int height);
// The SH coefficients of a lat-long map's channels 0, 1, 2: Σ L(texel) Y(texel centre) dω(texel)
// over all texels, dω each texel's exact solid angle (so a constant map projects exactly). Scale
// by Environment::intensity outside. Throws Error for an empty map or one with < 3 channels.
CoeffsRgb project_latlong(const Image& map, int order, double rotation = 0);
// The rotation (sh::Rotation's convention) that turns a map's coefficients at rotation 0 into its
// coefficients at `rotation`: Rotation(environment_rotation(r)) · project_latlong(map, n, 0)
// = project_latlong(map, n, r). It is the rotation by −r about +Y (right-handed).
Eigen::Matrix3d environment_rotation(double rotation);

// Rotation (Ivanic & Ruedenberg 1996, with their 1998 corrections) ----------------------------

// The band-diagonal matrix of one rotation, built once by the recurrence from band 1 (the
// rotation itself, rows and columns in (y, z, x) order), then applied to any number of
// coefficient vectors: band l costs (2l+1)² per vector.
class Rotation {
 public:
  // `r` must be a proper rotation (orthonormal, det +1); order in 1 … kMaxOrder.
  Rotation(const Eigen::Matrix3d& r, int order);
  int order() const { return static_cast<int>(bands_.size()); }
  // Band l's (2l+1)² block, row and column m + l for m = −l … l.
  const Eigen::MatrixXd& band(int l) const { return bands_[l]; }
  // Rotates every column of `coeffs` (k² rows, k ≤ order(); a Coeffs or a CoeffsRgb, the result
  // assigns back to either): f's coefficients to f_R's.
  Eigen::MatrixXd apply(const Eigen::Ref<const Eigen::MatrixXd>& coeffs) const;
  // The full n² × n² block-diagonal matrix (for tests and small uses).
  Eigen::MatrixXd matrix() const;

 private:
  std::vector<Eigen::MatrixXd> bands_;
};

// Windowing against ringing -------------------------------------------------------------------

// Per-band σ-factors that taper an order-n expansion: None (all 1); Hann ½(1 + cos(π l / w));
// Lanczos sinc(l / w) = sin(π l / w) / (π l / w). The window width w defaults to the order (the
// first band dropped, l = n, would get 0); a wider window smooths less.
enum class Window { None, Hann, Lanczos };
Eigen::VectorXd window_factors(Window window, int order, double width = 0);
// Scales every column of `coeffs` (n² rows: a Coeffs or a CoeffsRgb) band by band with
// window_factors(window, n, width).
void apply_window(Window window, Eigen::Ref<Eigen::MatrixXd> coeffs, double width = 0);

// Products ------------------------------------------------------------------------------------

// The order-`order` projection of the product of two expansions, by exact quadrature (degree
// = the sum of the three highest bands): the SH triple-product integrals, without a table.
Coeffs product(const Coeffs& a, const Coeffs& b, int order);

}  // namespace relight::sh
