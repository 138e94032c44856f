#include "transfer/f_tiles.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"
#include "transfer/half.h"
#include "transfer/rows_common.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define RELIGHT_TILES_X86 1
#endif

namespace relight {

namespace {
// Numbers the distinct (index, occurrence in the slot) pairs of one tile's slots in order of first
// appearance (the same order on every run). Reused from tile to tile.
class TileEntries {
 public:
  // The entry of `index` at its next occurrence in the current slot.
  uint32_t entry(uint32_t index) {
    const uint32_t k = seen_[index]++;
    if (k == 0) {
      seen_list_.push_back(index);
      if (first_[index] < 0) {
        first_[index] = static_cast<int32_t>(count_++);
        used_.push_back(index);
      }
      return static_cast<uint32_t>(first_[index]);
    }
    for (const auto& x : extra_)
      if (x[0] == index && x[1] == k) return x[2];
    extra_.push_back({index, k, count_});
    return count_++;
  }
  uint32_t count() const { return count_; }
  void next_slot() {
    for (uint32_t i : seen_list_) seen_[i] = 0;
    seen_list_.clear();
  }
  void next_tile() {
    next_slot();
    for (uint32_t i : used_) first_[i] = -1;
    used_.clear();
    extra_.clear();
    count_ = 0;
  }

