#include "core/metrics.h"

#include <cmath>

#include "core/error.h"

namespace relight {

ImageMetrics compare_images(const Image& a, const Image& b, const std::vector<std::string>& channels) {
  if (a.width != b.width || a.height != b.height)
    throw Error("images differ in size: " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                " vs " + std::to_string(b.width) + "x" + std::to_string(b.height));
  ImageMetrics m;
  double num = 0, den = 0, peak = 0, sa = 0, sb = 0;
  for (const std::string& name : channels) {
    int ca = a.channel(name), cb = b.channel(name);
    if (ca < 0) throw Error("channel '" + name + "' missing in the test image");
    if (cb < 0) throw Error("channel '" + name + "' missing in the reference image");
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        double va = a.at(x, y, ca), vb = b.at(x, y, cb);
        ++m.values;
        if (!std::isfinite(va)) {
          ++m.non_finite;
          continue;
        }
        double d = va - vb;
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
  m.mean_ratio = sb != 0 ? sa / sb : (sa == 0 ? 1 : INFINITY);
  m.rmse = m.values ? std::sqrt(num / m.values) : 0;
  m.rel_rmse = den > 0 ? std::sqrt(num / den) : (num > 0 ? INFINITY : 0);
  m.psnr = m.rmse > 0 && peak > 0 ? 20 * std::log10(peak / m.rmse) : INFINITY;
  if (m.non_finite) m.rel_rmse = m.rmse = INFINITY;
  return m;
}

}  // namespace relight
