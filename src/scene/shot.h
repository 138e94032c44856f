#pragma once
// Shot files: a light animation over a locked scene (format in scenes/README.md, "Shot files").
// A shot names its scene and transfer file, a frame range and rate, a light rig whose
// parameters are keyframed, optional keys over the scene's environment (intensity, exposure,
// tint, rotation, on/off; another map for the whole shot), the output path pattern (`#` = one
// digit of frame padding), the AOVs to write and optional display PNGs. Parsed as strictly as
// scenes; every frame of the range is evaluated and checked at load, so a bad key fails before
// any frame is rendered.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/display.h"
#include "scene/scene.h"
#include "scene/shading.h"

namespace relight {

// How a keyframed parameter moves between keys. Outside the keys it holds the first/last value.
enum class Interpolation {
  Linear,  // piecewise linear
  Smooth,  // Catmull-Rom through the keys (C1; tangents from neighbouring keys, non-uniform spacing)
  Step,    // holds each key's value until the next key
};

// A parameter of 1 to 3 components: a constant or keys at (possibly fractional) frames.
struct Curve {
  int dims = 1;
  Interpolation interpolation = Interpolation::Linear;
  std::vector<double> frames;  // strictly increasing; one entry for a constant
  std::vector<Vec3> values;    // 1-D curves use .x
  Vec3 evaluate(double frame) const;
  bool animated() const { return frames.size() > 1; }
};

// One light of the rig: overrides the scene light of the same name, or adds a new light.
struct RigLight {
  std::string name;
  int scene_index = -1;  // the scene light it overrides; -1: a light added by the shot
  Light base;            // the scene light, or the new light's static parameters
  std::optional<Curve> position, direction, target, color, temperature, intensity, exposure,
      cone_angle, softness, enabled;
  Vec3 rect_up;          // rect lights: the up vector their edges are rebuilt from when aimed
  float rect_w = 0, rect_h = 0;
  bool typed = false, size_given = false, up_given = false;  // what the entry gave (bind_shot)
  Light at(double frame) const;  // the light at a frame (not checked; Shot::lights_at checks)
};

// The environment's look at a frame (what a frame engine needs besides the map itself).
struct EnvironmentLook {
  bool enabled = true;
  float intensity = 1;  // Environment::intensity
  float exposure = 0;   // stops, on top of intensity
  Vec3 tint{1, 1, 1};   // linear RGB multiplier
  Mat3 rotation = Mat3::identity();  // Environment::rotation_matrix()'s convention (map to world)
};

// A shot's "environment": keys over the scene's environment; what it does not give stays the
// scene's. The rotation, when given, replaces the scene's (it does not compose with it).
struct ShotEnvironment {
  std::filesystem::path file;  // another map for the whole shot; empty: the scene's
  Image map;                   // `file`'s map (read by bind_shot)
  std::optional<Curve> intensity, exposure, tint, angle, enabled;  // angle: degrees
  Vec3 axis{0, 1, 0};          // unit ("rotation": DEG is about +Y); the environment turns by -angle
};

struct Shot {
  std::string source;                  // the shot file
  std::filesystem::path scene, transfer;  // resolved against the shot file's folder
  int first = 1, last = 1;             // frame range, inclusive
  double rate = 24;                    // frames per second ("time" keys, EXR metadata)
  std::string output;                  // EXR path pattern, resolved; contains one run of '#'
  std::string png;                     // PNG path pattern; empty: none (or beside, below)
  bool png_beside = false;             // "png": true: beside each EXR (follows an -o override)
  std::vector<std::string> aovs;       // AOV groups to write (see aov_channels)
  std::optional<DisplayOptions> display;
  std::optional<Curve> exposure;       // camera exposure in stops, keyframable
  std::optional<ShadingRate> shading_rate;  // "shadingRate" (render --shading-rate overrides it)
  std::optional<uint32_t> shadow_map_size;  // "shadowMapSize" (render --shadow-map-size overrides it)
  bool keep_scene_lights = true;       // false: only the rig's lights are used
  std::vector<RigLight> rig;
  std::optional<ShotEnvironment> environment;  // "environment"; none: the scene's look every frame

  // The full light list at a frame: scene lights (overridden by the rig where named) then the
  // rig's new lights. Throws Error naming the shot file, light and frame on an invalid light.
  std::vector<Light> lights_at(const Scene& base, int frame) const;
  float exposure_at(int frame) const { return exposure ? exposure->evaluate(frame).x : 0.0f; }
  // The environment's look at a frame: the shot's keys over the scene environment's own look
  // (its intensity, exposure, tint, on/off and rotation where the shot keys none); none when the
  // scene has no environment. Throws Error naming the shot file, key and frame on an invalid value.
  std::optional<EnvironmentLook> environment_at(const Scene& base, int frame) const;
};

// Parses a shot file (syntax, types, ranges, key order). Throws Error naming file and key.
Shot load_shot(const std::filesystem::path& path);
// Binds the rig to the scene's lights by name (an entry without a type must name a scene light;
// one with a type and a new name adds a light), then evaluates and checks every frame of the
// range, so a bad value fails before any frame is rendered. A shot "environment" needs a scene
// with one; its "file" is read here.
void bind_shot(Shot& shot, const Scene& scene);

// True when `path` is a JSON file whose top level names a "scene": a shot, not a scene. Fails
// naming the file when it is not JSON at all (so a broken shot is not taken for a scene).
bool is_shot_file(const std::filesystem::path& path);

// The most frames a shot's range or a frame list may hold (11.5 hours at 24 fps): every frame
// of a range is evaluated and checked on load (~1 us each), so a longer one is a typo that
// would take minutes to refuse.
inline constexpr long kMaxShotFrames = 1000000;

// "1-48", "1-48x2", "1,5,9", "1-10,20-30x5": frames in the order given, duplicates dropped.
// Throws Error naming `key` on malformed text, an empty range, a step < 1, or more than
// kMaxShotFrames frames.
std::vector<int> parse_frame_list(const std::string& text, const std::string& key = "--frames");

// Replaces the one run of '#' in `pattern` by `frame` zero-padded to the run's length.
std::string expand_frame_pattern(const std::string& pattern, int frame);
// Throws Error (naming file and key) unless `pattern` has exactly one run of '#'.
void check_frame_pattern(const std::string& pattern, const std::string& file, const std::string& key);

// AOV groups and their channels: beauty (R, G, B, A), direct, indirect, albedo (.R .G .B),
// N (N.X N.Y N.Z), Z. Throws Error naming `key` for an unknown name.
std::vector<std::string> aov_channels(const std::vector<std::string>& aovs, const std::string& file,
                                      const std::string& key);

}  // namespace relight
