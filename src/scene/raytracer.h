#pragma once
// Embree, wrapped once. One device per process with one error callback that records the
// error; every call that can fail is followed by check(), which turns it into relight::Error
// (throwing through Embree's C frames from the callback itself would be undefined).
#include <memory>
#include <string>

#include "scene/scene.h"

namespace relight {

struct Ray {
  Vec3 org, dir;  // dir need not be unit; t is in units of |dir|
  float tmin = 0, tmax = INFINITY;
};

struct Hit {
  float t = INFINITY;
  uint32_t prim = UINT32_MAX;  // index into Scene::triangles
  float u = 0, v = 0;          // barycentrics of vertices 1 and 2
  bool valid() const { return prim != UINT32_MAX; }
};

// Everything shading needs at a hit, with normals facing the side the ray came from
// (surfaces are two-sided).
struct SurfacePoint {
  Vec3 p;       // world position (interpolated from the vertices, not org + t dir)
  Vec3 ng;      // geometric normal, unit
  Vec3 ns;      // shading normal, unit, in ng's hemisphere
  Vec2 uv;
  uint32_t prim = UINT32_MAX;
  uint32_t material = 0;
  bool flipped = false;  // the ray hit the back (by winding) of the triangle
};

class RayTracer {
 public:
  explicit RayTracer(const Scene& scene);
  ~RayTracer();
  RayTracer(const RayTracer&) = delete;
  RayTracer& operator=(const RayTracer&) = delete;

  Hit intersect(const Ray& ray) const;
  bool occluded(const Ray& ray) const;
  // occluded() of n rays at once (Embree's ray streams, told they are coherent: shadow rays of
  // neighbouring points towards one light): blocked[i] = 1 where ray i is occluded, else 0.
  void occluded(const Ray* rays, size_t n, uint8_t* blocked) const;
  SurfacePoint surface(const Hit& hit, const Vec3& ray_dir) const;
  const Scene& scene() const { return scene_; }

  // Origin offset along ng that leaves a surface reliably, scaled with the scene and the point.
  Vec3 offset(const SurfacePoint& sp, const Vec3& dir) const { return offset(sp.p, sp.ng, dir); }
  Vec3 offset(const Vec3& p, const Vec3& ng, const Vec3& dir) const {
    const float e = eps_ + max_abs(p) * 1e-5f;
    return p + ng * (dot(dir, ng) >= 0 ? e : -e);
  }
  // offset()'s scene-scaled part (transfer/direct_lanes.cpp computes offset() eight at a time).
  float offset_epsilon() const { return eps_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Scene& scene_;
  float eps_;
};

}  // namespace relight
