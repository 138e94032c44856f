// The CPU path's row multiplies (transfer/rows_cpu.h): every kernel gives the generic one's bits,
// over rows of every length, scalar and RGB rows mixed, and the generic one is the sum it says.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/rng.h"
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

}  // namespace
}  // namespace relight