 private:
  std::vector<int32_t> first_ = std::vector<int32_t>(65536, -1);
  std::vector<uint32_t> seen_ = std::vector<uint32_t>(65536, 0);
  std::vector<uint32_t> used_, seen_list_;
  std::vector<std::array<uint32_t, 3>> extra_;  // (index, occurrence, entry) beyond the first
  uint32_t count_ = 0;
};

}  // namespace

FTiles make_f_tiles(const RowSet& F, size_t width, size_t height, size_t limit, size_t grid, bool snorm8,
                    size_t max_bytes) {
  constexpr uint32_t T = RELIGHT_F_TILE, TW = RELIGHT_F_TILE_W, TH = T / TW;
  static_assert(T == 8, "a tile's slot pixels are eight nibbles of one word");
  const size_t pixels = width * height;
  const size_t cells_x = (width + grid - 1) / grid, cells_y = (height + grid - 1) / grid;
  const size_t blocks_x = (cells_x + TW - 1) / TW, blocks_y = (cells_y + TH - 1) / TH;
  // Block b's pixel n (row-major within the block), or `pixels` outside the image.
  auto pixel_of = [&](size_t b, uint32_t n) {
    const size_t x = b % blocks_x * TW + n % TW, y = b / blocks_x * TH + n / TW;
    return x < cells_x && y < cells_y ? y * grid * width + x * grid : pixels;
  };
  const std::vector<uint32_t> first = F.target_first(pixels, "F tiles");  // each pixel's rows
  for (size_t p = 0; p < pixels; ++p)
    if (first[p + 1] - first[p] > T) return {};
  for (size_t r = 1; r < F.rows(); ++r)
    if (F.info[r].target < F.info[r - 1].target) return {};  // (first[] indexes rows in target order)
  // The tiles: a block and its slots' pixels, a nibble a slot (kNoSlot: unused, at the end).
  constexpr uint32_t kNoSlot = 15;
  struct Tile {
    uint32_t block, slots;
  };
  std::vector<Tile> tiles;
  for (size_t b = 0; b < blocks_x * blocks_y; ++b) {
    uint32_t slots = ~0u, used = 0;
    for (uint32_t n = 0; n < T; ++n) {
      const size_t p = pixel_of(b, n);
      const uint32_t rows = p < pixels ? first[p + 1] - first[p] : 0;
      if (used + rows > T) {
        tiles.push_back({static_cast<uint32_t>(b), slots});
        slots = ~0u, used = 0;
      }
      for (uint32_t r = 0; r < rows; ++r, ++used) slots = (slots & ~(15u << (4 * used))) | n << (4 * used);
    }
    if (used > 0) tiles.push_back({static_cast<uint32_t>(b), slots});
  }
  // Calls f(slot, row) for each of the tile's slots.
  auto for_slots = [&](const Tile& t, const auto& f) {
    for (uint32_t j = 0; j < T;) {
      const uint32_t n = t.slots >> (4 * j) & 15u;
      if (n == kNoSlot) break;
      const size_t p = pixel_of(t.block, n);
      for (uint32_t r = first[p]; r < first[p + 1]; ++r, ++j) f(j, r);
    }
  };
  auto step = [&](uint32_t r) -> uint64_t { return F.info[r].channels == 1 ? 1 : 2; };
  // Runs body(tile index, entries) over every tile in parallel, entries fresh for each tile.
  auto for_tiles = [&](const auto& body) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
      TileEntries entries;
      for (size_t i = range.begin(); i < range.end(); ++i) {
        body(i, entries);
        entries.next_tile();
      }
    });
  };
  // Pass 1: each tile's kind and entry count.
  std::vector<uint8_t> kind(tiles.size(), 0);
  std::vector<uint32_t> count(tiles.size(), 0);
  for_tiles([&](size_t i, TileEntries& entries) {
    for_slots(tiles[i], [&](uint32_t, uint32_t r) {
      if (F.info[r].channels != 1) kind[i] = 1;
      entries.next_slot();
      for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += step(r)) entries.entry(row_index(F.words[w]));
    });
    count[i] = (entries.count() + 7) / 8 * 8;
  });
  FTiles out;
  out.width = width, out.grid = grid;
  std::vector<uint32_t> in_kind(tiles.size(), 0);
  std::vector<uint64_t> entry_begin(tiles.size(), 0);
  for (size_t i = 0; i < tiles.size(); ++i) {
    FTiles::Kind& k = out.kind[kind[i]];
    if (k.entries + count[i] > UINT32_MAX) return {};  // (past 32-bit tile offsets: F stays rows)
    in_kind[i] = static_cast<uint32_t>(k.tiles());
    entry_begin[i] = k.entries;
    k.headers.insert(k.headers.end(), {static_cast<uint32_t>(pixel_of(tiles[i].block, 0)),
                                       static_cast<uint32_t>(k.entries), count[i], tiles[i].slots});
    k.entries += count[i];
  }
  // Every array within the texel limit and all within the byte budget, checked before anything
  // large is allocated.
  bool fits = true;
  double bytes = 0;
  for (int c = 0; c < 2; ++c) {
    const FTiles::Kind& k = out.kind[c];
    fits = fits && k.tiles() <= limit && k.entries / 8 <= limit && k.entries * (c == 0 ? 1 : 3) <= limit &&
           k.tiles() * T <= limit;
    bytes += 4.0 * (4.0 * k.tiles() + k.entries / 2.0 + double(k.entries) * (c == 0 ? 1 : 3) * (snorm8 ? 2 : 4) +
                    4.0 * T * k.tiles());
  }
  if (!fits || bytes > double(max_bytes)) return {};
  for (int c = 0; c < 2; ++c) {
    FTiles::Kind& k = out.kind[c];
    k.indices.assign(k.entries / 2, 0);
    k.values.assign(k.entries * (c == 0 ? 1 : 3) * (snorm8 ? 2 : 4), 0);
    k.mult.assign(k.tiles() * T * 4, 0.0f);
  }
  // Pass 2: indices, values and multipliers (tiles write disjoint ranges).
  for_tiles([&](size_t i, TileEntries& entries) {
    const bool rgb = kind[i] == 1;
    FTiles::Kind& k = out.kind[kind[i]];
    for_slots(tiles[i], [&](uint32_t j, uint32_t r) {
      const RowInfo& ri = F.info[r];
      // Snorm8: per slot and channel, the row's largest |value| maps to 127 and goes into the
      // slot's multiplier (rows_tiles.comp: TILE_SPEC_SNORM8).
      Vec3 scale(1);
      if (snorm8) {
        scale = Vec3(0);
        for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += step(r)) {
          const Vec3 v = ri.channels == 1 ? Vec3(row_scalar(F.words[w])) : row_rgb(F.words[w], F.words[w + 1]);
          for (int c = 0; c < 3; ++c) scale[c] = std::max(scale[c], std::fabs(v[c]));
        }
        for (int c = 0; c < 3; ++c)
          if (!(scale[c] > 0) || !std::isfinite(scale[c])) scale[c] = 1;
      }
      for (int c = 0; c < 3; ++c) k.mult[(size_t(in_kind[i]) * T + j) * 4 + c] = ri.multiplier[c] * scale[c];
      entries.next_slot();
      for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += step(r)) {
        const uint32_t a = F.words[w], index = row_index(a);
        const uint64_t e = entry_begin[i] + entries.entry(index);
        k.indices[e / 2] |= index << (16 * (e & 1));
        if (snorm8) {
          const Vec3 v = ri.channels == 1 ? Vec3(row_scalar(a)) : row_rgb(a, F.words[w + 1]);
          const uint32_t shift8 = 8 * (j & 3);
          for (int c = 0; c < (rgb ? 3 : 1); ++c) {
            const long q = std::clamp(std::lround(127.0f * v[c] / scale[c]), -127L, 127L);
            k.values[(e * (rgb ? 3 : 1) + c) * 2 + j / 4] |= (static_cast<uint32_t>(q) & 0xffu) << shift8;
          }
          continue;
        }
        const uint32_t shift = 16 * (j & 1);
        if (!rgb) {
          k.values[e * 4 + j / 2] |= row_half(a) << shift;
          continue;
        }
        const uint32_t b = ri.channels == 1 ? 0 : F.words[w + 1];
        const uint32_t h[3] = {row_half(a), ri.channels == 1 ? row_half(a) : row_half_g(b),
                               ri.channels == 1 ? row_half(a) : row_half_b(b)};
        for (int c = 0; c < 3; ++c) k.values[(e * 3 + c) * 4 + j / 2] |= h[c] << shift;
      }
    });
  });
  return out;
}


