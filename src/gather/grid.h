#pragma once
// A uniform hash grid over points, for fixed-radius neighbour queries (gather sample
// elimination, area probes, the transfer's interpolation kernel).
#include <array>
#include <cstdint>
#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "core/math.h"

namespace relight {

// Cell size = the query radius, so a ring of 1 covers every point within it.
class Grid {
 public:
  Grid(const std::vector<Vec3>& pts, const Vec3& lo, float cell) : lo_(lo), inv_(1.0f / cell) {
    std::vector<std::pair<uint64_t, uint32_t>> keyed(pts.size());
    for (uint32_t i = 0; i < pts.size(); ++i) keyed[i] = {key(cell_of(pts[i])), i};
    std::sort(keyed.begin(), keyed.end());
    order_.resize(pts.size());
    for (size_t i = 0; i < keyed.size(); ++i) {
      order_[i] = keyed[i].second;
      if (i == 0 || keyed[i].first != keyed[i - 1].first) ranges_[keyed[i].first] = {uint32_t(i), 0};
      ranges_[keyed[i].first].second++;
    }
  }
  std::array<int64_t, 3> cell_of(const Vec3& p) const {
    Vec3 q = (p - lo_) * inv_;
    return {int64_t(std::floor(q.x)), int64_t(std::floor(q.y)), int64_t(std::floor(q.z))};
  }
  static uint64_t key(const std::array<int64_t, 3>& c) {
    return (uint64_t(c[0] & 0x1fffff) << 42) | (uint64_t(c[1] & 0x1fffff) << 21) | uint64_t(c[2] & 0x1fffff);
  }
  // Calls f(index) for every point in the cells within `ring` of p's cell.
  template <class F>
  void for_near(const Vec3& p, int ring, F&& f) const {
    auto c = cell_of(p);
    for (int64_t dx = -ring; dx <= ring; ++dx)
      for (int64_t dy = -ring; dy <= ring; ++dy)
        for (int64_t dz = -ring; dz <= ring; ++dz) {
          auto it = ranges_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == ranges_.end()) continue;
          for (uint32_t k = it->second.first; k < it->second.first + it->second.second; ++k) f(order_[k]);
        }
  }

 private:
  Vec3 lo_;
  float inv_;
  std::vector<uint32_t> order_;
  std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> ranges_;
};

}  // namespace relight
