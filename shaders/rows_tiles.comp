#version 450
// The F multiply on CPU devices, one invocation per tile of RELIGHT_F_TILE pixels, a block of
// 2x4 (common.h): for each of the tile's entries (an index into the Haar coefficients of D' and one
// value per pixel), one coefficient fetch serves all eight pixels. Per pixel the same sum as
// rows.comp's (indirect = max(multiplier * sum_k value_k * coef[index_k], 0)), in another order:
// llvmpipe pays per fetch, and neighbouring pixels' rows share most of their indices (640x480
// Cornell box, K = 128: 263 entries a tile, 33 coefficient fetches a pixel instead of 128). RGB tiles (a pixel with several rows, or an RGB row) hold each pixel's
// multiplier times its rows' values as RGB floats.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
layout(binding = TILE_BIND_HEADERS) uniform usamplerBuffer headers_t;
layout(binding = TILE_BIND_INDICES) uniform usamplerBuffer indices_t;
layout(binding = TILE_BIND_VALUES_H) uniform usamplerBuffer values_h;
layout(binding = TILE_BIND_VALUES_F) uniform samplerBuffer values_f;
layout(binding = TILE_BIND_MULT) uniform samplerBuffer mult_t;
layout(binding = TILE_BIND_COEFS) uniform samplerBuffer coef_t;
layout(std430, binding = TILE_BIND_OUTPUT) writeonly buffer Output { vec4 result[]; };
layout(push_constant) uniform Push { TilesPush pc; };
layout(constant_id = TILE_SPEC_RGB) const uint kRgb = 0u;

vec3 acc[RELIGHT_F_TILE];

// Entry e, its coefficient c: every pixel's value times c.
void add_entry(uint e, vec3 c) {
  if (kRgb == 0u) {
    uvec4 v = texelFetch(values_h, int(e));
    vec2 a = unpackHalf2x16(v.x), b = unpackHalf2x16(v.y), d = unpackHalf2x16(v.z), f = unpackHalf2x16(v.w);
    acc[0] += c * a.x, acc[1] += c * a.y, acc[2] += c * b.x, acc[3] += c * b.y;
    acc[4] += c * d.x, acc[5] += c * d.y, acc[6] += c * f.x, acc[7] += c * f.y;
  } else {
    for (int j = 0; j < RELIGHT_F_TILE; ++j) acc[j] += c * texelFetch(values_f, int(e) * RELIGHT_F_TILE + j).xyz;
  }
}

vec3 coef(uint word, uint half_index) { return texelFetch(coef_t, int((word >> (16u * half_index)) & 0xffffu)).xyz; }

void main() {
  uint tile = gl_GlobalInvocationID.x;
  if (tile >= pc.tiles) return;
  uvec4 h = texelFetch(headers_t, int(tile));  // first pixel, first entry, entries (a multiple of 8), mask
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
  for (int j = 0; j < RELIGHT_F_TILE; ++j) {
    if ((h.w & (1u << j)) == 0u) continue;
    uint p = h.x + uint(j % RELIGHT_F_TILE_W) + uint(j / RELIGHT_F_TILE_W) * pc.width;
    vec3 m = kRgb == 0u ? texelFetch(mult_t, int(tile) * RELIGHT_F_TILE + j).xyz : vec3(1.0);
    result[p] = vec4(max(acc[j] * m, vec3(0.0)), 0.0);
  }
}
