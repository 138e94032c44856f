#pragma once
// Indirect light on a coarser pixel grid: a quality level of progressive refinement (the
// interactive session's dragging level; docs/DESIGN.md "Indirect on a coarse grid").
//
// The image is cut into cells of g x g pixels. F keeps the rows of one pixel of each cell (its
// "source": the cell's top-left pixel where that pixel has rows, else the first that has), moved
// to the cell's top-left pixel (the cell's "corner"), so the F multiply runs over a regular
// (W/g) x (H/g) image, and their multipliers divided by the source's directional albedo (the
// share of uniform incident light its BRDF sends to the camera, E(mu_o)): the corner holds the
// cell's demodulated indirect light. Every pixel then takes up to four corners' values, weighted
// by distance (a tent of one cell, so a pixel between four corners interpolates bilinearly) and
// by how alike the surfaces are (the source's tangent plane through the pixel's position, and
// their normals), and multiplies by its own directional albedo: texture and material edges stay
// sharp, and light does not leak across depth edges (after the joint bilateral upsampling of
// Kopf et al. 2007, as GPU Gems 3 ch. 9 upsamples its indirect). A source pixel returns its own
// value. The weights come from the view samples alone and are made once.
//
// The same table drives the CPU path (CpuRelighter::indirect) and the GPU composite
// (shaders/composite.comp), packed the same way (UpsampleEntry).
#include <cstdint>
#include <vector>

#include "gather/view_samples.h"
#include "transfer/transfer.h"

namespace relight {

inline constexpr int kMaxCoarseGrid = 8;

// A pixel's upsampling, 32 bytes (two uvec4 on the GPU): the corner pixels it reads, their
// weights as four unorm8 (byte k for from[k]; all 0: the pixel has no indirect light, e.g.
// background), and its own directional albedo as half floats (R, G | B, 0).
struct UpsampleEntry {
  uint32_t from[4] = {0, 0, 0, 0};
  uint32_t weights = 0;
  uint32_t albedo_rg = 0, albedo_b = 0;
  uint32_t pad = 0;
};
static_assert(sizeof(UpsampleEntry) == 32);

struct CoarseGrid {
  int grid = 1;  // cell size in pixels
  int width = 0, height = 0;
  // Per cell (row-major over ceil(W/g) x ceil(H/g)): the source pixel, or UINT32_MAX where no
  // pixel of the cell has F rows.
  std::vector<uint32_t> source;
  std::vector<UpsampleEntry> entries;  // per pixel
  int cells_x() const { return (width + grid - 1) / grid; }
  int cells_y() const { return (height + grid - 1) / grid; }
  uint32_t corner(int cx, int cy) const { return static_cast<uint32_t>(cy * grid * width + cx * grid); }
};

// The grid's cells, sources and each pixel's upsampling, for F (whose targets say which pixels
// have rows) over `view`. g in [2, kMaxCoarseGrid]; throws Error otherwise.
CoarseGrid make_coarse_grid(const ViewSamples& view, const RowSet& F, int g);

// F's rows on the grid: each cell's source rows, retargeted to its corner, multipliers divided
// by the source's albedo (UpsampleEntry's), in target order.
RowSet coarse_rows(const RowSet& F, const CoarseGrid& grid);

// Every pixel's indirect light from the corners' (`corner_values`: per pixel, only corners
// read; negative values are clamped to 0 first, as the GPU's F multiply stores them).
std::vector<Vec3> upsample(const CoarseGrid& grid, const std::vector<Vec3>& corner_values);

}  // namespace relight
