#pragma once
// F's rows regrouped into pixel tiles: one Haar coefficient fetched once for the rows of up to
// eight neighbouring pixels that use it (their rows share most of their indices). Made here for
// both paths; the GPU library uploads them for rows_tiles.comp.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "transfer/f_tile_layout.h"
#include "transfer/rows_cpu.h"
#include "transfer/transfer.h"

namespace relight {

// F in pixel tiles, the form of F that CPUs multiply fastest (rows_tiles.comp on CPU Vulkan devices,
// multiply_f_tiles_cpu on the CPU path; layout: transfer/f_tile_layout.h). A tile holds up to
// RELIGHT_F_TILE rows ("slots") of the pixels of one block of RELIGHT_F_TILE_W x (RELIGHT_F_TILE /
// RELIGHT_F_TILE_W) pixels, every row of a pixel in the same tile (so a pixel's rows are summed
// where they are computed); a block whose pixels have more rows than that is split, in pixel
// order, into several tiles. A tile's entries are the union of its slots' indices (a row that
// uses an index twice gets a second entry for it), each with the slots' values as halves, as
// stored in the rows: one RGBA32UI texel an entry in a scalar tile (every slot a scalar row),
// three (R, G, B) in an RGB tile, where a scalar row's value stands in all three. Background
// pixels take no slots, and blocks of background alone no tile (their indirect light stays 0).
// Snorm8 values (the GPU path's option): per entry and slot one signed byte, the row's largest
// |value| per channel folded into the slot's multiplier.
struct FTiles {
  struct Kind {
    std::vector<uint32_t> headers;  // four words a tile: block origin, first entry, entries, slot pixels
    std::vector<uint32_t> indices;  // two 16-bit indices a word
    std::vector<uint32_t> values;   // four words (eight halves) a texel, one or three texels an entry
    std::vector<float> mult;        // four floats a (tile, slot): the slot's row multiplier
    uint64_t entries = 0;           // a multiple of 8
    size_t tiles() const { return headers.size() / 4; }
  } kind[2];                        // scalar, RGB
  size_t width = 0, grid = 1;       // the film's width and the corners' spacing they were made for
  size_t bytes() const {
    size_t b = 0;
    for (const Kind& k : kind) b += 4 * (k.headers.size() + k.indices.size() + k.values.size() + k.mult.size());
    return b;
  }
};


// Empty (no tiles of either kind) when an array would exceed `limit` texels or a pixel has more
// rows than a tile has slots: F then stays rows. `grid` > 1 (a coarse-grid level's F, whose
// rows are the cells' corners: transfer/coarse_grid.h): the blocks are of corners, `grid`
// pixels apart (TilesPush::grid). Also empty when the tiles would take more than `max_bytes`, or
// F's rows are not in target order (a pixel's rows must be adjacent).
FTiles make_f_tiles(const RowSet& F, size_t width, size_t height, size_t limit, size_t grid = 1,
                    bool snorm8 = false, size_t max_bytes = SIZE_MAX);

// The CPU path's F multiply through tiles (half values only): for every pixel a tile covers,
// out[pixel] = the sum over its rows of multiplier * sum_k value_k * H[index_k]; per slot and
// channel two sums, of the even and of the odd entries in the tile's order, added at the end,
// then a pixel's slots in order; one product and one sum a coefficient and channel (no fused
// multiply-add): each kernel the same bits. Pixels no tile covers are left as they are. In
// parallel over blocks of tiles.
void multiply_f_tiles_cpu(const FTiles& tiles, const std::vector<Coef4>& H, Vec3* out,
                          RowKernel kernel = RowKernel::Auto);

}  // namespace relight
