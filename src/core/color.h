#pragma once
// Colour helpers. All colours are linear Rec.709 RGB (scene-referred).
#include "core/math.h"

namespace relight {

// Linear Rec.709 RGB of a blackbody at `kelvin`, normalized to luminance 1, so that a light's
// `temperature` changes hue but not brightness. Valid for 1000 K .. 40000 K.
Vec3 blackbody_rgb(float kelvin);

// sRGB transfer function (IEC 61966-2-1), for texture decoding.
float srgb_to_linear(float v);

}  // namespace relight
