// `relight compare` end to end on constructed images with known answers: metrics, thresholds,
// exit codes, diff images, folder mode with a missing frame and a corrupted reference.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>

#include "core/image.h"
#include "core/error.h"
#include "core/metrics.h"
#include "test_util.h"

namespace relight {
namespace {

struct CliResult {
  int code;
  std::string out;
};

CliResult relight(const std::string& args) {
  std::string cmd = std::string(RELIGHT_BINARY) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// 10 x 10 RGB image of constant value v.
Image flat(float v) {
  Image img(10, 10, {"R", "G", "B"});
  for (float& x : img.data) x = v;
  return img;
}

TEST(Compare, KnownMetricsAndThresholds) {
  test::TempDir dir;
  Image ref = flat(1.0f), test = flat(1.0f);
  // 4 of 100 pixels off by 0.5 in R only: sum d^2 = 4 * 0.25 = 1, sum ref^2 = 300.
  for (int i = 0; i < 4; ++i) test.at(i, 0, 0) = 1.5f;
  test.at(3, 0, 0) = 1.75f;  // the largest error, at (3, 0)
  write_exr(dir / "ref.exr", ref, "lin_rec709");
  write_exr(dir / "test.exr", test, "lin_rec709");
  double num = 3 * 0.25 + 0.75 * 0.75;
  double relrmse = std::sqrt(num / 300), rmse = std::sqrt(num / 300);
  std::string a = (dir / "test.exr").string(), b = (dir / "ref.exr").string();

  // No tolerance given (--threshold only sets the reported share): the default fails it.
  CliResult r = relight("compare " + a + " " + b + " --json --threshold 0.1");
  ASSERT_EQ(r.code, 1) << r.out;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["relrmse"].get<double>(), relrmse, 1e-6);
  EXPECT_NEAR(j["rmse"].get<double>(), rmse, 1e-6);
  EXPECT_NEAR(j["psnr"].get<double>(), 20 * std::log10(1.0 / rmse), 1e-4);
  EXPECT_NEAR(j["max_abs"].get<double>(), 0.75, 1e-6);
  EXPECT_EQ(j["max_at"][0].get<int>(), 3);
  EXPECT_EQ(j["max_at"][1].get<int>(), 0);
  EXPECT_EQ(j["max_channel"].get<std::string>(), "R");
  EXPECT_NEAR(j["over_percent"].get<double>(), 4.0, 1e-9);
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_NE(j["reason"].get<std::string>().find("the default"), std::string::npos) << r.out;
  // The same metrics with a tolerance that admits them: a pass.
  r = relight("compare " + a + " " + b + " --json --threshold 0.1 --failrelative 1");
  ASSERT_EQ(r.code, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["relrmse"].get<double>(), relrmse, 1e-6);
  EXPECT_NEAR(j["over_percent"].get<double>(), 4.0, 1e-9);
  EXPECT_TRUE(j["pass"].get<bool>());

  // Relative: passes just above the known relRMSE, fails just below.
  EXPECT_EQ(relight("compare " + a + " " + b + " --failrelative " + std::to_string(relrmse * 1.01)).code, 0);
  EXPECT_EQ(relight("compare " + a + " " + b + " --failrelative " + std::to_string(relrmse * 0.99)).code, 1);
  // Absolute: any pixel over 0.6 fails; 0.8 passes.
  EXPECT_EQ(relight("compare " + a + " " + b + " --fail 0.6").code, 1);
  EXPECT_EQ(relight("compare " + a + " " + b + " --fail 0.8").code, 0);
  // Percent: 4% of pixels are over 0.1: allowed at 4%, not at 3.9%.
  EXPECT_EQ(relight("compare " + a + " " + b + " --fail 0.1 --failpercent 4").code, 0);
  EXPECT_EQ(relight("compare " + a + " " + b + " --fail 0.1 --failpercent 3.9").code, 1);
  // Channel selection: G and B are identical.
  j = nlohmann::json::parse(relight("compare " + a + " " + b + " --channels G,B --json --failrelative 0").out);
  EXPECT_EQ(j["relrmse"].get<double>(), 0);
  EXPECT_TRUE(j["pass"].get<bool>());

  // Diff image: |test - ref| per channel, and an amplified PNG beside it.
  std::string d = (dir / "diff.exr").string();
  EXPECT_EQ(relight("compare " + a + " " + b + " --diff " + d + " --fail 0.8").code, 0);
  Image diff = read_exr(d);
  EXPECT_FLOAT_EQ(diff.at(3, 0, 0), 0.75f);
  EXPECT_FLOAT_EQ(diff.at(1, 0, 0), 0.5f);
  EXPECT_FLOAT_EQ(diff.at(5, 5, 1), 0.0f);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "diff.png"));

