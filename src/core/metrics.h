#pragma once
// Image error metrics against a named reference (DESIGN.md: relRMSE = |a - b|_2 / |b|_2 over
// all pixels and the chosen channels), beside RMSE, PSNR and the largest absolute error.
#include <string>
#include <vector>

#include "core/image.h"

namespace relight {

struct ImageMetrics {
  double rel_rmse = 0;   // |a - b|_2 / |b|_2
  double rmse = 0;
  double psnr = 0;       // dB, peak = max |b| over the channels
  double max_abs = 0;
  int max_x = 0, max_y = 0;
  std::string max_channel;
  double mean_ratio = 1;  // sum(a) / sum(b): a bias indicator
  size_t values = 0;
  size_t non_finite = 0;  // NaN or Inf values in a
};

// Compares channels (by name) of `test` against `reference`. Throws Error naming the missing
// channel or the size mismatch.
ImageMetrics compare_images(const Image& test, const Image& reference,
                            const std::vector<std::string>& channels);

}  // namespace relight
