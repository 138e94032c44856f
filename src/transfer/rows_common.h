// The decode of the packed words of F and M rows (transfer/transfer.h), written once in the
// common subset of C++ and GLSL (core/cpu_gpu.h) for the CPU relighting path, the F tiles
// (transfer/f_tiles.cpp) and shaders/rows.comp (and a coarse-grid level's upsampling,
// for the CPU path and shaders/composite.comp):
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

// A coarse-grid level's upsampling (transfer/coarse_grid.h, UpsampleEntry): the weight of
// corner k from the entry's weights word (unorm8 each, byte k), and the pixel's own directional
// albedo from its two half words (R | G << 16, B).
RL_INLINE float upsample_weight(uint weights, uint k) { return float((weights >> (8u * k)) & 255u) / 255.0f; }
RL_INLINE vec3 upsample_albedo(uint rg, uint b) {
  return vec3(RL_HALF_TO_FLOAT(rg & 0xffffu), RL_HALF_TO_FLOAT(rg >> 16u), RL_HALF_TO_FLOAT(b & 0xffffu));
}

#undef RL_HALF_TO_FLOAT
#ifdef __cplusplus
}  // namespace relight
#endif

#endif