  // Errors exit 2: a missing file, a missing channel, a size mismatch, a corrupted file.
  EXPECT_EQ(relight("compare " + a + " " + (dir / "nothere.exr").string()).code, 2);
  EXPECT_EQ(relight("compare " + a + " " + b + " --channels Z").code, 2);
  Image small(5, 5, {"R", "G", "B"});
  write_exr(dir / "small.exr", small, "lin_rec709");
  EXPECT_EQ(relight("compare " + a + " " + (dir / "small.exr").string()).code, 2);
  std::filesystem::copy_file(b, dir / "corrupt.exr");
  std::filesystem::resize_file(dir / "corrupt.exr", std::filesystem::file_size(b) / 2);
  EXPECT_EQ(relight("compare " + a + " " + (dir / "corrupt.exr").string()).code, 2);
  // A NaN in the test image fails (exit 1), never passes.
  test.at(7, 7, 2) = NAN;
  write_exr(dir / "nan.exr", test, "lin_rec709");
  EXPECT_EQ(relight("compare " + (dir / "nan.exr").string() + " " + b).code, 1);
}

// Like idiff, compare with no tolerance given fails on any difference over 1e-6: a gate that
// forgets its tolerance fails loudly instead of passing any two images of the same size.
TEST(Compare, NoToleranceGivenFailsOnAnyDifference) {
  test::TempDir dir;
  Image grey = flat(0.5f), red(10, 10, {"R", "G", "B"});
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) red.at(x, y, 0) = 1.0f;
  Image near = flat(0.5f), off = flat(0.5f);
  near.at(4, 4, 1) = 0.5f + 5e-7f;  // within 1e-6
  off.at(4, 4, 1) = 0.5f + 4e-6f;   // beyond it
  for (const auto& [name, img] : {std::pair{"grey", &grey}, std::pair{"red", &red}, std::pair{"near", &near},
                                  std::pair{"off", &off}})
    write_exr(dir / (std::string(name) + ".exr"), *img, "lin_rec709");
  auto f = [&](const char* name) { return (dir / (std::string(name) + ".exr")).string(); };
  CliResult r = relight("compare " + f("grey") + " " + f("red"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL: max |error| 0.5 > 1e-6 (the default: no --fail, --failpercent or --failrelative given)"),
            std::string::npos) << r.out;
  EXPECT_EQ(relight("compare " + f("red") + " " + f("grey")).code, 1);
  EXPECT_EQ(relight("compare " + f("grey") + " " + f("red") + " --channels G,B").code, 1);
  EXPECT_EQ(relight("compare " + f("grey") + " " + f("grey")).code, 0);
  EXPECT_EQ(relight("compare " + f("near") + " " + f("grey")).code, 0);
  EXPECT_EQ(relight("compare " + f("off") + " " + f("grey")).code, 1);
  // An explicit tolerance replaces the default, each of the three.
  EXPECT_EQ(relight("compare " + f("off") + " " + f("grey") + " --failrelative 1e-3").code, 0);
  EXPECT_EQ(relight("compare " + f("off") + " " + f("grey") + " --fail 1e-5").code, 0);
  EXPECT_EQ(relight("compare " + f("off") + " " + f("grey") + " --failpercent 1").code, 0);  // (at --threshold 0.01)
  EXPECT_EQ(relight("compare " + f("grey") + " " + f("red") + " --failrelative 1e-3").code, 1);
  // --threshold sets only the reported share: no tolerance.
  EXPECT_EQ(relight("compare " + f("off") + " " + f("grey") + " --threshold 1").code, 1);
  // Folders too.
  std::filesystem::create_directories(dir / "ta");
  std::filesystem::create_directories(dir / "tb");
  write_exr(dir / "ta" / "x.0001.exr", grey, "lin_rec709");
  write_exr(dir / "tb" / "x.0001.exr", red, "lin_rec709");
  std::string folders = "compare " + (dir / "ta").string() + " " + (dir / "tb").string() + " --report " +
                        (dir / "report").string();
  EXPECT_EQ(relight(folders).code, 1);
  write_exr(dir / "tb" / "x.0001.exr", grey, "lin_rec709");
  EXPECT_EQ(relight(folders).code, 0);
}

