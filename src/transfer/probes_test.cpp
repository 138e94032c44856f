// Truncation probes (transfer/probes.h): which pixels probe, their chunks, the ratios and their
// interpolation, and that they take the cut's bias out of a relit frame (CPU path; the GPU path
// against it in engine_test).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <utility>

#include "core/error.h"
#include "core/metrics.h"
#include "scene/raytracer.h"
#include "test_util.h"
#include "transfer/half.h"
#include "transfer/precompute.h"
#include "transfer/probes.h"
#include "transfer/relight_cpu.h"

namespace relight {
namespace {

// F over a W x H film: every pixel but the background columns x < bg one scalar row of `n`
// coefficients (indices 0..n-1, values 1/(k+1)).
RowSet rows(int W, int H, size_t n, int bg = 1) {
  RowSet F;
  for (int y = 0; y < H; ++y)
    for (int x = bg; x < W; ++x) {
      RowInfo ri;
      ri.target = uint32_t(y * W + x);
      std::vector<uint32_t> w;
      for (size_t k = 0; k < n; ++k) w.push_back(pack_scalar(uint32_t(k), float_to_half(1.0f / float(k + 1))));
      F.append(ri, w);
    }
  return F;
}

TEST(TruncationProbes, OnePixelABlockNearItsCentreItsRowsInChunks) {
  EXPECT_EQ(probe_spacing(640, 480), kProbeSpacing);
  EXPECT_EQ(probe_spacing(128, 96), 6);
  EXPECT_EQ(probe_spacing(8, 8), kMinProbeSpacing);
  const int W = 164, H = 80;  // blocks of 5: 33 x 16
  const RowSet full = rows(W, H, 300, 7);
  const TruncationProbes p = make_truncation_probes(full, full.truncated(8), {}, W, H);
  ASSERT_EQ(p.probes(), 32u * 16u);  // (block x = 0, all background, has none)
  // Block (1, 0), pixels x 5..9, y 0..4, centre (7, 2): x 5, 6 are background, so (7, 2).
  EXPECT_EQ(p.pixel[0], 2u * W + 7);
  for (size_t i = 0; i < p.probes(); ++i) {
    // Each probe's one row, 300 coefficients, in chunks of kProbeChunk.
    ASSERT_EQ(p.chunk_first[i + 1] - p.chunk_first[i], (300 + kProbeChunk - 1) / kProbeChunk);
    size_t n = 0;
    for (uint32_t c = p.chunk_first[i]; c < p.chunk_first[i + 1]; ++c) {
      EXPECT_EQ(p.rows.info[c].target, c);
      n += p.rows.coefficients(c);
    }
    EXPECT_EQ(n, 300u);
  }
  // Cells: every probe in exactly one, in cell order.
  ASSERT_EQ(p.cell_first.size(), size_t(kProbeCells * kProbeCells + 1));
  EXPECT_EQ(p.cell_first.back(), 512u);
  // Nothing cut: no probes.
  EXPECT_EQ(make_truncation_probes(full, full, {}, W, H).probes(), 0u);
  EXPECT_THROW(make_truncation_probes(full, rows(W, H - 1, 4), {}, W, H), Error);
}

TEST(TruncationProbes, RatiosAreClampedAndInterpolatedBetweenCellCentres) {
  const int W = 64, H = 32;  // cells of 8 x 4 pixels, probes 4 apart; background x < 10: cell column 0 empty
  const RowSet full = rows(W, H, 40, 10);
  const TruncationProbes p = make_truncation_probes(full, full.truncated(4), {}, W, H);
  ASSERT_GT(p.probes(), 0u);
  // Long values twice the cut ones: every cell with a probe 2; one probe 100x (clamped at 4).
  std::vector<Vec3> chunks(p.rows.rows(), Vec3(0)), indirect(size_t(W) * H, Vec3(0));
  for (size_t i = 0; i < p.probes(); ++i) {
    indirect[p.pixel[i]] = Vec3(1, 2, 0);  // (blue: nothing cut there, ratio 1)
    chunks[p.chunk_first[i]] = i == 0 ? Vec3(100, 200, 5) : Vec3(2, 4, 5);
  }
  const std::vector<Vec3> r = probe_ratios(p, chunks, indirect);
  // (an empty cell: every probe's sums, (100 + 2 (n - 1)) / n)
  const float n = float(p.probes()), all = (100.0f + 2.0f * (n - 1)) / n;
  bool some_empty = false;
  for (int c = 0; c < kProbeCells * kProbeCells; ++c) {
    const bool has = p.cell_first[c + 1] > p.cell_first[c];
    const bool first = has && p.cell_first[c] == 0;
    some_empty |= !has;
    EXPECT_FLOAT_EQ(r[c].x, !has ? all : first ? kProbeRatioMax : 2.0f) << c;
    EXPECT_FLOAT_EQ(r[c].z, 1.0f) << c;
  }
  EXPECT_TRUE(some_empty);
  // Constant ratios interpolate to themselves anywhere; a cell's centre pixel takes its own.
  std::vector<Vec3> flat(kProbeCells * kProbeCells, Vec3(1.5f));
  EXPECT_FLOAT_EQ(probe_ratio_at(flat, 0, 0, W, H).x, 1.5f);
  EXPECT_FLOAT_EQ(probe_ratio_at(flat, W - 1, H - 1, W, H).y, 1.5f);
  std::vector<Vec3> one(kProbeCells * kProbeCells, Vec3(1));
  one[size_t(1) * kProbeCells + 2] = Vec3(3);  // cell (2, 1): pixels x 16..23, y 4..7 at 64x32
  // (19, 5): 0.9375 of the way from cell 1's centre to cell 2's in x, 0.875 from row 0's to 1's.
  EXPECT_NEAR(probe_ratio_at(one, 19, 5, W, H).x, 1.0f + 2.0f * 0.9375f * 0.875f, 1e-5f);
  EXPECT_FLOAT_EQ(probe_ratio_at(one, 40, 20, W, H).x, 1.0f);                         // far from it
}

// Scaling a film by the ratios gives each pixel probe_ratio_at's ratio to the bit, at film sizes
// smaller than the grid, odd ones and wide ones (every pixel's cells clamped at the edges).
TEST(TruncationProbes, ScalingAFilmTakesEachPixelsRatioToTheBit) {
  std::vector<Vec3> ratios(kProbeCells * kProbeCells);
  uint32_t s = 12345;
  auto next = [&] { return float((s = s * 1664525u + 1013904223u) >> 8) * 0x1p-24f; };
  for (Vec3& r : ratios) r = Vec3(0.25f + 3.75f * next(), 0.25f + 3.75f * next(), 0.25f + 3.75f * next());
  for (auto [W, H] : {std::pair{3, 5}, std::pair{64, 32}, std::pair{37, 101}, std::pair{640, 480}}) {
    std::vector<Vec3> film(size_t(W) * H), want(film.size());
    for (size_t i = 0; i < film.size(); ++i) film[i] = Vec3(next(), 2 * next(), 0.5f * next());
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) want[size_t(y) * W + x] = film[size_t(y) * W + x] * probe_ratio_at(ratios, x, y, W, H);
    scale_by_probe_ratios(ratios, W, H, film.data());
    size_t differ = 0;
    for (size_t i = 0; i < film.size(); ++i)
      for (int c = 0; c < 3; ++c) differ += std::memcmp(&film[i][c], &want[i][c], sizeof(float)) != 0;
    EXPECT_EQ(differ, 0u) << W << "x" << H;
  }
}

// A transfer with every coefficient, cut at render time: with the probes the frame's indirect
// mean ratio to the uncut frame is within 1 %, and its error smaller than the fold's alone.
TEST(TruncationProbes, TakeTheCutsBiasOutOfTheFrame) {
  Scene scene = load_scene(test::source_dir() + "/scenes/cornell_box.json", {64, 64, 0});
  RayTracer rt(scene);
  PrecomputeSettings ps;
  ps.gather_count = 1024;
  ps.paths = 64;
  ps.gather_paths = 16;
  ps.coeffs = 0;  // every coefficient
  const Transfer full = precompute(rt, ps, 0, UINT32_MAX, false);
  const std::vector<std::string> ind = {"indirect.R", "indirect.G", "indirect.B"};
  const Image want = CpuRelighter(rt, full).render(scene.lights);
  for (size_t K : {16u, 32u}) {
    SCOPED_TRACE(K);
    Transfer cut = full;
    cut.F = full.F.truncated(K, full.prior_mean);
    const ImageMetrics fold = compare_images(CpuRelighter(rt, cut).render(scene.lights), want, ind);
    attach_truncation_probes(cut, full.F);
    ASSERT_TRUE(cut.f_probes);
    const ImageMetrics probed = compare_images(CpuRelighter(rt, cut).render(scene.lights), want, ind);
    EXPECT_NEAR(probed.mean_ratio, 1.0, 0.01);
    EXPECT_LT(std::fabs(probed.mean_ratio - 1), std::fabs(fold.mean_ratio - 1));
    EXPECT_LT(probed.rel_rmse, fold.rel_rmse);
    EXPECT_THROW(save_transfer("/nonexistent/never.xfer", cut), Error);  // (refused before any file)
  }
}

}  // namespace
}  // namespace relight
