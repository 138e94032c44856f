#pragma once
// The environment tests' open scene (env_test, cpca_test): a Lambertian floor, a glTF-default
// dielectric, a rough metal and a glossy sphere under `env_file`; nothing closes it, so every
// path escapes sooner or later. `rotation`: the environment's "rotation" value as JSON.
#include <string>

#include "test_util.h"

namespace relight::test {

inline std::string open_env_scene(const TempDir& dir, const std::string& env_file, float intensity = 1.5f,
                                  const std::string& rotation = "0", bool spheres = true) {
  const std::string sphere_geometry = R"(,
    {"shape": "sphere", "center": [-0.9, 0.4, 0], "radius": 0.4, "segments": 48, "material": "dielectric"},
    {"shape": "sphere", "center": [0, 0.4, 0.3], "radius": 0.4, "segments": 48, "material": "metal"},
    {"shape": "sphere", "center": [0.9, 0.4, 0], "radius": 0.4, "segments": 48, "material": "glossy"})";
  return dir.write("scene.json", R"({
  "camera": {"position": [0, 1.2, 3.6], "target": [0, 0.4, 0], "fov": 40},
  "film": {"width": 40, "height": 30, "spp": 16},
  "materials": {
    "floor": {"baseColor": [0.6, 0.55, 0.5], "roughness": 1.0, "specular": 0},
    "dielectric": {"baseColor": [0.7, 0.7, 0.7], "roughness": 1.0},
    "metal": {"baseColor": [0.95, 0.64, 0.54], "metallic": 1.0, "roughness": 0.45},
    "glossy": {"baseColor": [0.1, 0.25, 0.6], "roughness": 0.2, "specular": 1.0}
  },
  "geometry": [
    {"shape": "quad", "material": "floor", "corners": [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]]})" +
                        (spheres ? sphere_geometry : std::string()) + R"(
  ],
  "lights": [],
  "environment": {"file": ")" + env_file + R"(", "intensity": )" + std::to_string(intensity) +
                        R"(, "rotation": )" + rotation + R"(}
})");
}

}  // namespace relight::test