TEST(Compare, FoldersReportMissingFramesAndWriteHtml) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "ref");
  std::filesystem::create_directories(dir / "test");
  for (int f = 1; f <= 3; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "shot.%04d.exr", f);
    write_exr(dir / "ref" / name, flat(0.5f), "lin_rec709");
    if (f != 2) write_exr(dir / "test" / name, flat(f == 3 ? 0.6f : 0.5f), "lin_rec709");
  }
  std::string args = "compare " + (dir / "test").string() + " " + (dir / "ref").string() +
                     " --report " + (dir / "report").string();
  CliResult r = relight(args + " --failrelative 0.1");
  EXPECT_EQ(r.code, 1) << r.out;  // frame 2 missing
  EXPECT_NE(r.out.find("shot.0002.exr: missing"), std::string::npos) << r.out;
  auto j = nlohmann::json::parse(std::ifstream(dir / "report" / "report.json"));
  ASSERT_EQ(j["frames"].size(), 3u);
  EXPECT_EQ(j["frames"][0]["status"], "pass");
  EXPECT_EQ(j["frames"][1]["status"], "missing");
  EXPECT_EQ(j["frames"][2]["status"], "fail");  // relRMSE 0.2 > 0.1
  EXPECT_EQ(j["frames"][2]["sequence"], "shot.####.exr");
  EXPECT_NEAR(j["frames"][2]["metrics"]["relrmse"].get<double>(), 0.2, 1e-6);
  std::ifstream html(dir / "report" / "index.html");
  std::string text((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("shot.####.exr"), std::string::npos);
  EXPECT_NE(text.find("images/shot.0003.diff.png"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "report" / "images" / "shot.0003.ref.png"));
  // All present and within tolerance: exit 0.
  write_exr(dir / "test" / "shot.0002.exr", flat(0.5f), "lin_rec709");
  EXPECT_EQ(relight(args + " --failrelative 0.3").code, 0);
  // A corrupted reference frame: an error (exit 2), named in the report.
  std::filesystem::resize_file(dir / "ref" / "shot.0001.exr", 40);
  r = relight(args + " --failrelative 0.3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("shot.0001.exr: error"), std::string::npos) << r.out;
}

TEST(Metrics, OverFractionAndDifference) {
  Image a = flat(1), b = flat(1);
  a.at(0, 0, 1) = 1.2f;
  a.at(9, 9, 0) = 0.95f;
  ImageMetrics m = compare_images(a, b, {"R", "G", "B"}, 0.1);
  EXPECT_EQ(m.pixels, 100u);
  EXPECT_EQ(m.over, 1u);  // only (0, 0) is over 0.1
  m = compare_images(a, b, {"R", "G", "B"}, 0.01);
  EXPECT_EQ(m.over, 2u);
  Image d = difference_image(a, b, {"G"});
  EXPECT_NEAR(d.at(0, 0, 0), 0.2f, 1e-6);
  EXPECT_EQ(d.nc(), 1);
}

// The share of pixels whose luminance differs by more than a fraction of the reference's.
TEST(Metrics, LuminanceOverFraction) {
  Image a = flat(1), b = flat(1);
  const std::vector<std::string> rgb = {"R", "G", "B"};
  a.at(0, 0, 1) = 1.2f;   // luminance +0.7152 * 0.2 = +14%
  a.at(9, 9, 0) = 0.95f;  // -0.2126 * 0.05: -1.1%
  a.at(5, 5, 2) = 0.0f;   // -7.2%
  EXPECT_DOUBLE_EQ(luminance_over_fraction(a, b, rgb, 0.05), 0.02);
  EXPECT_DOUBLE_EQ(luminance_over_fraction(a, b, rgb, 0.01), 0.03);
  EXPECT_DOUBLE_EQ(luminance_over_fraction(a, b, rgb, 0.1), 0.01);
  a.at(3, 3, 0) = NAN;
  EXPECT_DOUBLE_EQ(luminance_over_fraction(a, b, rgb, 0.1), 0.02) << "a NaN pixel counts as over";
  // A black reference: any difference above 1e-6 of luminance counts.
  Image z = flat(0), w = flat(0);
  w.at(1, 1, 1) = 1e-3f;
  EXPECT_DOUBLE_EQ(luminance_over_fraction(w, z, rgb, 0.05), 0.01);
  // With a floor: pixels darker in both than 1/100 of the reference's mean do not count.
  Image c = flat(1), r = flat(1);
  c.at(2, 2, 0) = c.at(2, 2, 1) = c.at(2, 2, 2) = 0.002f;  // both near black, 2x apart
  r.at(2, 2, 0) = r.at(2, 2, 1) = r.at(2, 2, 2) = 0.001f;
  c.at(4, 4, 1) = 1.2f;                                     // bright, 14 % apart: counts
  r.at(6, 6, 0) = r.at(6, 6, 1) = r.at(6, 6, 2) = 0.001f;  // dark in the reference only: counts
  EXPECT_DOUBLE_EQ(luminance_over_fraction(c, r, rgb, 0.05), 0.03);
  EXPECT_DOUBLE_EQ(luminance_over_fraction(c, r, rgb, 0.05, 1e-2), 0.02);
  c.at(2, 2, 0) = NAN;
  EXPECT_DOUBLE_EQ(luminance_over_fraction(c, r, rgb, 0.05, 1e-2), 0.03) << "a NaN pixel is not below the floor";
  EXPECT_THROW(luminance_over_fraction(a, b, {"R", "G"}, 0.05), Error);
  EXPECT_THROW(luminance_over_fraction(a, b, {"R", "G", "direct.B"}, 0.05), Error);
}

}  // namespace
}  // namespace relight
