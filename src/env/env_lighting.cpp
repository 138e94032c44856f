#include "env/env_lighting.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "scene/camera.h"
#include "sh/irradiance.h"

namespace relight {

const char* env_mode_name(EnvMode m) { return m == EnvMode::Prt ? "prt" : "irradiance"; }

namespace {
Eigen::Matrix3d to_eigen(const Mat3& r) {
  Eigen::Matrix3d out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out(i, j) = r.m[i][j];
  return out;
}
}  // namespace

Eigen::Matrix3d env_rotation(const Environment& env, float yaw) {
  Environment e;
  e.orientation = env.orientation, e.rotation = yaw;
  return to_eigen(e.rotation_matrix());
}

EnvLook env_look(const Environment& env) {
  EnvLook l;
  l.enabled = env.enabled;
  l.intensity = env.intensity;
  l.exposure = env.exposure;
  l.tint = env.tint;
  l.rotation = env_rotation(env, env.rotation);
  return l;
}

EnvLook env_look(const EnvironmentLook& look) {
  EnvLook l;
  l.enabled = look.enabled;
  l.intensity = look.intensity;
  l.exposure = look.exposure;
  l.tint = look.tint;
  l.rotation = to_eigen(look.rotation);
  return l;
}

EnvLighting::EnvLighting(const Image& map, int order) : order_(order), base_(sh::project_latlong(map, order, 0)) {}

sh::CoeffsRgb EnvLighting::coefficients(const EnvLook& look) const {
  sh::CoeffsRgb l = base_;
  if (!look.rotation.isIdentity(1e-12)) l = sh::Rotation(look.rotation, order_).apply(base_);
  const double k = double(look.intensity) * std::exp2(double(look.exposure));
  const Vec3 tint = look.tint * static_cast<float>(k);
  for (int c = 0; c < 3; ++c) l.col(c) *= double(tint[c]);
  if (!look.enabled) l.setZero();
  return l;
}

void env_radiance(const EnvTransfer& t, size_t pixels, const sh::CoeffsRgb& l, std::vector<float>& rgb) {
  rgb.assign(pixels * 3, 0.0f);
  if (!t.present()) return;
  const int n2 = t.order * t.order;
  if (l.rows() < n2)
    throw Error("environment lighting of order " + std::to_string(sh::order_of(l.rows())) +
                " is lower than the transfer's " + std::to_string(t.order));
  if (t.pixel_end > pixels) throw Error("environment transfer rows are outside the film");
  std::vector<float> lf(size_t(n2) * 3);  // (k, c) interleaved as the transfer's rows
  for (int k = 0; k < n2; ++k)
    for (int c = 0; c < 3; ++c) lf[size_t(k) * 3 + c] = static_cast<float>(l(k, c));
  const size_t stride = t.stride();
  tbb::parallel_for(tbb::blocked_range<size_t>(t.pixel_begin, t.pixel_end, 1024), [&](const auto& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      const float* row = &t.coeffs[(p - t.pixel_begin) * stride];
      float acc[3] = {0, 0, 0};
      for (size_t k = 0; k < stride; k += 3)
        acc[0] += row[k] * lf[k], acc[1] += row[k + 1] * lf[k + 1], acc[2] += row[k + 2] * lf[k + 2];
      for (int c = 0; c < 3; ++c) rgb[p * 3 + c] = std::max(acc[c], 0.0f);  // (ringing: docs/DESIGN.md; a NaN passes, to be caught)
    }
  });
}

EnvIrradiancePreview::EnvIrradiancePreview(const ViewSamples& view, const Camera& camera, const Film& film)
    : pixels_(size_t(view.width) * view.height), spp_(std::max(1, view.spp)) {
  points_.reserve(view.primaries());
  const float per = 1.0f / spp_;
  for (size_t i = 0; i < view.primaries(); ++i) {  // (the chains' ends are not the environment's)
    const ViewSample& v = view.samples[i];
    Point p;
    p.pixel = static_cast<uint32_t>(i / spp_);
    p.background = v.background();
    if (p.background) {
      const Ray r = camera_ray(camera, film, view.film[i].x, view.film[i].y);
      p.dir = Eigen::Vector3d(r.dir.x, r.dir.y, r.dir.z).normalized();
      p.weight = Vec3(per);
    } else {
      p.dir = Eigen::Vector3d(v.ns.x, v.ns.y, v.ns.z).normalized();
      p.weight = v.diffuse * (per / kPi);
      if (max_component(p.weight) <= 0) continue;  // (a metal: no diffuse part)
    }
    points_.push_back(p);
  }
}

void EnvIrradiancePreview::radiance(const sh::CoeffsRgb& l, std::vector<float>& rgb) const {
  if (l.rows() < 9) throw Error("the irradiance preview needs lighting of SH order 3 or more");
  const sh::CoeffsRgb e = sh::irradiance_coefficients(sh::CoeffsRgb(l.topRows(9)));
  rgb.assign(pixels_ * 3, 0.0f);
  // (Points are in pixel order, a pixel's on one thread.)
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points_.size(), 4096), [&](const auto& r) {
    size_t i = r.begin();
    while (i > 0 && i < points_.size() && points_[i - 1].pixel == points_[i].pixel) ++i;  // start at a pixel's first
    for (; i < points_.size() && (i < r.end() || points_[i].pixel == points_[i - 1].pixel); ++i) {
      const Point& p = points_[i];
      const Eigen::Vector3d v = p.background ? sh::reconstruct(l, p.dir) : sh::irradiance(e, p.dir);
      // (a truncated SH's ringing can make it negative beside a small bright source: clamped)
      for (int c = 0; c < 3; ++c) rgb[size_t(p.pixel) * 3 + c] += static_cast<float>(std::max(v[c], 0.0)) * p.weight[c];
    }
  });
}

}  // namespace relight