namespace {

constexpr uint32_t kT = RELIGHT_F_TILE, kTW = RELIGHT_F_TILE_W;
constexpr size_t kTilesATask = 64;

// One tile's sums: acc[c][j], channel c of slot j.
using TileAcc = float[3][kT];

// Entry e's value of slot j (channel c of an RGB tile's), as a float.
inline float slot_value(const FTiles::Kind& k, bool rgb, uint64_t e, uint32_t c, uint32_t j) {
  const uint64_t texel = rgb ? e * 3 + c : e;
  return half_to_float_scaled(static_cast<uint16_t>(k.values[texel * 4 + j / 2] >> (16 * (j & 1)) & 0xffffu));
}
inline uint32_t entry_index(const FTiles::Kind& k, uint64_t e) { return k.indices[e / 2] >> (16 * (e & 1)) & 0xffffu; }

// The tile's pixels from its sums: per pixel (adjacent slots) the sum of its slots' sums times
// their multipliers, in slot order (rows_tiles.comp's order).
void finish_tile(const FTiles::Kind& k, size_t t, const TileAcc& acc, size_t width, size_t grid, Vec3* out) {
  const uint32_t* h = &k.headers[t * 4];
  Vec3 total(0);
  for (uint32_t j = 0; j < kT; ++j) {
    const uint32_t n = h[3] >> (4 * j) & 15u, next = j + 1 < kT ? h[3] >> (4 * j + 4) & 15u : 15u;
    const float* m = &k.mult[(t * kT + j) * 4];
    total += Vec3(acc[0][j], acc[1][j], acc[2][j]) * Vec3(m[0], m[1], m[2]);
    if (n != 15u && next != n) {
      out[h[0] + (n % kTW + n / kTW * width) * grid] = total;
      total = Vec3(0);
    }
  }
}

// Both kernels keep two sums a slot and channel, for even and for odd entries (a tile's entries
// are a multiple of 8), added at the end: the vector kernel's adds then wait on each other half
// as often (they were bound by the add's latency, one chain through all the entries).
void tile_generic(const FTiles::Kind& k, bool rgb, size_t t, const Coef4* H, size_t width, size_t grid, Vec3* out) {
  const uint32_t* h = &k.headers[t * 4];
  TileAcc acc[2] = {};
  float v[3][kT];  // the entry's values (a scalar tile's in v[0])
  for (uint64_t e = h[1]; e < uint64_t(h[1]) + h[2]; ++e) {
    const Coef4& c = H[entry_index(k, e)];
    const uint32_t channels = rgb ? 3 : 1;
    for (uint32_t ch = 0; ch < channels; ++ch)
      for (uint32_t j = 0; j < kT; ++j) v[ch][j] = slot_value(k, rgb, e, ch, j);
    TileAcc& a = acc[e & 1];
    for (uint32_t ch = 0; ch < 3; ++ch)
      for (uint32_t j = 0; j < kT; ++j) a[ch][j] += c.v[ch] * v[rgb ? ch : 0][j];
  }
  for (uint32_t ch = 0; ch < 3; ++ch)
    for (uint32_t j = 0; j < kT; ++j) acc[0][ch][j] += acc[1][ch][j];
  finish_tile(k, t, acc[0], width, grid, out);
}

#ifdef RELIGHT_TILES_X86
#define RELIGHT_TILES_AVX2 __attribute__((target("avx2,f16c")))
// Entry e of a scalar tile (one texel of eight halves, one value a slot for all three channels)
// or of an RGB tile (three texels), added to the slots' sums (ra, ga, ba).
// `index` is the entry's coefficient index.
RELIGHT_TILES_AVX2 inline void add_scalar_entry(uint32_t index, const uint32_t* values, const Coef4* H,
                                                uint64_t e, __m256& ra, __m256& ga, __m256& ba) {
  const float* c = H[index].v;
  const __m256 v = _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(values + e * 4)));
  ra = _mm256_add_ps(ra, _mm256_mul_ps(_mm256_broadcast_ss(c), v));
  ga = _mm256_add_ps(ga, _mm256_mul_ps(_mm256_broadcast_ss(c + 1), v));
  ba = _mm256_add_ps(ba, _mm256_mul_ps(_mm256_broadcast_ss(c + 2), v));
}
RELIGHT_TILES_AVX2 inline void add_rgb_entry(uint32_t index, const uint32_t* values, const Coef4* H, uint64_t e,
                                             __m256& ra, __m256& ga, __m256& ba) {
  const float* c = H[index].v;
  const __m128i* v = reinterpret_cast<const __m128i*>(values + e * 12);
  ra = _mm256_add_ps(ra, _mm256_mul_ps(_mm256_broadcast_ss(c), _mm256_cvtph_ps(_mm_loadu_si128(v))));
  ga = _mm256_add_ps(ga, _mm256_mul_ps(_mm256_broadcast_ss(c + 1), _mm256_cvtph_ps(_mm_loadu_si128(v + 1))));
  ba = _mm256_add_ps(ba, _mm256_mul_ps(_mm256_broadcast_ss(c + 2), _mm256_cvtph_ps(_mm_loadu_si128(v + 2))));
}

