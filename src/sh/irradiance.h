#pragma once
// Unshadowed irradiance from an environment's first nine SH coefficients (Ramamoorthi &
// Hanrahan 2001), and the brute-force integral it approximates. Conventions: sh/sh.h.
//
// E(n) = ∫ L(ω) max(0, n·ω) dω. The clamped cosine is symmetric about n, so by the Funk–Hecke
// theorem E_lm = Â_l L_lm with Â_0 = π, Â_1 = 2π/3, Â_2 = π/4 (Â_l is 0 for odd l > 1 and falls
// as l^{-5/2} for even l): bands 0–2 carry all but a few per cent of E.
#include <vector>

#include "sh/sh.h"

namespace relight::sh {

// Â_l, the clamped cosine's band-l factor (any l ≥ 0; exact closed form).
double clamped_cosine_band(int l);

// The 9 irradiance coefficients E_lm = Â_l L_lm (l ≤ 2) of radiance coefficients of any order
// (bands it lacks are 0; bands above 2 are dropped).
CoeffsRgb irradiance_coefficients(const CoeffsRgb& radiance);
// Of a lat-long map (sh::project_latlong's layout and weights).
CoeffsRgb irradiance_coefficients(const Image& map, double rotation = 0);

// E(normal) in W/m² per unit radiance scale, from irradiance coefficients; `normal` unit length.
Eigen::Vector3d irradiance(const CoeffsRgb& irradiance_coeffs, const Eigen::Vector3d& normal);

// E(normal) for each normal by summing L(texel) max(0, normal · ω(texel centre)) dω(texel) over
// every texel of the map: the reference the 9-term irradiance is checked against.
std::vector<Eigen::Vector3d> irradiance_brute_force(const Image& map,
                                                    const std::vector<Eigen::Vector3d>& normals,
                                                    double rotation = 0);

}  // namespace relight::sh
