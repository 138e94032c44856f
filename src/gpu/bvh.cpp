#include "gpu/bvh.h"

#include <algorithm>
#include <numeric>

namespace relight::gpu {

namespace {
struct Box {
  Vec3 lo{INFINITY}, hi{-INFINITY};
  void grow(const Vec3& p) { lo = vmin(lo, p), hi = vmax(hi, p); }
  void grow(const Box& b) { lo = vmin(lo, b.lo), hi = vmax(hi, b.hi); }
  float area() const {
    if (lo.x > hi.x) return 0;
    Vec3 d = hi - lo;
    return 2 * (d.x * d.y + d.y * d.z + d.z * d.x);
  }
};

struct Builder {
  std::vector<Box> boxes;
  std::vector<Vec3> centers;
  std::vector<uint32_t> order;
  Bvh out;

  int build(uint32_t first, uint32_t count, int depth) {
    out.depth = std::max(out.depth, depth);
    uint32_t id = static_cast<uint32_t>(out.nodes.size());
    out.nodes.push_back({});
    Box bounds, cb;
    for (uint32_t i = first; i < first + count; ++i) bounds.grow(boxes[order[i]]), cb.grow(centers[order[i]]);
    auto leaf = [&] {
      BvhNode& n = out.nodes[id];
      for (int k = 0; k < 3; ++k) n.lo[k] = bounds.lo[k], n.hi[k] = bounds.hi[k];
      n.index = first;
      n.count = count;
      return static_cast<int>(id);
    };
    if (count <= 4 || depth > 60) return leaf();
    // Binned SAH over the widest centroid axis.
    int axis = 0;
    Vec3 ext = cb.hi - cb.lo;
    if (ext.y > ext[axis]) axis = 1;
    if (ext.z > ext[axis]) axis = 2;
    if (!(ext[axis] > 0)) return leaf();
    constexpr int kBins = 16;
    Box bin_box[kBins];
    int bin_count[kBins] = {};
    auto bin_of = [&](uint32_t t) {
      int b = static_cast<int>((centers[t][axis] - cb.lo[axis]) / ext[axis] * kBins);
      return std::clamp(b, 0, kBins - 1);
    };
    for (uint32_t i = first; i < first + count; ++i) {
      int b = bin_of(order[i]);
      bin_box[b].grow(boxes[order[i]]);
      bin_count[b]++;
    }
    float best = INFINITY;
    int split = -1;
    for (int s = 1; s < kBins; ++s) {
      Box l, r;
      int nl = 0, nr = 0;
      for (int b = 0; b < s; ++b) l.grow(bin_box[b]), nl += bin_count[b];
      for (int b = s; b < kBins; ++b) r.grow(bin_box[b]), nr += bin_count[b];
      if (!nl || !nr) continue;
      float cost = l.area() * nl + r.area() * nr;
      if (cost < best) best = cost, split = s;
    }
    if (split < 0 || best >= bounds.area() * count) return leaf();
    auto mid = std::partition(order.begin() + first, order.begin() + first + count,
                              [&](uint32_t t) { return bin_of(t) < split; });
    uint32_t nl = static_cast<uint32_t>(mid - (order.begin() + first));
    build(first, nl, depth + 1);
    build(first + nl, count - nl, depth + 1);
    BvhNode& n = out.nodes[id];
    for (int k = 0; k < 3; ++k) n.lo[k] = bounds.lo[k], n.hi[k] = bounds.hi[k];
    n.index = static_cast<uint32_t>(out.nodes.size());  // past its subtree
    n.count = 0;
    return static_cast<int>(id);
  }
};
}  // namespace

Bvh build_bvh(const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices) {
  Builder b;
  const uint32_t n = static_cast<uint32_t>(indices.size() / 3);
  b.boxes.resize(n);
  b.centers.resize(n);
  for (uint32_t t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) b.boxes[t].grow(positions[indices[3 * t + k]]);
    b.centers[t] = (b.boxes[t].lo + b.boxes[t].hi) * 0.5f;
  }
  b.order.resize(n);
  std::iota(b.order.begin(), b.order.end(), 0u);
  if (n) b.build(0, n, 0);
  b.out.triangles.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t t = b.order[i];
    Vec3 v0 = positions[indices[3 * t]], v1 = positions[indices[3 * t + 1]], v2 = positions[indices[3 * t + 2]];
    Vec3 e1 = v1 - v0, e2 = v2 - v0;
    b.out.triangles[i] = {{v0.x, v0.y, v0.z, 0}, {e1.x, e1.y, e1.z, 0}, {e2.x, e2.y, e2.z, 0}};
  }
  return std::move(b.out);
}

}  // namespace relight::gpu
