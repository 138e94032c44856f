#pragma once
// Truncation probes: the bias a render-time cut of F leaves, measured every frame and divided
// out (docs/DESIGN.md "Truncation without bias").
//
// When F's rows are cut to K coefficients below what the transfer stores (`render --coeffs K`,
// a quality level), one pixel per block of kProbeSpacing x kProbeSpacing pixels (fewer on small
// films: probe_spacing), the one with rows nearest the block's centre, is a probe: its rows are
// also kept at up to kProbeCoefficients (folded like any cut). Each frame multiplies them too; per cell of a kProbeCells x kProbeCells
// grid over the film, the ratio of the probes' long values to their cut values (per channel,
// both clamped at 0 as the multiplies store them) is the frame's truncation bias there, and
// every pixel's indirect light is multiplied by the ratios interpolated bilinearly between cell
// centres. It is a ratio estimator against the lighting of this frame, not a prior's: the cut
// transfer's mean ratio to the uncompressed one stays within 0.3 % at K = 64-1024 on the Cornell
// box (against 2.4 % low at K = 64 with the fold alone). Probes cost up to kProbeCoefficients /
// (K spacing^2) of the F multiply's coefficients (3 % at K = 128; 2.7 ms of a 123 ms frame at
// 640x480 on lavapipe). The precompute keeps the probe pixels' rows kProbeCoefficients long, so
// a transfer stored at K is probed too (cut_with_probes at load).
//
// One table for the CPU path (CpuRelighter::indirect) and the GPU path (GpuTransfer: the probe
// rows through rows.comp, shaders/probes.comp, shaders/composite.comp).
#include <cstdint>
#include <vector>

#include "transfer/transfer.h"

namespace relight {

inline constexpr int kProbeSpacing = 16;  // at most; on small films less (probe_spacing) ...
inline constexpr int kMinProbeSpacing = 4;  // ... but never under this (a precompute keeps the probes' rows long)
inline constexpr int kProbeCells = 8;
inline constexpr size_t kProbeCoefficients = 1024;
inline constexpr size_t kProbeChunk = 128;
inline constexpr float kProbeRatioMin = 0.25f, kProbeRatioMax = 4.0f;

// The probes' block size on a width x height film: kProbeSpacing, or less where the film is
// small, so that a cell holds about four probes (a cell is (width / kProbeCells) wide), but at
// least kMinProbeSpacing.
int probe_spacing(int width, int height);

// The probe pixels of a width x height film whose pixels with F rows are `has_rows` (per pixel):
// per block of probe_spacing() pixels, the pixel with rows nearest its centre (the first such in
// row order), blocks in row order. The precompute keeps their rows long (PrecomputeSettings::coeffs
// below kProbeCoefficients), the relighters find them the same way.
std::vector<uint32_t> probe_pixels(const std::vector<uint8_t>& has_rows, int width, int height);

struct TruncationProbes {
  int width = 0, height = 0;
  // Probe i: its pixel, and its rows at their long length, cut into chunks of at most
  // kProbeChunk coefficients (so a device multiplies them in parallel), chunks
  // [chunk_first[i], chunk_first[i + 1]) (the rows' targets: their chunk's index, in order).
  std::vector<uint32_t> pixel;
  RowSet rows;
  std::vector<uint32_t> chunk_first;
  // Per cell (row-major, kProbeCells^2, + 1): its probes [cell_first[c], cell_first[c + 1]).
  std::vector<uint32_t> cell_first;
  size_t probes() const { return pixel.size(); }
};

// The probes for F cut to `cut` from the rows `full` (its rows as stored, in target order) over a
// width x height film, their long rows folded with `fold` (Transfer::prior_mean). Empty (no
// probes) where no probe pixel's rows were cut.
TruncationProbes make_truncation_probes(const RowSet& full, const RowSet& cut, const std::vector<float>& fold,
                                        int width, int height);

// Per cell, the ratio (R, G, B) of the probes' long values (the sums of their chunks' values,
// `chunk_values`) to their pixels' cut values (`indirect`, per pixel), both clamped at 0, over
// the cell's probes, or over every probe for a cell that has none (background); 1 where a
// channel's cut sum is 0; clamped to [kProbeRatioMin, kProbeRatioMax].
std::vector<Vec3> probe_ratios(const TruncationProbes& p, const std::vector<Vec3>& chunk_values,
                               const std::vector<Vec3>& indirect);

// The ratio at pixel (x, y): bilinear between the cells' centres, held at the film's edges.
Vec3 probe_ratio_at(const std::vector<Vec3>& ratios, int x, int y, int width, int height);
// pixel[y * width + x] *= probe_ratio_at(ratios, x, y, width, height) for every pixel, to the
// bit, with each column's and row's cells and weights found once (in parallel over rows).
void scale_by_probe_ratios(const std::vector<Vec3>& ratios, int width, int height, Vec3* pixel);

// Transfer::f_probes for a transfer whose F was cut from the rows `full_F` (its fold and film
// are the transfer's own); none where nothing was cut.
void attach_truncation_probes(Transfer& cut, const RowSet& full_F);

// F cut to K coefficients a row (folded), with its probes: the relighters' transfer from a
// loaded one, K = `render --coeffs K` or else the precompute's own K (whose probe pixels' rows
// the precompute kept long). K = 0: F as it is.
void cut_with_probes(Transfer& t, size_t K);

}  // namespace relight
