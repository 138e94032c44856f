#include "scene/raytracer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <mutex>

#include "core/error.h"

namespace relight {

struct RayTracer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::mutex mutex;
  std::string error;  // first error reported by the callback, if any

  static void on_error(void* user, RTCError code, const char* str) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard lock(self->mutex);
    if (self->error.empty())
      self->error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (str ? str : "");
  }
  void check(const char* what) {
    std::lock_guard lock(mutex);
    if (!error.empty()) {
      std::string e = std::move(error);
      error.clear();
      throw Error(std::string(what) + ": " + e);
    }
  }
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayTracer::RayTracer(const Scene& scene) : impl_(std::make_unique<Impl>()), scene_(scene) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device)
    throw Error("Embree: cannot create device (error " +
                std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(impl_->device, &Impl::on_error, impl_.get());
  impl_->scene = rtcNewScene(impl_->device);
  // Robust traversal: lights touching surfaces and grazing rays must not leak.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  // New (Embree-owned, padded) buffers: Embree may read 16 bytes past the last float3.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        scene.positions.size()));
  auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), scene.triangles.size()));
  impl_->check("Embree: allocating geometry buffers");
  for (size_t i = 0; i < scene.positions.size(); ++i) {
    v[3 * i] = scene.positions[i].x;
    v[3 * i + 1] = scene.positions[i].y;
    v[3 * i + 2] = scene.positions[i].z;
  }
  for (size_t t = 0; t < scene.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) idx[3 * t + k] = scene.triangles[t].v[k];
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  impl_->check("Embree: building the BVH");
  eps_ = scene.ray_epsilon();
}

RayTracer::~RayTracer() = default;

Hit RayTracer::intersect(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = ray.org.x;
  rh.ray.org_y = ray.org.y;
  rh.ray.org_z = ray.org.z;
  rh.ray.dir_x = ray.dir.x;
  rh.ray.dir_y = ray.dir.y;
  rh.ray.dir_z = ray.dir.z;
  rh.ray.tnear = ray.tmin;
  rh.ray.tfar = ray.tmax;
  rh.ray.mask = 0xffffffff;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    h.t = rh.ray.tfar;
    h.prim = rh.hit.primID;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
  }
  return h;
}

bool RayTracer::occluded(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r{};
  r.org_x = ray.org.x;
  r.org_y = ray.org.y;
  r.org_z = ray.org.z;
  r.dir_x = ray.dir.x;
  r.dir_y = ray.dir.y;
  r.dir_z = ray.dir.z;
  r.tnear = ray.tmin;
  r.tfar = ray.tmax;
  r.mask = 0xffffffff;
  rtcOccluded1(impl_->scene, &ctx, &r);
  return r.tfar < 0;  // Embree sets tfar = -inf when occluded
}

void RayTracer::occluded(const Ray* rays, size_t n, uint8_t* blocked) const {
  constexpr size_t kStream = 256;
  RTCRay r[kStream];
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  for (size_t begin = 0; begin < n; begin += kStream) {
    const size_t m = std::min(kStream, n - begin);
    for (size_t i = 0; i < m; ++i) {
      const Ray& ray = rays[begin + i];
      r[i] = RTCRay{};
      r[i].org_x = ray.org.x, r[i].org_y = ray.org.y, r[i].org_z = ray.org.z;
      r[i].dir_x = ray.dir.x, r[i].dir_y = ray.dir.y, r[i].dir_z = ray.dir.z;
      r[i].tnear = ray.tmin;
      r[i].tfar = ray.tmax;
      r[i].mask = 0xffffffff;
    }
    rtcOccluded1M(impl_->scene, &ctx, r, static_cast<unsigned>(m), sizeof(RTCRay));
    for (size_t i = 0; i < m; ++i) blocked[begin + i] = r[i].tfar < 0 ? 1 : 0;
  }
}

SurfacePoint RayTracer::surface(const Hit& hit, const Vec3& ray_dir) const {
  const Triangle& tri = scene_.triangles[hit.prim];
  const float w = 1 - hit.u - hit.v;
  SurfacePoint sp;
  sp.prim = hit.prim;
  sp.material = tri.material;
  const auto& P = scene_.positions;
  sp.p = P[tri.v[0]] * w + P[tri.v[1]] * hit.u + P[tri.v[2]] * hit.v;
  sp.ng = normalize(cross(P[tri.v[1]] - P[tri.v[0]], P[tri.v[2]] - P[tri.v[0]]));
  const auto& N = scene_.normals;
  sp.ns = normalize(N[tri.v[0]] * w + N[tri.v[1]] * hit.u + N[tri.v[2]] * hit.v);
  if (!(length2(sp.ns) > 0.5f)) sp.ns = sp.ng;
  const auto& T = scene_.uvs;
  sp.uv = {T[tri.v[0]].x * w + T[tri.v[1]].x * hit.u + T[tri.v[2]].x * hit.v,
           T[tri.v[0]].y * w + T[tri.v[1]].y * hit.u + T[tri.v[2]].y * hit.v};
  if (dot(sp.ng, ray_dir) > 0) {
    sp.ng = -sp.ng;
    sp.flipped = true;
  }
  if (dot(sp.ns, sp.ng) < 0) sp.ns = -sp.ns;
  return sp;
}

}  // namespace relight
