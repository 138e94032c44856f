// The F tiles' geometry (transfer/f_tiles.h), in the common subset of C++ and GLSL: included by
// transfer/f_tiles.h and shaders/common.h (rows_tiles.comp), so both read one definition.
#ifndef RELIGHT_TRANSFER_F_TILE_LAYOUT_H
#define RELIGHT_TRANSFER_F_TILE_LAYOUT_H

// Rows ("slots") a tile: the pixels of one block RELIGHT_F_TILE_W wide and
// RELIGHT_F_TILE / RELIGHT_F_TILE_W high.
#define RELIGHT_F_TILE 8
#define RELIGHT_F_TILE_W 2  // 2x4 blocks (fewer blocks over two materials than 8x1 rows)

#endif
