// The CPU path's row multiplies (transfer/rows_cpu.h): every kernel gives the generic one's bits,
// over rows of every length, scalar and RGB rows mixed, and the generic one is the sum it says.
// The same for F's pixel tiles (transfer/f_tiles.h): each pixel is the sum of its rows.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/rng.h"
#include "transfer/f_tiles.h"
#include "transfer/half.h"
#include "transfer/rows_cpu.h"

namespace relight {
namespace {

// Rows of lengths 0..`longest` in a shuffled order, every `rgb_every`-th an RGB row (0: none),
// values spanning binary16's range (subnormals, both signs, a few large) and indices below N.
RowSet random_rows(size_t count, size_t longest, size_t rgb_every, size_t N, uint64_t seed) {
  Rng rng(seed, 3);
  auto value = [&] {
    const float u = rng.uniform();
    const float mag = u < 0.05f ? 3e-6f * rng.uniform()  // subnormal halves
                                : u < 0.1f ? 6e4f * rng.uniform() : rng.uniform();
    return float_to_half(rng.uniform() < 0.5f ? -mag : mag);
  };
  RowSet F;
  for (size_t r = 0; r < count; ++r) {
    RowInfo ri;
    ri.target = static_cast<uint32_t>(r);
    ri.channels = rgb_every && r % rgb_every == rgb_every - 1 ? 3 : 1;
    ri.multiplier = Vec3(0.5f + rng.uniform(), 1.0f, 2.0f * rng.uniform());
    const size_t n = rng.next() % (longest + 1);
    std::vector<uint32_t> w;
    for (size_t k = 0; k < n; ++k) {
      const uint32_t index = rng.next() % static_cast<uint32_t>(N);
      w.push_back(pack_scalar(index, value()));
      if (ri.channels == 3) w.push_back(uint32_t(value()) << 16 | value());
    }
    F.append(ri, w);
  }
  return F;
}

std::vector<Coef4> random_h(size_t N, uint64_t seed) {
  Rng rng(seed, 5);
  std::vector<Coef4> H(N);
  for (Coef4& h : H) h = {{rng.uniform() - 0.3f, 2.0f * rng.uniform(), rng.uniform() * 1e-3f, 0.0f}};
  return H;
}

TEST(RowsCpu, TheGenericKernelIsTheRowSum) {
  const size_t N = 64;
  const RowSet F = random_rows(40, 30, 3, N, 1);
  const std::vector<Coef4> H = random_h(N, 2);
  std::vector<Vec3> out(F.rows());
  multiply_rows_cpu(F, H, out.data(), RowKernel::Generic);
  for (size_t r = 0; r < F.rows(); ++r) {
    double sum[3] = {0, 0, 0};
    const size_t step = F.info[r].channels == 1 ? 1 : 2;
    for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += step) {
      const uint32_t a = F.words[w];
      const Coef4& h = H[a >> 16];
      const float c0 = half_to_float(uint16_t(a & 0xffffu));
      const float c1 = step == 1 ? c0 : half_to_float(uint16_t(F.words[w + 1] >> 16));
      const float c2 = step == 1 ? c0 : half_to_float(uint16_t(F.words[w + 1] & 0xffffu));
      sum[0] += double(c0) * h.v[0], sum[1] += double(c1) * h.v[1], sum[2] += double(c2) * h.v[2];
    }
    for (int c = 0; c < 3; ++c) {
      const double want = sum[c] * F.info[r].multiplier[c];
      EXPECT_NEAR(out[r][c], want, 1e-4 * (1.0 + std::fabs(want))) << "row " << r << " channel " << c;
    }
  }
}

TEST(RowsCpu, TheVectorKernelGivesTheGenericBits) {
  if (!row_kernel_avx2_available()) GTEST_SKIP() << "this CPU has no AVX2 + F16C";
  EXPECT_EQ(row_kernel_name(), "avx2+f16c");
  EXPECT_EQ(row_kernel_name(RowKernel::Generic), "generic");
  const size_t N = 8192;
  const std::vector<Coef4> H = random_h(N, 4);
  // All scalar rows (the four-row groups), then mixed (groups that fall back), then rows of
  // equal length (the common part only), and a count that leaves a ragged last group.
  for (const auto& [count, longest, rgb_every] :
       {std::tuple<size_t, size_t, size_t>{1003, 300, 0}, {517, 140, 7}, {64, 1, 0}, {258, 9, 2}}) {
    const RowSet F = random_rows(count, longest, rgb_every, N, count);
    std::vector<Vec3> generic(F.rows()), fast(F.rows());
    multiply_rows_cpu(F, H, generic.data(), RowKernel::Generic);
    multiply_rows_cpu(F, H, fast.data(), RowKernel::Avx2);
    size_t differing = 0;
    for (size_t r = 0; r < F.rows(); ++r) differing += std::memcmp(&generic[r], &fast[r], sizeof(Vec3)) != 0;
    EXPECT_EQ(differing, 0u) << count << " rows up to " << longest << " long";
  }
  // Rows of one length: every group takes the four-row path to its end.
  RowSet equal;
  Rng rng(9, 9);
  for (uint32_t r = 0; r < 400; ++r) {
    RowInfo ri;
    ri.target = r;
    std::vector<uint32_t> w;
    for (int k = 0; k < 128; ++k) w.push_back(pack_scalar(rng.next() % N, float_to_half(rng.uniform() - 0.5f)));
    equal.append(ri, w);
  }
  std::vector<Vec3> generic(equal.rows()), fast(equal.rows());
  multiply_rows_cpu(equal, H, generic.data(), RowKernel::Generic);
  multiply_rows_cpu(equal, H, fast.data(), RowKernel::Auto);
  EXPECT_EQ(std::memcmp(generic.data(), fast.data(), generic.size() * sizeof(Vec3)), 0);
}

// F over a width x height film (every `grid`-th pixel's rows: a coarse grid's corners): pixels
// with no rows (background), one row, or two (a scalar one and an RGB one, as a pixel's diffuse
// and specular rows), of lengths 0 to `longest`, some indices used twice in a row.
RowSet film_rows(size_t width, size_t height, size_t grid, size_t longest, size_t N, uint64_t seed) {
  Rng rng(seed, 11);
  RowSet F;
  for (size_t y = 0; y < height; y += grid)
    for (size_t x = 0; x < width; x += grid) {
      const uint32_t kind = rng.next() % 4;  // 0: background, 1: one scalar row, 2: one RGB row, 3: both
      for (uint32_t row = 0; row < 2; ++row) {
        if (!(kind == 3 || (kind == 1 && row == 0) || (kind == 2 && row == 1))) continue;
        RowInfo ri;
        ri.target = static_cast<uint32_t>(y * width + x);
        ri.channels = row == 0 ? 1 : 3;
        ri.multiplier = Vec3(0.5f + rng.uniform(), 1.0f, 2.0f * rng.uniform());
        const size_t n = rng.next() % (longest + 1);
        std::vector<uint32_t> w;
        uint32_t last = 0;
        for (size_t k = 0; k < n; ++k) {
          const uint32_t index = k > 0 && rng.uniform() < 0.1f ? last : rng.next() % static_cast<uint32_t>(N);
          last = index;
          w.push_back(pack_scalar(index, float_to_half(rng.uniform() - 0.4f)));
          if (ri.channels == 3) w.push_back(uint32_t(float_to_half(rng.uniform())) << 16 | float_to_half(-rng.uniform()));
        }
        F.append(ri, w);
      }
    }
  return F;
}

TEST(FTilesCpu, EachPixelIsTheSumOfItsRows) {
  const size_t N = 300;
  const std::vector<Coef4> H = random_h(N, 12);
  // A film that no block size divides, and a coarse grid's corners on it.
  for (const auto& [W, Hh, grid] : {std::tuple<size_t, size_t, size_t>{7, 9, 1}, {13, 6, 1}, {11, 10, 2}}) {
    const RowSet F = film_rows(W, Hh, grid, 40, N, W * Hh + grid);
    const FTiles tiles = make_f_tiles(F, W, Hh, SIZE_MAX, grid);
    ASSERT_GT(tiles.kind[0].tiles() + tiles.kind[1].tiles(), 0u);
    std::vector<Vec3> rows(F.rows());
    multiply_rows_cpu(F, H, rows.data(), RowKernel::Generic);
    const Vec3 untouched(-7, -7, -7);
    std::vector<Vec3> want(W * Hh, untouched), got(W * Hh, untouched);
    for (size_t r = 0; r < F.rows(); ++r) {
      Vec3& p = want[F.info[r].target];
      p = (p.x == -7 ? Vec3(0) : p) + rows[r];
    }
    multiply_f_tiles_cpu(tiles, H, got.data(), RowKernel::Generic);
    for (size_t p = 0; p < W * Hh; ++p) {
      if (want[p].x == -7) {  // no rows: left as it was
        EXPECT_EQ(got[p].x, -7) << W << "x" << Hh << " pixel " << p;
        continue;
      }
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[p][c], want[p][c], 1e-5 * (1.0 + std::fabs(want[p][c]))) << W << "x" << Hh << " pixel " << p;
    }
    if (row_kernel_avx2_available()) {
      std::vector<Vec3> fast(W * Hh, untouched);
      multiply_f_tiles_cpu(tiles, H, fast.data(), RowKernel::Avx2);
      EXPECT_EQ(std::memcmp(fast.data(), got.data(), got.size() * sizeof(Vec3)), 0) << "the vector kernel's bits";
    }
  }
}

