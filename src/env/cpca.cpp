#include "env/cpca.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include "core/error.h"

namespace relight {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The clustering's working state: the non-zero pixels' vectors (columns of `x`, the transfer's
// own floats), each one's cluster and squared reconstruction error, and every cluster's mean and
// vectors as columns of `model` (cluster k: column k(N+1) the mean, then its N vectors).
struct Clustering {
  Eigen::Map<const Eigen::MatrixXf> x;
  std::vector<uint32_t> rows;  // x's column of each non-zero pixel
  int clusters = 0, vectors = 0;
  MatrixXd model;
  std::vector<int> assigned;
  std::vector<double> error;
  std::vector<std::vector<uint32_t>> members;  // per cluster, indices into `rows`, ascending

  explicit Clustering(const EnvTransfer& t)
      : x(t.coeffs.data(), Eigen::Index(t.stride()), Eigen::Index(t.rows())) {}
  Eigen::Index dim() const { return x.rows(); }
  size_t points() const { return rows.size(); }
  auto point(size_t i) const { return x.col(rows[i]).cast<double>(); }
  auto mean(int k) { return model.col(Eigen::Index(k) * (vectors + 1)); }
  auto basis(int k) { return model.middleCols(Eigen::Index(k) * (vectors + 1) + 1, vectors); }
};

double uniform(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1p-53; }

// k-means++ (Arthur & Vassilvitskii 2007): the first mean a random pixel, each next one a pixel
// drawn with probability ∝ its squared distance to the nearest mean so far. Vectors stay zero.
void seed_means(Clustering& c, uint32_t seed) {
  std::mt19937_64 rng(seed);
  const size_t n = c.points();
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  size_t pick = std::min(n - 1, size_t(uniform(rng) * double(n)));
  for (int k = 0; k < c.clusters; ++k) {
    c.mean(k) = c.point(pick);
    const VectorXd m = c.mean(k);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) d2[i] = std::min(d2[i], (c.point(i) - m).squaredNorm());
    });
    const double total = std::accumulate(d2.begin(), d2.end(), 0.0);
    if (total <= 0) {  // every pixel is one of the means already: the rest repeat pixels in order
      pick = (pick + 1) % n;
      continue;
    }
    const double target = uniform(rng) * total;
    double run = 0;
    pick = n - 1;
    for (size_t i = 0; i < n; ++i)
      if ((run += d2[i]) > target && d2[i] > 0) {
        pick = i;
        break;
      }
  }
}