// (No "fma" in the target: a product and a sum, as the generic kernel.)
RELIGHT_TILES_AVX2 void tile_avx2(const FTiles::Kind& k, bool rgb, size_t t, const Coef4* H, size_t width,
                                  size_t grid, Vec3* out) {
  const uint32_t* h = &k.headers[t * 4];
  const uint32_t* values = k.values.data();
  // The eight slots' sums a channel, for the even entries (r, g, b) and the odd ones (r1, g1, b1).
  __m256 r = _mm256_setzero_ps(), g = r, b = r, r1 = r, g1 = r, b1 = r;
  const uint64_t begin = h[1], end = uint64_t(h[1]) + h[2];
  // (begin is a multiple of 8, so entry e's parity is e's, and entries e and e + 1 share the
  // index word e / 2: low half, high half.)
  const uint32_t* indices = k.indices.data();
  if (!rgb) {
    for (uint64_t e = begin; e < end; e += 2) {
      // (2 KiB ahead: the hardware's prefetcher alone left the kernel ~10 % slower, alternated.)
      // (The address as an integer: it may lie past the array's end, which a prefetch ignores.)
      _mm_prefetch(reinterpret_cast<const char*>(reinterpret_cast<uintptr_t>(values + e * 4) + 2048), _MM_HINT_T0);
      const uint32_t pair = indices[e / 2];
      add_scalar_entry(pair & 0xffffu, values, H, e, r, g, b);
      add_scalar_entry(pair >> 16, values, H, e + 1, r1, g1, b1);
    }
  } else {
    for (uint64_t e = begin; e < end; e += 2) {
      const uint32_t pair = indices[e / 2];
      add_rgb_entry(pair & 0xffffu, values, H, e, r, g, b);
      add_rgb_entry(pair >> 16, values, H, e + 1, r1, g1, b1);
    }
  }
  r = _mm256_add_ps(r, r1), g = _mm256_add_ps(g, g1), b = _mm256_add_ps(b, b1);
  TileAcc acc;
  _mm256_storeu_ps(acc[0], r);
  _mm256_storeu_ps(acc[1], g);
  _mm256_storeu_ps(acc[2], b);
  finish_tile(k, t, acc, width, grid, out);
}
#endif

}  // namespace

void multiply_f_tiles_cpu(const FTiles& tiles, const std::vector<Coef4>& H, Vec3* out,
                          RowKernel kernel) {
  static_assert(kT == 8, "eight slots: one 8-wide vector a channel");
  const bool avx2 = kernel != RowKernel::Generic && row_kernel_avx2_available();
  const size_t width = tiles.width, grid = tiles.grid;
  for (int kind = 0; kind < 2; ++kind) {
    const FTiles::Kind& k = tiles.kind[kind];
    if (k.tiles() == 0) continue;
    if (k.values.size() != k.entries * (kind == 0 ? 4 : 12))
      throw Error("F tiles: the CPU multiply reads half values (these tiles hold snorm8 ones)");
    tbb::parallel_for(tbb::blocked_range<size_t>(0, k.tiles(), kTilesATask), [&](const tbb::blocked_range<size_t>& range) {
      for (size_t t = range.begin(); t != range.end(); ++t) {
#ifdef RELIGHT_TILES_X86
        if (avx2) {
          tile_avx2(k, kind == 1, t, H.data(), width, grid, out);
          continue;
        }
#endif
        tile_generic(k, kind == 1, t, H.data(), width, grid, out);
      }
    });
  }
  (void)avx2;
}

}  // namespace relight
