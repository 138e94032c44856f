#pragma once
// The bidir strategy's light paths (pathtracer.h): where they start, how they go on, how each of
// their surface vertices is connected to the camera and weighted against the camera paths' NEE.
//
// Notation (Veach 1997, ch. 10): a full path x0 (on a light) x1 ... x(k-1) (surfaces), xk (the
// pinhole). Two strategies make it: the camera strategy (camera path x(k-1) ... x1, NEE picks x0)
// and the light strategy (light path x0 ... x(k-1), connected to xk). Their densities, in the
// area measure, per vertex:
//   camera:  x(k-1) by the camera ray (film-wide: 1 / (A_film cos^3) per solid angle), each
//            xi below it by BRDF sampling at x(i+1) with wo towards x(i+2); x0 by NEE (one sample
//            of every light: density p_nee(x0), a delta for point, spot and directional lights);
//   light:   x0 with P(light) p_nee(x0) (the same point density; lights picked by power), x1 by
//            the light's emission, each xi above it by BRDF sampling at x(i-1) with wo towards
//            x(i-2).
// (Light paths connect x(k-1) to the camera only for k >= 3: for k = 2, direct light, the
// camera strategy's weight is 1. With the connection there the power heuristic gave light paths
// ~10 % of a near-mirror's highlight of a spot, and their unstratified samples spoiled the camera's
// low-discrepancy convergence of it; bench/results/reference-convergence.md.) For rect lights a
// third strategy makes x0: the camera path's BRDF-sampled ray at x1 meeting the light (density
// brdf_pdf cos_l / d^2 at x0); its ratio to NEE's enters every weight of those paths as well.
// Both samplers draw one path per pixel sample (spp W H of each over the film), so the power
// heuristic's weight of the camera strategy is 1 / (1 + R^2), R = p_light / p_camera, and the
// light strategy's 1 / (1 + 1/R^2): for every path they sum to one. R is formed as a product of
// per-vertex ratios while a path is traced (the p_nee of x0 cancels). Russian roulette is in
// neither density (any weights that sum to one keep the estimate unbiased). Paths either
// strategy cannot make get weight 0 there: both require every interior vertex to have both its
// neighbours on the side of its geometric normal (reflection only), at most max_bounces + 1
// surface vertices, and lights that cast shadows (light paths do not start from lights that
// cast none: NEE alone sees those).
#include <cstdint>
#include <vector>

#include "reference/pathtracer.h"

namespace relight {

// The power heuristic's weight of a strategy from `other_over_this`, the other strategy's density
// of the path over this one's: 1 / (1 + ratio^2) (0 for an infinite ratio, 1/2 for
// NaN, a 0 over 0 that only degenerate paths give).
float mis_weight_from_ratio(double other_over_this);

struct PathTracer::LightTracer {
  struct Emitter {
    size_t light;       // index into Scene::lights
    ShadedLight shaded;
    double prob = 0;    // of being picked (by power)
    double cdf = 0;     // prob of this and the emitters before it
    float cone_pdf = 0; // spot: 1 / solid angle of its outer cone
    float area = 0;     // rect
    Vec3 plane_normal;  // rect: unit, u x v
    float uu = 0, uv = 0, vv = 0, inv_det = 0;  // rect: the Gram matrix of its edges, for hit_rect
  };

  LightTracer(const RayTracer& rt, int max_bounces);
  bool empty() const { return emitters.empty(); }

  // The light strategy's density of the first vertex x (geometric normal ng) of a light path
  // from scene light `light`, divided by the camera strategy's NEE density of the light point:
  // wi from x towards that point, `distance` to it (unused for directional lights). 0 for a
  // light that light paths do not start from.
  double emission_ratio(size_t light, const Vec3& wi, float distance, const Vec3& ng) const;
  // The camera strategy's density (film-wide, area measure at x, geometric normal ng) of the
  // camera ray that hits x, for x at `distance` along unit `dir` from the camera; 0 outside the
  // film.
  double camera_density(const Vec3& dir, float distance, const Vec3& ng) const;
  // Film position of the unit direction `dir` from the camera (pixels, (0, 0) the top-left
  // corner); false outside the film.
  bool film_position(const Vec3& dir, float& fx, float& fy) const;

  // Where `ray` (unit direction) meets rect emitter `e` from its emitting side before `tmax`: the
  // distance t and the cosine at the light; false where it misses.
  bool hit_rect(const Emitter& e, const Ray& ray, float tmax, float& t, float& cos_l) const;

  // One light path, its vertices from the second on connected to the camera: each contribution
  // times `scale` (1 / samples per pixel of the slice) is added to `film` (RGB a pixel: it is
  // all indirect light). `rays` counts the rays traced.
  void trace(Rng& rng, float scale, float* film, uint64_t& rays) const;


  const RayTracer& rt;
  int max_vertices;                  // max_bounces + 1
  std::vector<Emitter> emitters;
  std::vector<int> emitter_of_light; // per scene light: index into emitters, -1 for none
  std::vector<ShadedLight> shaded;   // per scene light: shaded_light(), made once
  Vec3 centre;                       // the scene's bounding sphere (directional lights' disk)
  float radius = 0;
  // The pinhole and film (scene/camera.h's camera_ray, inverted).
  Camera cam;
  int width = 0, height = 0;
  float tan_half = 0, aspect = 1;
  double film_area = 0;              // of the film at distance 1 from the pinhole
};

}  // namespace relight