// Each pixel to the cluster whose mean and vectors reconstruct it best:
//   |x − M − B Bᵀ(x − M)|² = |x|² − 2 M·x + |M|² − |Bᵀx − BᵀM|²  (B orthonormal)
// with every cluster's M·x and Bᵀx from one product per block of pixels. A cluster left empty
// takes the worst-reconstructed pixel of a cluster that keeps others (it then reconstructs that
// pixel exactly). Returns whether any pixel changed cluster.
bool assign(Clustering& c) {
  const int stride = c.vectors + 1;
  const Eigen::Index dim = c.dim();
  VectorXd mean_norm2(c.clusters);
  MatrixXd basis_mean(std::max(c.vectors, 1), c.clusters);  // BᵀM per cluster
  for (int k = 0; k < c.clusters; ++k) {
    mean_norm2[k] = c.mean(k).squaredNorm();
    if (c.vectors) basis_mean.col(k) = c.basis(k).transpose() * c.mean(k);
  }
  const size_t n = c.points();
  std::vector<int> next(n);
  constexpr size_t kBlock = 256;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, (n + kBlock - 1) / kBlock), [&](const auto& r) {
    MatrixXd xb(dim, Eigen::Index(kBlock)), y;
    for (size_t b = r.begin(); b != r.end(); ++b) {
      const size_t i0 = b * kBlock, count = std::min(kBlock, n - i0);
      for (size_t j = 0; j < count; ++j) xb.col(Eigen::Index(j)) = c.point(i0 + j);
      y.noalias() = c.model.transpose() * xb.leftCols(Eigen::Index(count));
      for (size_t j = 0; j < count; ++j) {
        const double x2 = xb.col(Eigen::Index(j)).squaredNorm();
        double best = std::numeric_limits<double>::infinity();
        int best_k = 0;
        for (int k = 0; k < c.clusters; ++k) {
          const auto yk = y.col(Eigen::Index(j)).segment(Eigen::Index(k) * stride, stride);
          double e = x2 - 2 * yk[0] + mean_norm2[k];
          if (c.vectors) e -= (yk.tail(c.vectors) - basis_mean.col(k)).squaredNorm();
          if (e < best) best = e, best_k = k;
        }
        next[i0 + j] = best_k;
        c.error[i0 + j] = std::max(best, 0.0);
      }
    }
  });
  bool changed = next != c.assigned;
  c.assigned = std::move(next);
  for (auto& m : c.members) m.clear();
  for (size_t i = 0; i < n; ++i) c.members[size_t(c.assigned[i])].push_back(uint32_t(i));
  for (int k = 0; k < c.clusters; ++k) {
    if (!c.members[size_t(k)].empty()) continue;
    size_t worst = n;
    for (size_t i = 0; i < n; ++i)
      if (c.members[size_t(c.assigned[i])].size() > 1 && (worst == n || c.error[i] > c.error[worst]))
        worst = i;
    if (worst == n) break;  // (cannot happen while clusters ≤ points)
    auto& from = c.members[size_t(c.assigned[worst])];
    from.erase(std::find(from.begin(), from.end(), uint32_t(worst)));
    c.members[size_t(k)].push_back(uint32_t(worst));
    c.assigned[worst] = k, c.error[worst] = 0, changed = true;
  }
  return changed;
}

// The principal vectors of a cluster's centred points (columns of `centred`, fewer than their
// dimension): the left singular vectors, those of a non-negligible singular value only (the
// rest would not be orthonormal to the data's span), the rest of `out` zero.
void principal_vectors_svd(const MatrixXd& centred, Eigen::Ref<MatrixXd> out) {
  out.setZero();
  const Eigen::BDCSVD<MatrixXd> svd(centred, Eigen::ComputeThinU);
  const VectorXd& s = svd.singularValues();
  for (Eigen::Index j = 0; j < std::min(out.cols(), s.size()); ++j)
    if (s[j] > 1e-12 * s[0]) out.col(j) = svd.matrixU().col(j);
}

// Refits cluster k to its members: their mean, and (with vectors) the top eigenvectors of their
// scatter matrix — accumulated block by block when there are more members than dimensions.
void fit_cluster(Clustering& c, int k, bool with_vectors) {
  const auto& members = c.members[size_t(k)];
  const Eigen::Index dim = c.dim();
  VectorXd mean = VectorXd::Zero(dim);
  for (uint32_t i : members) mean += c.point(i);
  mean /= double(members.size());
  c.mean(k) = mean;
  if (!with_vectors || c.vectors == 0) return;
  const Eigen::Index m = Eigen::Index(members.size());
  if (m <= dim) {
    MatrixXd centred(dim, m);
    for (Eigen::Index j = 0; j < m; ++j) centred.col(j) = c.point(members[size_t(j)]) - mean;
    principal_vectors_svd(centred, c.basis(k));
    return;
  }
  MatrixXd scatter = MatrixXd::Zero(dim, dim);
  constexpr Eigen::Index kBlock = 512;
  MatrixXd block(dim, kBlock);
  for (Eigen::Index j0 = 0; j0 < m; j0 += kBlock) {
    const Eigen::Index count = std::min(kBlock, m - j0);
    for (Eigen::Index j = 0; j < count; ++j) block.col(j) = c.point(members[size_t(j0 + j)]) - mean;
    scatter.selfadjointView<Eigen::Lower>().rankUpdate(block.leftCols(count));
  }
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(scatter.selfadjointView<Eigen::Lower>());
  // Eigenvalues ascending: the N largest are the last columns.
  for (int j = 0; j < c.vectors; ++j) c.basis(k).col(j) = eig.eigenvectors().col(dim - 1 - j);
}