TEST(FTilesCpu, APixelWithMoreRowsThanATileHoldsLeavesFAsRows) {
  RowSet F;
  for (int r = 0; r < 9; ++r) {
    RowInfo ri;
    ri.target = 0;
    F.append(ri, {pack_scalar(1, float_to_half(0.5f))});
  }
  const FTiles tiles = make_f_tiles(F, 2, 2, SIZE_MAX);
  EXPECT_EQ(tiles.kind[0].tiles() + tiles.kind[1].tiles(), 0u);
}

TEST(FTilesCpu, TheVectorKernelGivesTheGenericBitsAtScale) {
  if (!row_kernel_avx2_available()) GTEST_SKIP() << "this CPU has no AVX2 + F16C";
  const size_t N = 8192;
  const std::vector<Coef4> H = random_h(N, 13);
  const RowSet F = film_rows(64, 48, 1, 200, N, 14);
  const FTiles tiles = make_f_tiles(F, 64, 48, SIZE_MAX);
  std::vector<Vec3> generic(64 * 48), fast(64 * 48);
  multiply_f_tiles_cpu(tiles, H, generic.data(), RowKernel::Generic);
  multiply_f_tiles_cpu(tiles, H, fast.data(), RowKernel::Auto);
  EXPECT_EQ(std::memcmp(generic.data(), fast.data(), generic.size() * sizeof(Vec3)), 0);
}

}  // namespace
}  // namespace relight
