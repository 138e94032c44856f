// The decode of the packed words of F and M rows (transfer/transfer.h), written once in the
// common subset of C++ and GLSL (core/cpu_gpu.h) for the CPU relighting path, the GPU library's
// F tiles (gpu/transfer_gpu.cpp) and shaders/rows.comp:
//   1 channel:  a = index << 16 | half(value)
//   3 channels: a = index << 16 | half(R),  b = half(G) << 16 | half(B)
// half: IEEE binary16 bits (transfer/half.h; GLSL's unpackHalf2x16 reads the same bits).
#ifndef RELIGHT_TRANSFER_ROWS_COMMON_H
#define RELIGHT_TRANSFER_ROWS_COMMON_H

#include "core/cpu_gpu.h"

#ifdef __cplusplus
#include "transfer/half.h"
namespace relight {
#define RL_HALF_TO_FLOAT(h) half_to_float(static_cast<uint16_t>(h))
#else
#define RL_HALF_TO_FLOAT(h) unpackHalf2x16(h).x
#endif

// The coefficient's index (of the Haar coefficients over the gather samples), from its first word.
RL_INLINE uint row_index(uint a) { return a >> 16u; }
// The binary16 bits of its value (scalar rows) or R (RGB rows), from its first word.
RL_INLINE uint row_half(uint a) { return a & 0xffffu; }
// RGB rows: the binary16 bits of G and B, from its second word.
RL_INLINE uint row_half_g(uint b) { return b >> 16u; }
RL_INLINE uint row_half_b(uint b) { return b & 0xffffu; }

// The value of a scalar row's coefficient (or the R of an RGB row's).
RL_INLINE float row_scalar(uint a) { return RL_HALF_TO_FLOAT(row_half(a)); }
// An RGB row's coefficient (R, G, B) from its two words.
RL_INLINE vec3 row_rgb(uint a, uint b) {
  return vec3(RL_HALF_TO_FLOAT(row_half(a)), RL_HALF_TO_FLOAT(row_half_g(b)), RL_HALF_TO_FLOAT(row_half_b(b)));
}

#undef RL_HALF_TO_FLOAT
#ifdef __cplusplus
}  // namespace relight
#endif

#endif
