// Light type codes, written once for C++ and GLSL: the values of relight::Light::Type
// (scene/scene.h; scene/shading.cpp checks them), of GpuLight::type (shaders/common.h) and of
// ShadedLight::type (scene/shading_common.h).
#ifndef RELIGHT_SCENE_LIGHT_TYPES_H
#define RELIGHT_SCENE_LIGHT_TYPES_H

#define LIGHT_POINT 0u
#define LIGHT_SPOT 1u
#define LIGHT_DIRECTIONAL 2u
#define LIGHT_RECT 3u

#endif
