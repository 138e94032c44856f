#pragma once
// Helpers shared by the tests: temporary directories and scene files written on the fly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "scene/scene.h"

namespace relight::test {

// A fresh directory under the build tree's temp area, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("relight_test_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string source_dir() { return RELIGHT_SOURCE_DIR; }

// The same scene `k` times the size, lit the same: geometry, camera and lights scaled about the
// origin, point and spot intensities by k^2 (radiance falls off as 1 / r^2; a rect light's
// radiance and a sun's irradiance do not change).
inline Scene scaled(Scene s, float k) {
  for (Vec3& p : s.positions) p = p * k;
  s.bounds_min = s.bounds_min * k, s.bounds_max = s.bounds_max * k;
  s.total_area *= double(k) * k;
  s.camera.position = s.camera.position * k;
  for (Light& l : s.lights) {
    l.position = l.position * k, l.rect_u = l.rect_u * k, l.rect_v = l.rect_v * k;
    if (l.type == Light::Type::Point || l.type == Light::Type::Spot) l.intensity *= k * k;
  }
  return s;
}

}  // namespace relight::test
