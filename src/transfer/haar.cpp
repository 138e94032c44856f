#include "transfer/haar.h"

#include <cmath>

#include "core/error.h"

namespace relight {

HaarBasis::HaarBasis(const std::vector<GatherNode>& nodes) {
  if (nodes.empty()) throw Error("gather hierarchy is empty");
  leaves_ = nodes[0].count;
  nodes_.resize(nodes.size());
  support_.assign(leaves_, 0);
  support_[0] = static_cast<uint32_t>(leaves_);
  uint32_t next = 1;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const GatherNode& g = nodes[i];
    Node& n = nodes_[i];
    n.left = g.left;
    n.right = g.right;
    n.leaf = g.first;
    n.coef = 0;
    n.a = n.b = 0;
    if (!g.leaf()) {
      // Children come after their parent in node order (pre-order build).
      if (g.left <= static_cast<int32_t>(i) || g.right <= static_cast<int32_t>(i))
        throw Error("gather hierarchy is not in pre-order");
      float nl = static_cast<float>(nodes[g.left].count), nr = static_cast<float>(nodes[g.right].count);
      n.a = std::sqrt(nl / (nl + nr));
      n.b = std::sqrt(nr / (nl + nr));
      if (next >= leaves_) throw Error("gather hierarchy has more internal nodes than leaves - 1");
      n.coef = next++;
      support_[n.coef] = g.count;
    }
  }
  if (next != leaves_) throw Error("gather hierarchy is not a full binary tree");
}

void HaarBasis::forward(const float* in, float* out, std::vector<float>& s) const {
  s.resize(nodes_.size());
  for (size_t i = nodes_.size(); i-- > 0;) {
    const Node& n = nodes_[i];
    if (n.left < 0) {
      s[i] = in[n.leaf];
      continue;
    }
    float sl = s[n.left], sr = s[n.right];
    s[i] = n.a * sl + n.b * sr;
    out[n.coef] = n.b * sl - n.a * sr;
  }
  out[0] = s[0];
}

void HaarBasis::inverse(const float* in, float* out, std::vector<float>& s) const {
  s.resize(nodes_.size());
  s[0] = in[0];
  for (size_t i = 0; i < nodes_.size(); ++i) {
    const Node& n = nodes_[i];
    if (n.left < 0) {
      out[n.leaf] = s[i];
      continue;
    }
    float d = in[n.coef];
    s[n.left] = n.a * s[i] + n.b * d;
    s[n.right] = n.b * s[i] - n.a * d;
  }
}

}  // namespace relight
