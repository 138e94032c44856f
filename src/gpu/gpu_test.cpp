// The GPU transfer stage against the CPU reference path, under the validation layer: any
// validation message fails the test.
#include <gtest/gtest.h>

#include "gpu/transfer_gpu.h"
#include "gpu/vulkan.h"
#include "transfer/precompute.h"
#include "transfer/relight_cpu.h"
#include "test_util.h"

namespace relight {
namespace {

std::unique_ptr<gpu::Context> make_context() {
  std::string why;
  if (!gpu::Context::available(&why)) return nullptr;
  gpu::ContextOptions o;
  o.validation = true;
  return std::make_unique<gpu::Context>(o);
}

TEST(Vulkan, DeviceSelectionExplainsEveryDevice) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  int chosen = 0;
  for (const auto& d : ctx->devices()) {
    EXPECT_FALSE(d.reason.empty()) << d.name;
    chosen += d.chosen;
  }
  EXPECT_EQ(chosen, 1);
  EXPECT_FALSE(ctx->name().empty());
}

TEST(Vulkan, ErrorsNameTheCall) {
  try {
    RELIGHT_VK(VK_ERROR_DEVICE_LOST);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("VK_ERROR_DEVICE_LOST"), std::string::npos) << e.what();
  }
}

void compare_stage(bool multibounce, int coeffs) {
  auto ctx = make_context();
  if (!ctx) GTEST_SKIP() << "no Vulkan device";
  Scene s = load_scene(test::source_dir() + "/scenes/cornell_box.json", {24, 20, 0});
  RayTracer rt(s);
  PrecomputeSettings ps;
  ps.gather_count = 700;  // not a power of two
  ps.paths = 32;
  ps.gather_paths = 16;
  ps.coeffs = coeffs;
  ps.coeffs_m = coeffs;
  Transfer t = precompute(rt, ps, 0, UINT32_MAX, false);
  CpuRelighter cpu(rt, t);
  uint64_t rays = 0;
  std::vector<Vec3> D = cpu.gather_direct(s.lights, {}, rays);
  std::vector<Vec3> want = cpu.indirect(multibounce ? cpu.multibounce(D) : D);
  gpu::GpuTransfer g(*ctx, t);
  std::vector<std::pair<std::string, double>> timings;
  std::vector<Vec3> got = g.indirect(D, multibounce, &timings);
  ASSERT_EQ(got.size(), want.size());
  double num = 0, den = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    Vec3 w = vmax(want[i], Vec3(0));
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(got[i][c]));
      num += (got[i][c] - w[c]) * (got[i][c] - w[c]);
      den += w[c] * w[c];
    }
  }
  EXPECT_LT(std::sqrt(num / den), 1e-5) << "GPU vs CPU relRMSE of the indirect";
  EXPECT_FALSE(timings.empty());
  for (const auto& m : ctx->validation_messages()) ADD_FAILURE() << "validation: " << m;
}

TEST(GpuTransfer, MatchesCpuWithMultibounce) { compare_stage(true, 64); }
TEST(GpuTransfer, MatchesCpuSingleBounceAllCoefficients) { compare_stage(false, 0); }

}  // namespace
}  // namespace relight
