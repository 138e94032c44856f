// Indirect light on a coarse grid (transfer/coarse_grid.h): the cells' sources and corners, the
// weights, the demodulation by albedo, and edges that must not leak, on synthetic view samples.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/error.h"
#include "scene/shading_common.h"
#include "transfer/coarse_grid.h"
#include "transfer/half.h"

namespace relight {
namespace {

// A W x H film, one view sample a pixel, on planes facing the camera (-z): `surface(x, y)` gives
// the pixel's depth (<= 0: background) and its diffuse albedo.
struct Film {
  int W, H;
  ViewSamples vs;
  RowSet F;
  Film(int w, int h, const std::function<std::pair<float, float>(int, int)>& surface) : W(w), H(h) {
    vs.width = w, vs.height = h, vs.spp = 1;
    vs.samples.resize(size_t(w) * h);
    vs.film.resize(size_t(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const auto [depth, albedo] = surface(x, y);
        ViewSample& v = vs.samples[size_t(y) * w + x];
        if (depth <= 0) continue;  // background (prim stays UINT32_MAX)
        v.prim = 0;
        v.depth = depth;
        // A pinhole at the origin looking down -z, 0.01 units a pixel at depth 1.
        v.p = Vec3((x - w / 2) * 0.01f * depth, (y - h / 2) * 0.01f * depth, -depth);
        v.ng = v.ns = Vec3(0, 0, 1);
        v.wo = Vec3(0, 0, 1);
        v.diffuse = Vec3(albedo);
        v.alpha = v.surface_alpha = 1;
      }
  }
  // The pixel's directional albedo as the grid computes it (Lambert: its diffuse).
  Vec3 albedo(size_t p) const {
    const ViewSample& v = vs.samples[p];
    return directional_albedo(v.surface_brdf(), 1.0f);
  }
  // F: one scalar row per surface pixel, its one coefficient 1 at index 0 and its multiplier
  // `c(p)` times the pixel's albedo (an indirect light that is c times the albedo).
  void rows(const std::function<float(size_t)>& c) {
    F = RowSet{};
    for (size_t p = 0; p < vs.samples.size(); ++p) {
      if (vs.samples[p].background()) continue;
      RowInfo ri;
      ri.target = static_cast<uint32_t>(p);
      ri.multiplier = albedo(p) * c(p);
      F.append(ri, {pack_scalar(0, float_to_half(1.0f))});
    }
  }
  // Each corner's value as the F multiply makes it (the one coefficient times its multiplier).
  std::vector<Vec3> corners(const RowSet& coarse) const {
    std::vector<Vec3> v(vs.samples.size(), Vec3(0));
    for (size_t r = 0; r < coarse.rows(); ++r) v[coarse.info[r].target] += coarse.info[r].multiplier;
    return v;
  }
};

int weight_sum(const UpsampleEntry& e) {
  int s = 0;
  for (int k = 0; k < 4; ++k) s += int((e.weights >> (8 * k)) & 255u);
  return s;
}

TEST(CoarseGrid, SourcesKeepTheirOwnValueAndEveryPixelsWeightsSumToOne) {
  Film film(9, 7, [](int, int) { return std::pair{2.0f, 0.5f}; });
  film.rows([](size_t) { return 1.0f; });
  const CoarseGrid g = make_coarse_grid(film.vs, film.F, 2);
  EXPECT_EQ(g.cells_x(), 5);
  EXPECT_EQ(g.cells_y(), 4);
  for (int cy = 0; cy < g.cells_y(); ++cy)
    for (int cx = 0; cx < g.cells_x(); ++cx) {
      const uint32_t s = g.source[size_t(cy) * g.cells_x() + cx];
      ASSERT_EQ(s, g.corner(cx, cy));  // every pixel has rows: the corner is the source
      const UpsampleEntry& e = g.entries[s];
      EXPECT_EQ(e.from[0], s);
      EXPECT_EQ(e.weights & 255u, 255u) << "source " << s << " takes its own value";
    }
  for (const UpsampleEntry& e : g.entries) EXPECT_EQ(weight_sum(e), 255);
  // Corner rows only, in target order, at a quarter of the pixels (rounded up per axis).
  const RowSet coarse = coarse_rows(film.F, g);
  ASSERT_EQ(coarse.rows(), size_t(20));
  for (size_t r = 1; r < coarse.rows(); ++r) EXPECT_LT(coarse.info[r - 1].target, coarse.info[r].target);
}

TEST(CoarseGrid, DemodulatesByAlbedoSoATextureStaysSharp) {
  // A checkerboard of albedos 0.2 / 0.8 on one plane under an indirect light of 3 (times the
  // albedo): every pixel must get 3 x its own albedo, not its cell's.
  auto albedo = [](int x, int y) { return ((x + y) & 1) ? 0.8f : 0.2f; };
  Film film(12, 10, [&](int x, int y) { return std::pair{1.5f, albedo(x, y)}; });
  film.rows([](size_t) { return 3.0f; });
  const CoarseGrid g = make_coarse_grid(film.vs, film.F, 2);
  const RowSet coarse = coarse_rows(film.F, g);
  const std::vector<Vec3> up = upsample(g, film.corners(coarse));
  for (int y = 0; y < film.H; ++y)
    for (int x = 0; x < film.W; ++x) {
      const float want = 3.0f * albedo(x, y);
      EXPECT_NEAR(up[size_t(y) * film.W + x].x, want, 2e-3f * want) << x << "," << y;
    }
}

TEST(CoarseGrid, NoLightLeaksAcrossADepthEdge) {
  // Left of x = 5 a wall at depth 1, right of it one at depth 3 (a step); the near wall is lit 1,
  // the far one 100. Each pixel must take its own wall's light (cells straddle the edge).
  Film film(12, 8, [](int x, int) { return std::pair{x < 5 ? 1.0f : 3.0f, 0.5f}; });
  film.rows([&](size_t p) { return int(p % 12) < 5 ? 1.0f : 100.0f; });
  for (int g : {2, 3, 4}) {
    SCOPED_TRACE(g);
    const CoarseGrid grid = make_coarse_grid(film.vs, film.F, g);
    const std::vector<Vec3> up = upsample(grid, film.corners(coarse_rows(film.F, grid)));
    for (int y = 0; y < film.H; ++y)
      for (int x = 0; x < film.W; ++x) {
        const float want = 0.5f * (x < 5 ? 1.0f : 100.0f);
        EXPECT_NEAR(up[size_t(y) * film.W + x].x, want, 0.01f * want) << x << "," << y;
      }
  }
}

TEST(CoarseGrid, BackgroundHasNoIndirectAndACellWithoutItsCornerTakesAnotherSource) {
  // Background where x + y < 3: cell (0, 0)'s corner is background, its pixel (1, 1)... also
  // (1 + 1 < 3); cell (1, 0)'s corner (2, 0) is background, (3, 0) is not.
  Film film(8, 6, [](int x, int y) { return std::pair{x + y < 3 ? 0.0f : 2.0f, 0.5f}; });
  film.rows([](size_t) { return 1.0f; });
  const CoarseGrid g = make_coarse_grid(film.vs, film.F, 2);
  EXPECT_EQ(g.source[0], UINT32_MAX);  // pixels (0,0), (1,0), (0,1), (1,1): all background
  EXPECT_EQ(g.source[1], 3u);          // (3, 0), the first with rows in row order
  for (size_t p = 0; p < g.entries.size(); ++p)
    EXPECT_EQ(weight_sum(g.entries[p]), film.vs.samples[p].background() ? 0 : 255) << p;
  const RowSet coarse = coarse_rows(film.F, g);
  bool moved = false;
  for (const RowInfo& ri : coarse.info) moved |= ri.target == 2u;  // (3, 0)'s rows, at the corner (2, 0)
  EXPECT_TRUE(moved);
  // Uniform light: every surface pixel gets it, background none.
  const std::vector<Vec3> up = upsample(g, film.corners(coarse));
  for (size_t p = 0; p < up.size(); ++p)
    EXPECT_NEAR(up[p].x, film.vs.samples[p].background() ? 0.0f : 0.5f, 1e-3f) << p;
}

TEST(CoarseGrid, RefusesCellSizesOutsideItsRange) {
  Film film(4, 4, [](int, int) { return std::pair{1.0f, 0.5f}; });
  film.rows([](size_t) { return 1.0f; });
  EXPECT_THROW(make_coarse_grid(film.vs, film.F, 1), Error);
  EXPECT_THROW(make_coarse_grid(film.vs, film.F, kMaxCoarseGrid + 1), Error);
  Transfer t;
  t.f_grid = std::make_shared<CoarseGrid>(make_coarse_grid(film.vs, film.F, 2));
  EXPECT_THROW(save_transfer("/nonexistent/never.xfer", t), Error);
}

}  // namespace
}  // namespace relight
