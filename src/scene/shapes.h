#pragma once
// Procedural shapes for JSON scenes: quad, box, sphere, torus and an inline mesh.
#include "scene/builder.h"
#include "scene/json_reader.h"

namespace relight::detail {

// Reads the shape's keys from `o` (not "material" or "transform"); throws on bad values.
MeshData make_shape(JsonObject& o);

// Sphere of `segments` longitudes and segments/2 latitudes (2*s*(s/2-1) triangles), with
// smooth normals; `inward` flips winding and normals (for closed rooms, furnace tests).
MeshData make_sphere(const Vec3& center, float radius, int segments, bool inward);

}  // namespace relight::detail
