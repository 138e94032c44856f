#pragma once
// The tables of the directional albedo E(mu) of relight's BRDF (directional_albedo() in
// scene/shading_common.h, which both devices read; this file makes the tables and adds what only
// the CPU uses). The three terms B(mu), S0(mu, alpha), S1(mu, alpha) are integrated once, the
// first time a value is read, by deterministic stratified quadrature of brdf_eval's own lobe
// terms: cosine sampling for B and GGX visible-normal sampling (Heitz 2018) for S0 and S1, so that
// a lobe of any width down to kMinAlpha is integrated exactly rather than missed.
#include "scene/shading.h"

namespace relight {

// The flat table (RL_ALBEDO_FLOATS values, the layout of shading_common.h), for upload to a GPU.
const float* albedo_table();

// The cosine-weighted hemispherical average of E, 2 * integral of E(mu) mu dmu: the albedo under
// uniform incident light (what a gather sample's stand-in reflects on average; its PLY colour).
Vec3 hemispherical_albedo(const Brdf& b);

// The stand-in's spread of its reflected light over outgoing directions, per channel:
// E(mu_o) / hemispherical_albedo (1 where a channel reflects nothing). The reflected radiance of
// a gather sample towards wo is its value times this: under uniform incident light that is
// exactly the BRDF's (L_o = E(mu_o) L_i), it is 1 for a Lambertian surface, and its cosine-
// weighted mean over the hemisphere is 1, so energy is unchanged (docs/DESIGN.md "Gather
// samples' reflectance"). Together with the incidence's E(mu_i) it makes the stand-in the
// reciprocal separable BRDF E(mu_i) E(mu_o) / (pi Ebar).
Vec3 standin_spread(const Brdf& b, float mu_o);

// E(mu) by brute force: brdf_eval at n x n stratified directions uniform over the hemisphere
// (a known answer for tests, reliable where the lobe is wider than the strata).
Vec3 directional_albedo_reference(const Brdf& b, float mu, int n);

}  // namespace relight
