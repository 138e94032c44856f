#pragma once
// A flat BVH over the scene's triangles for shadow rays in compute shaders (the fallback where
// the device has no ray queries; lavapipe has none). Built on the CPU once, uploaded once.
#include <cstdint>
#include <vector>

#include "core/math.h"

namespace relight::gpu {

// 32 bytes, in depth-first order (a node, its left subtree, its right subtree), so that shadow
// rays walk it without a stack: internal (count == 0): on a box hit go on to this + 1 (the left
// child), on a miss to `index`, the node after its subtree; leaf: triangles [index, index +
// count), then this + 1 either way. The walk ends at the node count.
struct BvhNode {
  float lo[3];
  uint32_t index;
  float hi[3];
  uint32_t count;
};
static_assert(sizeof(BvhNode) == 32);

// 48 bytes: v0, e1 = v1 - v0, e2 = v2 - v0 (w unused).
struct BvhTriangle {
  float v0[4], e1[4], e2[4];
};
static_assert(sizeof(BvhTriangle) == 48);

struct Bvh {
  std::vector<BvhNode> nodes;
  std::vector<BvhTriangle> triangles;
  int depth = 0;
};

// positions + index triples; binned SAH, at most 4 triangles a leaf.
Bvh build_bvh(const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices);

}  // namespace relight::gpu
