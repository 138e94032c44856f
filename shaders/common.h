// Shared by C++ (src/gpu) and GLSL (shaders/*.comp): bindings, workgroup sizes and push
// constants, written once. Every struct is std430/scalar-compatible with explicit padding;
// the C++ side static_asserts their sizes.
#ifndef RELIGHT_SHADERS_COMMON_H
#define RELIGHT_SHADERS_COMMON_H

#ifdef __cplusplus
#include <cstdint>
namespace relight::gpu {
using uint = uint32_t;
#endif

// Workgroup sizes (local_size_x) of every compute pass.
#define RELIGHT_WG 64

// Haar pass (haar_forward.comp): one level of the tree, bottom-up.
// bindings: 0 nodes (HaarNode[]), 1 level node ids (uint[]), 2 input D (vec4 per sample),
//           3 scaling scratch (vec4 per node), 4 output coefficients (vec4 per coefficient)
#define HAAR_BIND_NODES 0
#define HAAR_BIND_LEVEL 1
#define HAAR_BIND_INPUT 2
#define HAAR_BIND_SCRATCH 3
#define HAAR_BIND_OUTPUT 4
struct HaarNode {
  int left;    // -1 for a leaf
  int right;
  uint leaf;   // sample index (leaves)
  uint coef;   // coefficient index (internal nodes)
  float a;     // sqrt(n_L / n)
  float b;     // sqrt(n_R / n)
  uint pad0;
  uint pad1;
};
struct HaarPush {
  uint first;  // first entry of this level in the level list
  uint count;  // nodes in this level
  uint leaves; // 1: this dispatch initializes leaves from the input
  uint pad;
};

// Row multiply (rows.comp): rows of packed words (see src/transfer/transfer.h).
// bindings: 0 row headers (RowHeader[]), 1 words (uint[]), 2 Haar coefficients of the input
//           (vec4 per coefficient), 3 output (vec4 per target), 4 addend (vec4 per target)
#define ROWS_BIND_HEADERS 0
#define ROWS_BIND_WORDS 1
#define ROWS_BIND_COEFS 2
#define ROWS_BIND_OUTPUT 3
#define ROWS_BIND_ADDEND 4
struct RowHeader {
  uint word_begin;
  uint word_end;
  uint channels;  // 1 or 3
  uint target;
  float mr, mg, mb;  // multiplier
  uint pad;
};
// One invocation per target; a target's rows are [row_begin[t], row_begin[t+1]).
#define ROWS_BIND_TARGET_ROWS 5
struct RowsPush {
  uint targets;
  uint clamp_negative;  // 1: clamp the sum at 0 (indirect radiance); 0: add to the addend (M)
  uint pad0;
  uint pad1;
};

#ifdef __cplusplus
}  // namespace relight::gpu
#endif
#endif
