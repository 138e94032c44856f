#pragma once
// Image error metrics against a named reference (docs/DESIGN.md, "Error metric": relRMSE =
// |a - b|_2 / |b|_2 over all pixels and the chosen channels), beside RMSE, PSNR and the
// largest absolute error.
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
  size_t non_finite_reference = 0;  // ... in b (a broken reference: an error, not a failure)
  // Pixels whose largest channel error exceeds `threshold`.
  double threshold = 0;
  size_t pixels = 0, over = 0;
  double over_fraction() const { return pixels ? static_cast<double>(over) / pixels : 0; }
};

// Compares channels (by name) of `test` against `reference`. Throws Error naming the missing
// channel or the size mismatch.
// `threshold`: the per-pixel absolute error counted in `over`.
ImageMetrics compare_images(const Image& test, const Image& reference,
                            const std::vector<std::string>& channels, double threshold = 0.01);

// The share of pixels whose luminance of the three channels `rgb` (red, green, blue; by name)
// differs from the reference's by more than `tol` times the reference's (at least 1e-6): the GPU
// path's shadow criterion against the CPU path's rays (direct light, at most 1% of pixels over
// 5%). With floor_of_mean > 0, pixels darker in both images than that fraction of the
// reference's mean luminance are not counted (near-black pixels differ relatively by more than
// any tolerance while adding nothing to the frame). Throws Error naming a missing channel or the
// size mismatch.
double luminance_over_fraction(const Image& test, const Image& reference, const std::vector<std::string>& rgb,
                               double tol, double floor_of_mean = 0);

// |test - reference| of the channels (same names), for diff images.
Image difference_image(const Image& test, const Image& reference, const std::vector<std::string>& channels);

}  // namespace relight
