#pragma once
// The viewport's plain functions (no window, no device): what a relit frame looks like on
// screen (an AOV through the display transform), where things of the scene land in the frame
// and what is under a frame pixel. Positions come from the view samples, so picking needs no
// ray tracing.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/display.h"
#include "core/image.h"
#include "gather/view_samples.h"
#include "scene/scene.h"
#include "transfer/transfer.h"
#include "ui/aov.h"

namespace relight::ui {


// The per-pixel truncation error estimate of the transfer's F rows: sqrt(1 - kept) of the
// pixel's rows (the relative L2 norm of the coefficients dropped from its rows; the tool's own
// error estimate, docs/DESIGN.md "The math"), 0 for pixels without rows. width x height.
std::vector<float> truncation_error(const Transfer& transfer);

// The frame as the viewport shows it: 8-bit B, G, R, A, row 0 at the top. Beauty, direct and
// indirect are scene-referred: scaled by 2^exposure, then through `display` (OCIO) or, with no
// display ("Raw"), clamped as they are. Albedo goes through the display without exposure;
// normals map [-1, 1] to [0, 1] and the error estimate is a heat map (0 black, 10% and more
// white-hot), both without the display transform. Background pixels (coverage 0) are black.
void frame_to_bgra(const Image& frame, Aov aov, float exposure, const Display* display,
                   const std::vector<float>& error, std::vector<uint8_t>& bgra);

// The linear values of a pixel's AOVs, its surface and material, for the pixel inspector.
struct PixelInfo {
  int x = 0, y = 0;
  Vec3 beauty, direct, indirect, albedo, normal;
  float depth = 0, error = 0;
  bool surface = false;  // any sub-sample hit geometry
  Vec3 position;         // the first hitting sub-sample's position (world)
  Vec3 shading_normal;   // and its shading normal
  uint32_t triangle = UINT32_MAX, material = UINT32_MAX;
};
PixelInfo inspect(const Image& frame, const ViewSamples& view, const Scene& scene, const std::vector<float>& error,
                  int x, int y);

// A pixel's surface point from the view samples (the sub-sample nearest the pixel's centre
// that hit geometry); nothing for background pixels or pixels outside the frame.
struct Pick {
  Vec3 position, normal;  // world; the shading normal, facing the camera
  uint32_t triangle = UINT32_MAX;
};
std::optional<Pick> pick(const ViewSamples& view, int x, int y);

// Camera projection in frame pixels (x right, y down, (0, 0) the top-left corner; as
// camera_ray): nothing for points behind the camera.
std::optional<Vec2> project(const Camera& camera, int width, int height, const Vec3& p);
// The point at depth `depth` (along the camera's forward axis) under frame pixel (x, y).
Vec3 unproject(const Camera& camera, int width, int height, float x, float y, float depth);
float camera_depth(const Camera& camera, const Vec3& p);

}  // namespace relight::ui
