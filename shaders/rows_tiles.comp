#version 450
// The F multiply on CPU devices, one invocation per tile: up to RELIGHT_F_TILE rows ("slots")
// of the pixels of a 2x4 block (common.h). For each of the tile's entries (an index into the
// Haar coefficients of D' and one value per slot), one coefficient fetch serves all eight slots.
// Per row the same sum as rows.comp's (multiplier * sum_k value_k * coef[index_k]), in another
// order, and a pixel's rows (adjacent slots) summed before the clamp at 0: llvmpipe pays per
// fetch, and neighbouring pixels' rows share most of their indices (640x480 Cornell box, K =
// 128: 263 entries a tile, 33 coefficient fetches a pixel instead of 128). Scalar tiles hold a
// half an (entry, slot), RGB tiles (some slot an RGB row) three.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(binding = TILE_BIND_HEADERS) uniform usamplerBuffer headers_t;
layout(binding = TILE_BIND_INDICES) uniform usamplerBuffer indices_t;
layout(binding = TILE_BIND_VALUES) uniform usamplerBuffer values_t;
layout(binding = TILE_BIND_MULT) uniform samplerBuffer mult_t;
layout(binding = TILE_BIND_COEFS) uniform samplerBuffer coef_t;
layout(std430, binding = TILE_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(push_constant) uniform Push { TilesPush pc; };
layout(constant_id = TILE_SPEC_RGB) const uint kRgb = 0u;
layout(constant_id = TILE_SPEC_SNORM8) const uint kSnorm8 = 0u;

vec3 acc[RELIGHT_F_TILE];

// Entry e, its coefficient c: every slot's value times c.
void add_entry(uint e, vec3 c) {
  if (kSnorm8 == 1u) {
    // Slot j's value is byte j of the entry's two words (per channel in RGB tiles), over 127.
    if (kRgb == 0u) {
      uvec4 v = texelFetch(values_t, int(e));
      vec4 a = unpackSnorm4x8(v.x), b = unpackSnorm4x8(v.y);
      acc[0] += c * a.x, acc[1] += c * a.y, acc[2] += c * a.z, acc[3] += c * a.w;
      acc[4] += c * b.x, acc[5] += c * b.y, acc[6] += c * b.z, acc[7] += c * b.w;
    } else {
      uvec4 r = texelFetch(values_t, int(3u * e)), g = texelFetch(values_t, int(3u * e + 1u)),
            b = texelFetch(values_t, int(3u * e + 2u));
      vec4 r0 = unpackSnorm4x8(r.x), r1 = unpackSnorm4x8(r.y), g0 = unpackSnorm4x8(g.x), g1 = unpackSnorm4x8(g.y),
           b0 = unpackSnorm4x8(b.x), b1 = unpackSnorm4x8(b.y);
      for (int k = 0; k < 4; ++k) {
        acc[k] += c * vec3(r0[k], g0[k], b0[k]);
        acc[4 + k] += c * vec3(r1[k], g1[k], b1[k]);
      }
    }
    return;
  }
  if (kRgb == 0u) {
    uvec4 v = texelFetch(values_t, int(e));
    vec2 a = unpackHalf2x16(v.x), b = unpackHalf2x16(v.y), d = unpackHalf2x16(v.z), f = unpackHalf2x16(v.w);
    acc[0] += c * a.x, acc[1] += c * a.y, acc[2] += c * b.x, acc[3] += c * b.y;
    acc[4] += c * d.x, acc[5] += c * d.y, acc[6] += c * f.x, acc[7] += c * f.y;
  } else {
    uvec4 r = texelFetch(values_t, int(3u * e)), g = texelFetch(values_t, int(3u * e + 1u)),
          b = texelFetch(values_t, int(3u * e + 2u));
    for (int k = 0; k < 4; ++k) {
      vec2 rk = unpackHalf2x16(r[k]), gk = unpackHalf2x16(g[k]), bk = unpackHalf2x16(b[k]);
      acc[2 * k] += c * vec3(rk.x, gk.x, bk.x);
      acc[2 * k + 1] += c * vec3(rk.y, gk.y, bk.y);
    }
  }
}

vec3 coef(uint word, uint half_index) { return texelFetch(coef_t, int((word >> (16u * half_index)) & 0xffffu)).xyz; }

void main() {
  uint tile = gl_GlobalInvocationID.x;
  if (tile >= pc.tiles) return;
  uvec4 h = texelFetch(headers_t, int(tile));  // block origin, first entry, entries (a multiple of 8), slots
  for (int j = 0; j < RELIGHT_F_TILE; ++j) acc[j] = vec3(0.0);
  for (uint e = h.y; e < h.y + h.z; e += 8u) {
    uvec4 ip = texelFetch(indices_t, int(e / 8u));
    add_entry(e, coef(ip.x, 0u));
    add_entry(e + 1u, coef(ip.x, 1u));
    add_entry(e + 2u, coef(ip.y, 0u));
    add_entry(e + 3u, coef(ip.y, 1u));
    add_entry(e + 4u, coef(ip.z, 0u));
    add_entry(e + 5u, coef(ip.z, 1u));
    add_entry(e + 6u, coef(ip.w, 0u));
    add_entry(e + 7u, coef(ip.w, 1u));
  }
  // A pixel's slots are adjacent: its total is stored at its last slot.
  vec3 total = vec3(0.0);
  for (int j = 0; j < RELIGHT_F_TILE; ++j) {
    uint n = (h.w >> (4 * j)) & 15u, next = j + 1 < RELIGHT_F_TILE ? (h.w >> (4 * j + 4)) & 15u : 15u;
    total += acc[j] * texelFetch(mult_t, int(tile) * RELIGHT_F_TILE + j).xyz;
    if (n != 15u && next != n) {
      result[h.x + (n % RELIGHT_F_TILE_W + n / RELIGHT_F_TILE_W * pc.width) * pc.grid] = vec4(max(total, vec3(0.0)), 0.0);
      total = vec3(0.0);
    }
  }
}
