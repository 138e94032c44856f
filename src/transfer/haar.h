#pragma once
// Orthonormal Haar wavelets on the gather hierarchy (unbalanced where the tree is).
//
// For an internal node with n leaves, n_L on the left and n_R on the right:
//   scaling  phi = 1/sqrt(n) on its leaves
//   wavelet  psi = +sqrt(n_R / (n n_L)) on the left leaves, -sqrt(n_L / (n n_R)) on the right.
// The root's phi and one psi per internal node (N - 1 of them) form an orthonormal basis W of
// R^N, so r . D = (W r) . (W D). With a = sqrt(n_L / n), b = sqrt(n_R / n) each level is the
// rotation  s = a s_L + b s_R,  d = b s_L - a s_R  (inverse: s_L = a s + b d, s_R = b s - a d),
// which makes both transforms O(N).
// Coefficient 0 is the root's scaling coefficient; coefficient k >= 1 is the wavelet of the
// k-th internal node in node order (coarse to fine along every branch).
#include <cstdint>
#include <vector>

#include "gather/gather_samples.h"

namespace relight {

class HaarBasis {
 public:
  explicit HaarBasis(const std::vector<GatherNode>& nodes);
  size_t size() const { return leaves_; }
  // `in` in sample (leaf) order -> `out` coefficients; both of size(); `scratch` >= nodes.
  void forward(const float* in, float* out, std::vector<float>& scratch) const;
  void inverse(const float* in, float* out, std::vector<float>& scratch) const;
  // Number of leaves (gather samples) under coefficient k's support.
  uint32_t support(size_t k) const { return support_[k]; }

  // The tree as the transforms use it (node order = GatherNode order): what the GPU uploads.
  struct Node {
    int32_t left, right;  // -1 for leaves
    uint32_t leaf;        // sample index for leaves
    uint32_t coef;        // coefficient index for internal nodes
    float a, b;           // sqrt(n_L / n), sqrt(n_R / n)
  };
  const std::vector<Node>& nodes() const { return nodes_; }

 private:
  std::vector<Node> nodes_;
  std::vector<uint32_t> support_;
  size_t leaves_ = 0;
};

}  // namespace relight
