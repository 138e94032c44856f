#include "core/metrics.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/math.h"

namespace relight {

namespace {
void check_sizes(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw Error("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                " vs " + std::to_string(b.width) + "x" + std::to_string(b.height));
}
std::pair<std::vector<int>, std::vector<int>> channel_indices(const Image& a, const Image& b,
                                                              const std::vector<std::string>& channels) {
  std::vector<int> ia, ib;
  for (const std::string& name : channels) {
    int ca = a.channel(name), cb = b.channel(name);
    if (ca < 0) throw Error("channel '" + name + "' missing in the test image");
    if (cb < 0) throw Error("channel '" + name + "' missing in the reference image");
    ia.push_back(ca);
    ib.push_back(cb);
  }
  return {ia, ib};
}
}  // namespace

double luminance_over_fraction(const Image& a, const Image& b, const std::vector<std::string>& rgb, double tol,
                               double floor_of_mean) {
  check_sizes(a, b);
  if (rgb.size() != 3) throw Error("luminance: three channels (red, green, blue) needed");
  auto [ia, ib] = channel_indices(a, b, rgb);
  const size_t n = static_cast<size_t>(a.width) * a.height;
  auto lum = [](const Image& im, size_t p, const std::vector<int>& c) {
    const float* x = &im.data[p * im.nc()];
    return static_cast<double>(luminance(Vec3(x[c[0]], x[c[1]], x[c[2]])));
  };
  double floor = 0;
  if (floor_of_mean > 0 && n > 0) {
    for (size_t p = 0; p < n; ++p) floor += lum(b, p, ib);
    floor *= floor_of_mean / static_cast<double>(n);
  }
  size_t over = 0;
  for (size_t p = 0; p < n; ++p) {
    const double lx = lum(a, p, ia), ly = lum(b, p, ib);
    if (floor > 0 && lx < floor && ly < floor) continue;  // (a NaN is not below it: it counts)
    if (!(std::fabs(lx - ly) <= tol * std::max(ly, 1e-6))) ++over;  // (NaN counts as over)
  }
  return n ? static_cast<double>(over) / static_cast<double>(n) : 0.0;
}

Image difference_image(const Image& a, const Image& b, const std::vector<std::string>& channels) {
  check_sizes(a, b);
  auto [ia, ib] = channel_indices(a, b, channels);
  Image d(a.width, a.height, channels);
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (size_t k = 0; k < channels.size(); ++k) {
        float v = std::fabs(a.at(x, y, ia[k]) - b.at(x, y, ib[k]));
        d.at(x, y, static_cast<int>(k)) = std::isfinite(v) ? v : INFINITY;
      }
  return d;
}

ImageMetrics compare_images(const Image& a, const Image& b, const std::vector<std::string>& channels,
                            double threshold) {
  check_sizes(a, b);
  auto [ia, ib] = channel_indices(a, b, channels);
  ImageMetrics m;
  m.threshold = threshold;
  m.pixels = static_cast<size_t>(a.width) * a.height;
  std::vector<float> worst(m.pixels, 0.0f);
  double num = 0, den = 0, peak = 0, sa = 0, sb = 0;
  for (size_t k = 0; k < channels.size(); ++k) {
    const std::string& name = channels[k];
    int ca = ia[k], cb = ib[k];
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        double va = a.at(x, y, ca), vb = b.at(x, y, cb);
        ++m.values;
        float& w = worst[static_cast<size_t>(y) * a.width + x];
        if (!std::isfinite(vb)) {
          ++m.non_finite_reference;
          w = INFINITY;
          continue;
        }
        if (!std::isfinite(va)) {
          ++m.non_finite;
          w = INFINITY;
          continue;
        }
        double d = va - vb;
        w = std::max(w, static_cast<float>(std::fabs(d)));
        sa += va;
        sb += vb;
        num += d * d;
        den += vb * vb;
        peak = std::max(peak, std::fabs(vb));
        if (std::fabs(d) > m.max_abs) {
          m.max_abs = std::fabs(d);
          m.max_x = x;
          m.max_y = y;
          m.max_channel = name;
        }
      }
  }
  for (float w : worst) m.over += w > threshold ? 1 : 0;
  m.mean_ratio = sb != 0 ? sa / sb : (sa == 0 ? 1 : INFINITY);
  m.rmse = m.values ? std::sqrt(num / m.values) : 0;
  m.rel_rmse = den > 0 ? std::sqrt(num / den) : (num > 0 ? INFINITY : 0);
  m.psnr = m.rmse > 0 && peak > 0 ? 20 * std::log10(peak / m.rmse) : INFINITY;
  if (m.non_finite || m.non_finite_reference) m.rel_rmse = m.rmse = INFINITY;
  return m;
}

}  // namespace relight
