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
// (CpcaTransfer, kMaxCpcaClusters and kNoCluster: transfer/transfer.h, which stores them.)

struct CpcaReport {
  std::vector<double> pass_error;
  double error = 0;  // of the result (float weights and vectors), the same measure
  int passes = 0;    // CPCA passes run (fewer than asked when the assignment stopped changing)
};

// Compresses `t` (which must be present). Throws Error for options out of range.
CpcaTransfer compress_cpca(const EnvTransfer& t, const CpcaOptions& options, CpcaReport* report = nullptr);

// Each pixel's environment radiance as env_radiance (env/env_lighting.h) computes it, from the
// compressed transfer: equal to env_radiance(decompress(c), …) up to float rounding.
// Each cluster's mean and vectors projected on the lighting: clusters() x (N + 1) x 3 floats
// (R, G, B innermost): the once-a-frame part of cpca_radiance (the GPU path uploads it).
std::vector<float> cpca_project(const CpcaTransfer& c, const sh::CoeffsRgb& l);
void cpca_radiance(const CpcaTransfer& c, size_t pixels, const sh::CoeffsRgb& l, std::vector<float>& rgb);

// The transfer the compressed one stands for (M_k + sum_j w_j B_k,j per pixel), for tests.
EnvTransfer decompress(const CpcaTransfer& c);

}  // namespace relight
