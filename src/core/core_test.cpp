#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <fstream>

#include "core/color.h"
#include "core/display.h"
#include "core/error.h"
#include "core/fileio.h"
#include "core/image.h"
#include "test_util.h"

namespace relight {
namespace {

constexpr char kMagic[8] = {'R', 'L', 'T', 'E', 'S', 'T', 0, 0};

TEST(FileIo, ContainerRoundTrip) {
  test::TempDir dir;
  std::vector<uint8_t> payload = {1, 2, 3, 4, 5};
  write_container(dir / "a.bin", kMagic, 3, payload);
  EXPECT_EQ(read_container(dir / "a.bin", kMagic, 3), payload);
}

TEST(FileIo, ContainerRejectsCorruption) {
  test::TempDir dir;
  std::vector<uint8_t> payload(1000, 7);
  auto f = dir / "a.bin";
  write_container(f, kMagic, 3, payload);
  // A future version.
  EXPECT_THROW(read_container(f, kMagic, 2), Error);
  // Another kind of file.
  const char other[8] = {'X', 'X', 0, 0, 0, 0, 0, 0};
  EXPECT_THROW(read_container(f, other, 3), Error);
  // A flipped byte in the payload.
  {
    std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(500);
    io.put(8);
  }
  try {
    read_container(f, kMagic, 3);
    FAIL() << "corruption not detected";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  // Truncated.
  write_container(f, kMagic, 3, payload);
  std::filesystem::resize_file(f, 600);
  EXPECT_THROW(read_container(f, kMagic, 3), Error);
}

TEST(FileIo, AtomicWriteLeavesNothingOnFailure) {
  test::TempDir dir;
  auto f = dir / "out.exr";
  EXPECT_THROW(atomic_write(f, [](const std::filesystem::path& tmp) {
                 std::ofstream(tmp) << "partial";
                 throw Error("boom");
               }),
               Error);
  EXPECT_FALSE(std::filesystem::exists(f));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// A kill while a temporary is being written (a farm's SIGTERM, a ctrl-C) removes it; the process
// still ends by that signal. A write that has finished is kept. (The death test re-runs this
// test in a fresh process, "threadsafe": the libraries' threads make forking unsafe; the child
// finds the parent's folder in the environment.)
TEST(FileIo, ASignalRemovesTheTemporaryBeingWritten) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const char* kDirVar = "RELIGHT_TEST_SIGNAL_DIR";
  if (const char* in_child = std::getenv(kDirVar)) {
    const std::filesystem::path dir = in_child;
    const int sig = std::atoi(std::getenv("RELIGHT_TEST_SIGNAL"));
    remove_temporaries_on_signals();
    atomic_write(dir / "done.exr", [](const std::filesystem::path& tmp) { std::ofstream(tmp) << "complete"; });
    atomic_write(dir / "out.exr", [sig](const std::filesystem::path& tmp) {
      std::ofstream(tmp) << "partial" << std::flush;
      std::raise(sig);
    });
    std::exit(0);  // (not reached)
  }
  test::TempDir dir;
  for (int sig : {SIGTERM, SIGINT}) {
    setenv(kDirVar, dir.path().c_str(), 1);
    setenv("RELIGHT_TEST_SIGNAL", std::to_string(sig).c_str(), 1);
    EXPECT_EXIT(std::exit(1), ::testing::KilledBySignal(sig), "");
    unsetenv(kDirVar);
    const auto done = dir / "done.exr";
    EXPECT_TRUE(std::filesystem::exists(done));
    EXPECT_FALSE(std::filesystem::exists(dir / "out.exr"));
    size_t others = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) others += e.path() != done;
    EXPECT_EQ(others, 0u) << "a temporary was left behind";
    std::filesystem::remove(done);
  }
}

// The lit channels come first (frame loops rewrite only them, src/gpu/relighter_gpu.h).
TEST(Image, TheLitChannelsComeFirst) {
  const std::vector<std::string> c = render_channels();
  ASSERT_GT(c.size(), kLitChannels);
  EXPECT_EQ(std::vector<std::string>(c.begin(), c.begin() + kLitChannels),
            (std::vector<std::string>{"R", "G", "B", "A", "direct.R", "direct.G", "direct.B", "indirect.R", "indirect.G",
                                      "indirect.B"}));
  EXPECT_EQ(c[kLitChannels], "albedo.R");
}

TEST(Image, ExrRoundTripKeepsChannelsAndValues) {
  test::TempDir dir;
  Image img(3, 2, render_channels());
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = 0.25f * static_cast<float>(i);
  write_exr(dir / "a.exr", img, "Linear Rec.709 (sRGB)");
  Image back = read_exr(dir / "a.exr");
  ASSERT_EQ(back.width, 3);
  ASSERT_EQ(back.height, 2);
  ASSERT_EQ(back.nc(), img.nc());
  // OpenEXR may reorder channels alphabetically; compare by name.
  for (int c = 0; c < img.nc(); ++c) {
    int bc = back.channel(img.channels[c]);
    ASSERT_GE(bc, 0) << img.channels[c];
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 3; ++x) EXPECT_EQ(back.at(x, y, bc), img.at(x, y, c));
  }
}

TEST(Display, BuiltinConfigIsThePiecewiseSrgbCurve) {
  unsetenv("OCIO");
  Display d;
  std::vector<float> rgb = {0.0f, 0.0031308f, 0.18f, 0.5f, 1.0f, 4.0f};
  d.apply(rgb);
  auto srgb = [](float v) {
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
  };
  EXPECT_NEAR(rgb[0], 0.0f, 1e-4);
  EXPECT_NEAR(rgb[1], srgb(0.0031308f), 1e-4);
  EXPECT_NEAR(rgb[2], srgb(0.18f), 1e-4);
  EXPECT_NEAR(rgb[3], srgb(0.5f), 1e-4);
  EXPECT_NEAR(rgb[4], 1.0f, 1e-4);
  EXPECT_NEAR(rgb[5], 1.0f, 1e-4);  // clamped
  EXPECT_EQ(d.input_colorspace(), "Linear Rec.709 (sRGB)");
}

TEST(Display, HonoursOcioEnvironmentAndStudioConfig) {
  // The repository's own studio-style fixture: scene_linear is ACEScg, not Rec.709.
  const std::string studio = test::source_dir() + "/tests/data/ocio/studio.ocio";
  ASSERT_TRUE(std::filesystem::exists(studio)) << studio;
  setenv("OCIO", studio.c_str(), 1);
  Display d;
  EXPECT_NE(d.description().find("$OCIO"), std::string::npos);
  EXPECT_EQ(d.input_colorspace(), "Linear Rec.709 (sRGB)");
  std::vector<float> rgb = {0.18f, 0.18f, 0.18f};
  d.apply(rgb);
  EXPECT_GT(rgb[0], 0.2f);
  EXPECT_LT(rgb[0], 0.6f);
  unsetenv("OCIO");
}

TEST(Display, UnknownViewIsAnError) {
  unsetenv("OCIO");
  DisplayOptions o;
  o.view = "Filmic";
  EXPECT_THROW(Display d(o), Error);
}

// normalize() of vectors whose squared length overflows or underflows a float keeps their
// direction (a light aimed at a point 1e30 away); zero and non-finite vectors give 0.
TEST(Math, NormalizeSurvivesHugeAndTinyVectors) {
  for (float scale : {1.0f, 1e30f, -1e30f, 1e-30f, 5e37f}) {
    const Vec3 n = normalize(Vec3(3, 0, 4) * scale);
    EXPECT_NEAR(length(n), 1.0f, 1e-6f) << scale;
    EXPECT_NEAR(n.x, std::copysign(0.6f, scale), 1e-6f) << scale;
    EXPECT_NEAR(n.z, std::copysign(0.8f, scale), 1e-6f) << scale;
  }
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  for (const Vec3& v : {Vec3(0, 0, 0), Vec3(inf, 0, 0), Vec3(nan, 1, 0)}) {
    const Vec3 n = normalize(v);
    EXPECT_TRUE(n.x == 0 && n.y == 0 && n.z == 0);
  }
}

TEST(Color, BlackbodyIsNormalizedAndOrdered) {
  Vec3 warm = blackbody_rgb(2700), d65 = blackbody_rgb(6504), cool = blackbody_rgb(12000);
  EXPECT_NEAR(luminance(warm), 1.0f, 1e-4);
  EXPECT_NEAR(luminance(cool), 1.0f, 1e-4);
  EXPECT_GT(warm.x, warm.z);  // warm light is red-heavy
  EXPECT_LT(cool.x, cool.z);  // cool light is blue-heavy
  // A 6504 K blackbody is close to (not exactly at) the D65 white point.
  EXPECT_NEAR(d65.x, 1.0f, 0.08f);
  EXPECT_NEAR(d65.z, 1.0f, 0.12f);
}

}  // namespace
}  // namespace relight