void fit(Clustering& c, bool with_vectors) {
  tbb::parallel_for(0, c.clusters, [&](int k) { fit_cluster(c, k, with_vectors); });
}

double total_error(const Clustering& c) { return std::accumulate(c.error.begin(), c.error.end(), 0.0); }

// The result: floats, each pixel's weights Bᵀ(x − M) on its cluster's vectors.
CpcaTransfer pack(const EnvTransfer& t, Clustering& c) {
  CpcaTransfer out;
  out.order = t.order, out.vectors = c.vectors, out.paths = t.paths, out.bounces = t.bounces;
  out.pixel_begin = t.pixel_begin, out.pixel_end = t.pixel_end;
  out.basis.resize(size_t(c.model.size()));
  Eigen::Map<Eigen::MatrixXf>(out.basis.data(), c.model.rows(), c.model.cols()) = c.model.cast<float>();
  out.cluster.assign(t.rows(), kNoCluster);
  out.weights.assign(t.rows() * size_t(c.vectors), 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, c.points(), 256), [&](const auto& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const int k = c.assigned[i];
      const size_t row = c.rows[i];
      out.cluster[row] = uint16_t(k);
      if (c.vectors == 0) continue;
      const VectorXd w = c.basis(k).transpose() * (c.point(i) - c.mean(k));
      for (int j = 0; j < c.vectors; ++j) out.weights[row * size_t(c.vectors) + size_t(j)] = float(w[j]);
    }
  });
  return out;
}

}  // namespace

CpcaTransfer compress_cpca(const EnvTransfer& t, const CpcaOptions& o, CpcaReport* report) {
  if (!t.present()) throw Error("CPCA: the transfer has no environment part");
  const int dim = int(t.stride());
  if (o.clusters < 1 || o.clusters > kMaxCpcaClusters)
    throw Error("CPCA: clusters must be 1 … " + std::to_string(kMaxCpcaClusters) + ", not " +
                std::to_string(o.clusters));
  if (o.vectors < 0 || o.vectors > dim)
    throw Error("CPCA: vectors must be 0 … " + std::to_string(dim) + " (3 order²), not " +
                std::to_string(o.vectors));
  if (o.iterations < 0 || o.kmeans_iterations < 0) throw Error("CPCA: iteration counts must be ≥ 0");
  if (t.coeffs.size() != t.rows() * t.stride())
    throw Error("CPCA: the transfer's coefficients do not match its rows");

  Clustering c(t);
  for (size_t r = 0; r < t.rows(); ++r)
    if (c.x.col(Eigen::Index(r)).cwiseAbs().maxCoeff() > 0) c.rows.push_back(uint32_t(r));
  c.vectors = o.vectors;
  c.clusters = int(std::min(c.points(), size_t(o.clusters)));
  c.model = MatrixXd::Zero(dim, Eigen::Index(c.clusters) * (c.vectors + 1));
  c.assigned.assign(c.points(), -1);
  c.error.assign(c.points(), 0);
  c.members.resize(size_t(c.clusters));
  double energy = 0;
  for (size_t i = 0; i < c.points(); ++i) energy += double(c.x.col(c.rows[i]).cast<double>().squaredNorm());
  CpcaReport rep;
  if (c.clusters > 0) {
    // k-means on the means alone (vectors zero), then CPCA proper.
    seed_means(c, o.seed);
    assign(c);
    rep.pass_error.push_back(total_error(c) / energy);
    for (int i = 0; i < o.kmeans_iterations; ++i) {
      fit(c, false);
      const bool changed = assign(c);
      rep.pass_error.push_back(total_error(c) / energy);
      if (!changed) break;
    }
    for (int i = 0; i < o.iterations; ++i) {
      fit(c, true);
      const bool changed = assign(c);
      rep.pass_error.push_back(total_error(c) / energy);
      ++rep.passes;
      if (!changed) break;
    }
    fit(c, true);
  }
  CpcaTransfer out = pack(t, c);
  if (report) {
    const EnvTransfer back = decompress(out);
    double e = 0;
    for (size_t i = 0; i < t.coeffs.size(); ++i) {
      const double d = double(back.coeffs[i]) - double(t.coeffs[i]);
      e += d * d;
    }
    rep.error = energy > 0 ? e / energy : 0;
    *report = std::move(rep);
  }
  return out;
}

