#pragma once
// Clustered PCA of the environment transfer (Sloan, Hall, Hart & Snyder 2003; docs/DESIGN.md,
// "Environment lighting"): the pixels' transfer vectors are split into clusters, and each pixel
// is stored as its cluster's mean plus N weights on the cluster's N principal vectors:
//   T_x ≈ M_k + sum_j w_x,j B_k,j   (k = the pixel's cluster).
// A pixel's vector is its whole RGB transfer (order² × 3 floats, as EnvTransfer's rows), not one
// channel at a time: the three channels of a pixel share visibility, interreflection paths and
// view, and differ mostly by a colour, so one cluster and one set of N weights serve all three
// (per-channel PCA would store three cluster ids and 3N weights for little gain). Per frame
// the lighting is dotted once with every cluster's mean and vectors, channel by channel
// (N + 1 dot products of order² per channel and cluster), and a pixel costs N multiply-adds a
// channel: L(x, c) = (M_k · l)_c + sum_j w_x,j (B_k,j · l)_c.
#include <cstdint>
#include <vector>

#include "sh/sh.h"
#include "transfer/transfer.h"

namespace relight {

struct CpcaOptions {
  int clusters = 64;          // at most kMaxCpcaClusters; fewer when fewer pixels are non-zero
  int vectors = 8;            // PCA vectors per cluster (N); at most 3 order² (the full dimension)
  int kmeans_iterations = 4;  // Lloyd passes after k-means++ seeding (clusters by distance to the mean)
  int iterations = 12;        // CPCA passes (refit mean and vectors, reassign by reconstruction error)
  uint32_t seed = 0;          // k-means++ seeding: the same seed gives the same result
};

// Cluster ids are 16-bit; kNoCluster marks a pixel whose transfer is all zero (radiance 0).
inline constexpr int kMaxCpcaClusters = 65535;
inline constexpr uint16_t kNoCluster = 0xffff;

struct CpcaTransfer {
  int32_t order = 0;  // SH order of the transfer it was made from (0: nothing)
  int32_t vectors = 0;  // N
  int32_t paths = 0, bounces = 0;  // carried from the EnvTransfer
  uint32_t pixel_begin = 0, pixel_end = 0;  // the pixels it covers, as EnvTransfer's
  // Per cluster, its mean then its N orthonormal vectors, each stride() floats in EnvTransfer's
  // row layout (SH index major, R, G, B innermost): clusters() × (N + 1) × stride().
  std::vector<float> basis;
  std::vector<uint16_t> cluster;  // per pixel (rows()): its cluster or kNoCluster
  std::vector<float> weights;     // per pixel, N weights (0 for kNoCluster)
  bool present() const { return order > 0; }
  size_t rows() const { return pixel_end - pixel_begin; }
  size_t stride() const { return size_t(order) * order * 3; }
  size_t clusters() const { return stride() ? basis.size() / ((size_t(vectors) + 1) * stride()) : 0; }
  size_t bytes() const {
    return basis.size() * sizeof(float) + cluster.size() * sizeof(uint16_t) + weights.size() * sizeof(float);
  }
};

// How the compression went: the total squared reconstruction error sum_x |T_x − T'_x|² after
// each pass's assignment (k-means passes first, then CPCA), relative to sum_x |T_x|². It never
// increases: each assignment and each refit can only lower it.
struct CpcaReport {
  std::vector<double> pass_error;
  double error = 0;  // of the result (float weights and vectors), the same measure
  int passes = 0;    // CPCA passes run (fewer than asked when the assignment stopped changing)
};

// Compresses `t` (which must be present). Throws Error for options out of range.
CpcaTransfer compress_cpca(const EnvTransfer& t, const CpcaOptions& options, CpcaReport* report = nullptr);

// Each pixel's environment radiance as env_radiance (env/env_lighting.h) computes it, from the
// compressed transfer: equal to env_radiance(decompress(c), …) up to float rounding.
void cpca_radiance(const CpcaTransfer& c, size_t pixels, const sh::CoeffsRgb& l, std::vector<float>& rgb);

// The transfer the compressed one stands for (M_k + sum_j w_j B_k,j per pixel), for tests.
EnvTransfer decompress(const CpcaTransfer& c);

}  // namespace relight
