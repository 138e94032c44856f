#pragma once
// Environments with known answers, made in code, in the lat-long layout of sh::project_latlong
// and scene/scene.h's Environment (channels R, G, B; rotation 0: directions in the map's frame).
#include <functional>

#include <Eigen/Core>

#include "core/image.h"

namespace relight::sh {

// A width × height map whose texel (x, y) is the solid-angle mean of `radiance` over the texel,
// from s × s sub-samples (s = `supersample`): equally spaced in u and in cos θ, so each carries
// the same solid angle. supersample 1 samples the texel centre (u, v of sh::latlong_direction).
Image latlong_from_function(int width, int height,
                            const std::function<Vec3(const Eigen::Vector3d&)>& radiance,
                            int supersample = 1);

// L(ω) = radiance everywhere.
Image constant_environment(int width, int height, const Vec3& radiance);

// A uniform spherical cap (`direction`, angular radius `radius` in radians, `radiance`) over
// `background`; texels on its edge hold their covered share (supersample² sub-samples).
// Irradiance from the cap alone, at a normal n that sees all of it: π sin²(radius) (n · direction)
// times its radiance.
Image disc_environment(int width, int height, const Eigen::Vector3d& direction, double radius,
                       const Vec3& radiance, const Vec3& background = Vec3(0),
                       int supersample = 8);

// A sky linear in y: L(ω) = bottom + (top − bottom)(1 + ω_y)/2 (bands 0 and 1 only). Its
// irradiance is exactly E(n) = π (top + bottom)/2 + (2π/3) (top − bottom)/2 · n_y.
Image sky_gradient_environment(int width, int height, const Vec3& bottom, const Vec3& top);

}  // namespace relight::sh