std::vector<float> cpca_project(const CpcaTransfer& c, const sh::CoeffsRgb& l) {
  if (!c.present()) return {};
  const int n2 = c.order * c.order;
  if (l.rows() < n2)
    throw Error("environment lighting of order " + std::to_string(sh::order_of(l.rows())) +
                " is lower than the compressed transfer's " + std::to_string(c.order));
  // Once a frame: every cluster's mean and vectors against the lighting, channel by channel.
  const size_t stride = c.stride(), per = size_t(c.vectors) + 1, columns = c.clusters() * per;
  std::vector<float> proj(columns * 3);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 16), [&](const auto& r) {
    for (size_t v = r.begin(); v != r.end(); ++v) {
      const float* b = &c.basis[v * stride];
      double acc[3] = {0, 0, 0};
      for (int k = 0; k < n2; ++k)
        for (int ch = 0; ch < 3; ++ch) acc[ch] += double(b[size_t(k) * 3 + size_t(ch)]) * l(k, ch);
      for (int ch = 0; ch < 3; ++ch) proj[v * 3 + size_t(ch)] = float(acc[ch]);
    }
  });
  return proj;
}

void cpca_radiance(const CpcaTransfer& c, size_t pixels, const sh::CoeffsRgb& l, std::vector<float>& rgb) {
  rgb.assign(pixels * 3, 0.0f);
  if (!c.present()) return;
  if (c.pixel_end > pixels) throw Error("environment transfer rows are outside the film");
  const std::vector<float> proj = cpca_project(c, l);
  const size_t per = size_t(c.vectors) + 1;
  // Each pixel: its cluster's mean term plus N weighted vector terms.
  const size_t n = size_t(c.vectors);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, c.rows(), 2048), [&](const auto& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      const uint16_t k = c.cluster[p];
      if (k == kNoCluster) continue;
      const float* pr = &proj[size_t(k) * per * 3];
      const float* w = c.weights.data() + p * n;  // (no weights at all when N = 0)
      float acc[3] = {pr[0], pr[1], pr[2]};
      for (size_t j = 0; j < n; ++j)
        for (int ch = 0; ch < 3; ++ch) acc[ch] += w[j] * pr[(j + 1) * 3 + size_t(ch)];
      for (int ch = 0; ch < 3; ++ch) rgb[(c.pixel_begin + p) * 3 + size_t(ch)] = std::max(acc[ch], 0.0f);
    }
  });
}

EnvTransfer decompress(const CpcaTransfer& c) {
  EnvTransfer t;
  t.order = c.order, t.paths = c.paths, t.bounces = c.bounces;
  t.pixel_begin = c.pixel_begin, t.pixel_end = c.pixel_end;
  const size_t stride = c.stride(), per = size_t(c.vectors) + 1, n = size_t(c.vectors);
  t.coeffs.assign(c.rows() * stride, 0.0f);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, c.rows(), 256), [&](const auto& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      const uint16_t k = c.cluster[p];
      if (k == kNoCluster) continue;
      float* row = &t.coeffs[p * stride];
      const float* m = &c.basis[size_t(k) * per * stride];
      std::copy(m, m + stride, row);
      for (size_t j = 0; j < n; ++j) {
        const float w = c.weights[p * n + j];
        const float* b = m + (j + 1) * stride;
        for (size_t i = 0; i < stride; ++i) row[i] += w * b[i];
      }
    }
  });
  return t;
}

}  // namespace relight
