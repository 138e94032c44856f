#include "scene/env_sampling.h"

#include <algorithm>
#include <cmath>

namespace relight {

namespace {

// The bin of a cumulative distribution (n + 1 entries from 0 to 1) that `u` falls in, and
// where in it (0 … 1). Only bins of nonzero probability are returned: cdf[i] <= u < cdf[i + 1].
int sample_cdf(const double* cdf, int n, float u, float& frac) {
  int i = static_cast<int>(std::upper_bound(cdf, cdf + n + 1, static_cast<double>(u)) - cdf) - 1;
  i = std::clamp(i, 0, n - 1);
  while (i > 0 && !(cdf[i + 1] > cdf[i])) --i;  // (u at the very top: the last nonempty bin)
  const double p = cdf[i + 1] - cdf[i];
  frac = p > 0 ? static_cast<float>(std::clamp((u - cdf[i]) / p, 0.0, 1.0)) : 0.5f;
  frac = std::min(frac, 0x1.fffffep-1f);
  return i;
}

}  // namespace

EnvSampler::EnvSampler(const Environment& env) : env_(env) {
  width_ = env.image.width, height_ = env.image.height;
  if (width_ <= 0 || height_ <= 0) return;
  cos_theta_.resize(height_ + 1);
  for (int y = 0; y <= height_; ++y) cos_theta_[y] = std::cos(kPi * static_cast<double>(y) / height_);
  cos_theta_[height_] = -1;
  row_cdf_.assign(height_ + 1, 0.0);
  column_cdf_.assign(static_cast<size_t>(height_) * (width_ + 1), 0.0);
  const double column_omega = 2 * kPi / width_;  // Ω(y) = column_omega · (cos θ_y − cos θ_y+1)
  for (int y = 0; y < height_; ++y) {
    double* cdf = &column_cdf_[static_cast<size_t>(y) * (width_ + 1)];
    for (int x = 0; x < width_; ++x)
      cdf[x + 1] = cdf[x] + luminance(Vec3(env.image.at(x, y, 0), env.image.at(x, y, 1), env.image.at(x, y, 2)));
    const double row_sum = cdf[width_];
    if (row_sum > 0)
      for (int x = 1; x <= width_; ++x) cdf[x] /= row_sum;
    const double omega = column_omega * (cos_theta_[y] - cos_theta_[y + 1]);
    row_cdf_[y + 1] = row_cdf_[y] + row_sum * omega;
  }
  total_ = row_cdf_[height_];
  if (!(total_ > 0) || !std::isfinite(total_)) {
    total_ = 0;
    return;
  }
  for (int y = 1; y <= height_; ++y) row_cdf_[y] /= total_;
}

float EnvSampler::texel_pdf(int x, int y) const {
  const double* cdf = &column_cdf_[static_cast<size_t>(y) * (width_ + 1)];
  const double p = (row_cdf_[y + 1] - row_cdf_[y]) * (cdf[x + 1] - cdf[x]);
  const double omega = 2 * kPi / width_ * (cos_theta_[y] - cos_theta_[y + 1]);
  return static_cast<float>(p / omega);
}

EnvSample EnvSampler::sample(float u0, float u1) const {
  EnvSample s;
  if (!valid()) return s;
  float fy = 0, fx = 0;
  const int y = sample_cdf(row_cdf_.data(), height_, u0, fy);
  const int x = sample_cdf(&column_cdf_[static_cast<size_t>(y) * (width_ + 1)], width_, u1, fx);
  // Uniform in solid angle inside the texel: linear in azimuth and in cos θ.
  const float cos_theta = static_cast<float>(cos_theta_[y] + (cos_theta_[y + 1] - cos_theta_[y]) * fy);
  s.wi = normalize(env_.map_direction((x + fx) / width_, cos_theta));
  s.pdf = texel_pdf(x, y);
  s.radiance = env_.texel(x, y);
  s.valid = s.pdf > 0 && std::isfinite(s.pdf);
  return s;
}

float EnvSampler::pdf(const Vec3& wi) const {
  if (!valid()) return 0;
  const Vec2 uv = env_.map_uv(wi);
  const int x = std::min(width_ - 1, static_cast<int>(uv.x * width_));
  const int y = std::min(height_ - 1, static_cast<int>(uv.y * height_));
  return texel_pdf(x, y);
}

}  // namespace relight
