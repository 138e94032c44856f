#version 450
// Shadowed direct light at view samples (full BRDF towards the fixed eye) or gather samples
// (their Lambertian stand-ins), one invocation per point: unshadowed_light() or standin_light()
// of src/scene/shading_common.h (the CPU's src/scene/direct.h uses the same), then visibility.
// Visibility from the light's shadow maps (rendered by shadow.vert) or, as the fallback,
// shadow rays traversing the flat BVH of src/gpu/bvh.h. A fused variant shades every changed
// cached light in one pass, each into its cache slot (and, where they are all of the frame's
// lights, their sum too: DIRECT_SPEC_TOTAL); the general shader sums every light.
#extension GL_GOOGLE_include_directive : require
#include "common.h"

layout(local_size_x = RELIGHT_WG) in;
struct Node { vec3 lo; uint index; vec3 hi; uint count; };
struct Tri { vec4 v0, e1, e2; };
layout(std430, binding = DIRECT_BIND_OUTPUT) writeonly buffer Output { vec4 radiance[]; };
layout(std430, binding = DIRECT_BIND_TOTAL) writeonly buffer Total { vec4 total[]; };
// Written by SURFACES_LOOKUP dispatches; SURFACES_READ ones read it through another binding
// (SURFACE_VIS below).
layout(std430, binding = DIRECT_BIND_SURFACE_VIS) writeonly buffer SurfaceVis { vec4 surface_vis[]; };
layout(binding = DIRECT_BIND_MAPS) uniform sampler2DArray maps[RELIGHT_CACHE_SLOTS];
layout(push_constant) uniform Push { DirectPush pc; };
// Shadow views and the fused lights: uniform blocks (uniform loads, no per-point ones).
layout(std140, binding = DIRECT_BIND_VIEWS) uniform Views {
  ShadowView views[RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT];
};
layout(std140, binding = DIRECT_BIND_FUSED) uniform Fused { FusedLight fused[RELIGHT_CACHE_SLOTS]; };
layout(std140, binding = DIRECT_BIND_SCALES) uniform Scales { vec4 scales[RELIGHT_CACHE_SLOTS]; };
// Specialization (DIRECT_SPEC_* in common.h).
layout(constant_id = DIRECT_SPEC_SPECULAR) const uint kSpecular = 1u;
layout(constant_id = DIRECT_SPEC_FUSED) const uint kFused = 0u;
layout(constant_id = DIRECT_SPEC_TOTAL) const uint kTotal = 0u;
layout(constant_id = DIRECT_SPEC_SURFACES) const uint kSurfaces = 0u;
layout(constant_id = DIRECT_SPEC_UNCACHED) const uint kUncached = 0u;
#define FUSED_CONSTANTS(J)                                                                    \
  layout(constant_id = DIRECT_SPEC_FUSED_LIGHT + 3 * J) const uint kType##J = LIGHT_POINT;    \
  layout(constant_id = DIRECT_SPEC_FUSED_LIGHT + 3 * J + 1) const uint kShadows##J = SHADOW_NONE; \
  layout(constant_id = DIRECT_SPEC_FUSED_LIGHT + 3 * J + 2) const uint kFaces##J = 1u;
#if RELIGHT_CACHE_SLOTS != 8
#error "direct.comp declares and shades eight fused lights"
#endif
FUSED_CONSTANTS(0) FUSED_CONSTANTS(1) FUSED_CONSTANTS(2) FUSED_CONSTANTS(3)
FUSED_CONSTANTS(4) FUSED_CONSTANTS(5) FUSED_CONSTANTS(6) FUSED_CONSTANTS(7)
#define RL_ANY_SPECULAR (kSpecular != 0u)
#ifdef RELIGHT_TEXEL
// The texel-buffer variant (CPU devices, see ComputePipeline): the same arrays read as
// RGBA32UI texels, one per 16-byte slot of the std430 structs (integer texels keep every bit).
layout(binding = DIRECT_BIND_POINTS) uniform usamplerBuffer points_t;
layout(binding = DIRECT_BIND_LIGHTS) uniform usamplerBuffer lights_t;
layout(binding = DIRECT_BIND_NODES) uniform usamplerBuffer nodes_t;
layout(binding = DIRECT_BIND_TRIS) uniform usamplerBuffer tris_t;
layout(binding = DIRECT_BIND_SURFACES) uniform usamplerBuffer surfaces_t;
vec4 f4(usamplerBuffer b, uint i) { return uintBitsToFloat(texelFetch(b, int(i))); }
GpuPoint load_point(uint i) {
  uvec4 a = texelFetch(points_t, int(6u * i)), b = texelFetch(points_t, int(6u * i + 1u)),
        c = texelFetch(points_t, int(6u * i + 2u)), d = texelFetch(points_t, int(6u * i + 3u)),
        e = texelFetch(points_t, int(6u * i + 4u)), f = texelFetch(points_t, int(6u * i + 5u));
  return GpuPoint(uintBitsToFloat(a.xyz), uintBitsToFloat(a.w), uintBitsToFloat(b.xyz), uintBitsToFloat(b.w),
                  uintBitsToFloat(c.xyz), uintBitsToFloat(c.w), uintBitsToFloat(d.xyz), uintBitsToFloat(d.w),
                  uintBitsToFloat(e.xyz), e.w, uintBitsToFloat(f.xyz), f.w);
}
GpuLight load_light(uint k) {
  uvec4 a = texelFetch(lights_t, int(5u * k)), b = texelFetch(lights_t, int(5u * k + 1u)),
        c = texelFetch(lights_t, int(5u * k + 2u)), d = texelFetch(lights_t, int(5u * k + 3u)),
        e = texelFetch(lights_t, int(5u * k + 4u));
  return GpuLight(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w, uintBitsToFloat(c.xyz),
                  uintBitsToFloat(c.w), uintBitsToFloat(d.xyz), uintBitsToFloat(d.w), uintBitsToFloat(e.xyz), e.w);
}
Node load_node(uint i) {
  uvec4 a = texelFetch(nodes_t, int(2u * i)), b = texelFetch(nodes_t, int(2u * i + 1u));
  return Node(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w);
}
Tri load_tri(uint i) { return Tri(f4(tris_t, 3u * i), f4(tris_t, 3u * i + 1u), f4(tris_t, 3u * i + 2u)); }
GpuSurface load_surface(uint g) {
  uvec4 a = texelFetch(surfaces_t, int(2u * g)), b = texelFetch(surfaces_t, int(2u * g + 1u));
  return GpuSurface(uintBitsToFloat(a.xyz), 0u, uintBitsToFloat(b.xyz), 0u);
}
// (Read as texels: lavapipe loads a storage buffer lane by lane, which cost the fused pass a
// third of its time here.)
layout(binding = DIRECT_BIND_SURFACE_VIS_READ) uniform samplerBuffer surface_vis_t;
#define SURFACE_VIS(i) texelFetch(surface_vis_t, int(i))
#else
layout(std430, binding = DIRECT_BIND_POINTS) readonly buffer Points { GpuPoint points[]; };
layout(std430, binding = DIRECT_BIND_LIGHTS) readonly buffer Lights { GpuLight lights[]; };
layout(std430, binding = DIRECT_BIND_NODES) readonly buffer Nodes { Node nodes[]; };
layout(std430, binding = DIRECT_BIND_TRIS) readonly buffer Tris { Tri tris[]; };
layout(std430, binding = DIRECT_BIND_SURFACES) readonly buffer Surfaces { GpuSurface surfaces[]; };
GpuPoint load_point(uint i) { return points[i]; }
GpuLight load_light(uint k) { return lights[k]; }
Node load_node(uint i) { return nodes[i]; }
Tri load_tri(uint i) { return tris[i]; }
GpuSurface load_surface(uint g) { return surfaces[g]; }
layout(std430, binding = DIRECT_BIND_SURFACE_VIS_READ) readonly buffer SurfaceVisRead { vec4 surface_vis_read[]; };
#define SURFACE_VIS(i) surface_vis_read[i]
#endif

#define RL_ALBEDO_TABLE 1
#include "scene/shading_common.h"
layout(std140, binding = DIRECT_BIND_ALBEDO) uniform AlbedoTable { vec4 albedo_table[RL_ALBEDO_FLOATS / 4u]; };
float albedo_table_value(uint k) { return albedo_table[k >> 2u][k & 3u]; }
#include "shadow_common.glsl"
#include "light_sum.glsl"

bool box_hit(vec3 lo, vec3 hi, vec3 org, vec3 inv_dir, float tmax) {
  vec3 t0 = (lo - org) * inv_dir, t1 = (hi - org) * inv_dir;
  vec3 tn = min(t0, t1), tf = max(t0, t1);
  float a = max(max(tn.x, tn.y), max(tn.z, 0.0));
  float b = min(min(tf.x, tf.y), min(tf.z, tmax));
  return a <= b;
}

// Any hit with 0 < t < tmax (Moller-Trumbore), walking the nodes in their depth-first order
// without a stack (src/gpu/bvh.h: a missed internal node skips to the node after its subtree).
// Any hit will do, so the order does not matter, and a stack indexed per lane costs a CPU
// device a scatter or gather a push or pop.
bool occluded(vec3 org, vec3 dir, float tmax) {
  vec3 inv_dir = 1.0 / dir;
  for (uint id = 0u; id < pc.nodes;) {
    Node n = load_node(id);
    bool hit = box_hit(n.lo, n.hi, org, inv_dir, tmax);
    if (n.count == 0u) {
      id = hit ? id + 1u : n.index;
      continue;
    }
    id += 1u;
    if (!hit) continue;
    for (uint i = n.index; i < n.index + n.count; ++i) {
      Tri t = load_tri(i);
      vec3 pv = cross(dir, t.e2.xyz);
      float det = dot(t.e1.xyz, pv);
      if (det == 0.0) continue;
      float inv = 1.0 / det;
      vec3 tv = org - t.v0.xyz;
      float u = dot(tv, pv) * inv;
      if (u < 0.0 || u > 1.0) continue;
      vec3 qv = cross(tv, t.e1.xyz);
      float v = dot(dir, qv) * inv;
      if (v < 0.0 || u + v > 1.0) continue;
      float th = dot(t.e2.xyz, qv) * inv;
      if (th > 0.0 && th < tmax) return true;
    }
  }
  return false;
}

// RayTracer::offset: leave the surface along ng, scaled with the scene and the point.
vec3 offset_point(vec3 p, vec3 ng, vec3 dir) {
  vec3 a = abs(p);
  float e = pc.eps + max(a.x, max(a.y, a.z)) * 1e-5;
  return p + ng * (dot(dir, ng) >= 0.0 ? e : -e);
}

// Fraction of the light that reaches p (on a surface of geometric normal n), from the slot's
// maps: the view that sees p (cube face by major axis), p moved off its surface along n by 1.5
// texels of that view (normal offset: no acne at grazing angles, where a constant depth bias is
// not enough), a one-texel depth bias, and 2x2 bilinear percentage-closer filtering of the
// comparisons.
// (faces: the light's view count, fixed by the variant.)
float map_visibility(sampler2DArray light_maps, uint view_first, uint map_size, uint faces, vec3 p, vec3 n, vec3 wi) {
  ShadowView v = views[view_first];
  vec3 ng = dot(n, wi) >= 0.0 ? n : -n;
  vec3 d = p - v.eye;
  if (faces == 6u) {
    vec3 a = abs(d);
    // The face of the major axis, built as add_cube() (shadow_maps.cpp) builds it: forward
    // that axis, up +Y (+Z for the +-Y faces), right = cross(up, forward); eye, planes and
    // range are the cube's. (Per point arithmetic: no view is selected or loaded per point.)
    uint axis = a.x >= a.y && a.x >= a.z ? 0u : a.y >= a.z ? 1u : 2u;
    float major = axis == 0u ? d.x : axis == 1u ? d.y : d.z;
    float s = major >= 0.0 ? 1.0 : -1.0;
    v.forward = axis == 0u ? vec3(s, 0.0, 0.0) : axis == 1u ? vec3(0.0, s, 0.0) : vec3(0.0, 0.0, s);
    v.up = axis == 1u ? vec3(0.0, 0.0, 1.0) : vec3(0.0, 1.0, 0.0);
    v.right = cross(v.up, v.forward);
    v.layer += 2u * axis + (major >= 0.0 ? 0u : 1u);
  }
  const float size = float(map_size);
  float depth = max(dot(d, v.forward), v.near_plane);
  float texel = 2.0 * (v.half_size > 0.0 ? v.half_size : depth / length(v.right)) / size;
  d += ng * (1.5 * texel);
  depth = dot(d, v.forward);
  if (v.half_size <= 0.0 && depth <= v.near_plane) return 1.0;  // at the light: nothing between
  vec2 uv = v.half_size > 0.0 ? vec2(dot(d, v.right), dot(d, v.up)) / v.half_size
                              : vec2(dot(d, v.right), dot(d, v.up)) / depth;
  if (any(greaterThan(abs(uv), vec2(1.0)))) return 1.0;  // outside a spot's view: outside its cone
  float dist = dot(d, v.forward) - texel;
  vec2 st = (uv * 0.5 + 0.5) * size - 0.5;
  vec2 i0 = floor(st), f = st - i0;
  // The 2x2 texels from i0 in one gather (sampled at their shared corner, so the footprint is
  // exactly i0..i0+1; clamp-to-edge as the texel indices would be clamped): w (i0, j0),
  // z (i0+1, j0), x (i0, j0+1), y (i0+1, j0+1).
  vec4 stored = textureGather(light_maps, vec3((i0 + 1.0) / size, float(v.layer)));
  vec4 lit = vec4(lessThanEqual(stored, vec4(shadow_stored(v, max(dist, v.near_plane)))));
  return mix(mix(lit.w, lit.z, f.x), mix(lit.x, lit.y, f.x), f.y);
}

// A light's shadow technique and, with shadow maps, where its maps are.
struct Visibility {
  uint technique;  // SHADOW_*
  uint view_first, map_size, faces;
  float value;     // SHADOW_SURFACE with SURFACES_READ: the visibility looked up at the point's surface
};

// direct_from_light() for one light sample.
vec3 direct_from_light(GpuLight l, Visibility vis, sampler2DArray light_maps, GpuPoint q, Brdf b, float u0, float u1) {
  vec3 wi, f_li;
  float dist, cos_i;
  bool lit = q.surface == POINT_STANDIN ? standin_light(l, q.p, q.ng, q.ns, b, u0, u1, wi, dist, f_li, cos_i)
                                        : unshadowed_light(l, q.p, q.ng, q.ns, q.wo, b, u0, u1, wi, dist, f_li, cos_i);
  if (!lit) return vec3(0.0);
  float visible = 1.0;
  if (vis.technique == SHADOW_RAYS) {
    float tmax = isinf(dist) ? RL_INFINITY : dist * (1.0 - 1e-4);
    if (occluded(offset_point(q.p, q.ng, wi), wi, tmax)) return vec3(0.0);
  } else if (vis.technique == SHADOW_MAPS || vis.technique == SHADOW_SURFACE) {
    visible = vis.technique == SHADOW_SURFACE && kSurfaces == SURFACES_READ
                  ? vis.value
                  : map_visibility(light_maps, vis.view_first, vis.map_size, vis.faces, q.p, q.ng, wi);
    if (visible <= 0.0) return vec3(0.0);
  }
  return f_li * (cos_i * visible);
}

// direct_from_light() averaged over the light's samples (rect lights: rect_side^2 jittered; in
// a progressive refine, pass `pass` of rect_step^2, rect_pass_stratum).
vec3 shade(GpuLight l, Visibility vis, sampler2DArray light_maps, GpuPoint q, Brdf b, uint step, uint pass) {
  uint side = l.type == LIGHT_RECT ? pc.rect_side : 1u;
  if (l.type != LIGHT_RECT) step = 1u, pass = 0u;
  uint n = (side / step) * (side / step);
  vec3 acc = vec3(0.0);
  for (uint s = 0u; s < n; ++s) {
    vec2 u = light_stratum(q.id, l.index, rect_pass_stratum(s, side, step, pass), side);
    acc += direct_from_light(l, vis, light_maps, q, b, u.x, u.y);
  }
  return acc / float(n);
}

// Fused light J: its type and technique are constants of the variant (the light's own type
// field is replaced by it, so every type test folds), its cache slot and maps uniform; with
// kTotal, its radiance-scaled contribution is added to `sum` (the fused lights come in the
// order of the scales). vis##J: its visibility at the point's surface (SURFACES_READ).
FusedLight fused_light(uint j, uint type) {
  FusedLight f = fused[j];
  f.light.type = type;
  return f;
}
#define SHADE_FUSED(J)                                                                      \
  if (kFused > J) {                                                                         \
    FusedLight f = fused_light(J, kType##J);                                                \
    Visibility vis = Visibility(kShadows##J, f.view_first, f.map_size, kFaces##J, vis##J);  \
    vec3 r = shade(f.light, vis, maps[J], q, b, pc.rect_step, f.rect_pass) * q.weight;      \
    if ((kUncached >> J & 1u) == 0u) radiance[f.slot * pc.count + i] = vec4(r, 0.0);        \
    if (kTotal != 0u) add_light(sum, scales[J].xyz, r);                                     \
  }

// SURFACES_LOOKUP: fused SHADOW_SURFACE light J's visibility at surface s, from its maps, in the
// direction of the light from the centroid (1 for the other lights).
#define SURFACE_VISIBILITY(J)                                                             \
  float vis##J = 1.0;                                                                     \
  if (kSurfaces == SURFACES_LOOKUP && kFused > J && kShadows##J == SHADOW_SURFACE) {      \
    FusedLight f = fused_light(J, kType##J);                                              \
    vec3 wi = f.light.type == LIGHT_DIRECTIONAL ? -f.light.direction                      \
                                                : safe_normalize(f.light.position - s.p); \
    vis##J = map_visibility(maps[J], f.view_first, f.map_size, kFaces##J, s.p, s.ng, wi); \
  }

void main() {
  if (kSurfaces == SURFACES_LOOKUP) {
    // One surface: the visibility of each fused SHADOW_SURFACE light at its centroid.
    uint g = gl_GlobalInvocationID.x;
    if (g >= pc.surfaces) return;
    GpuSurface s = load_surface(g);
    SURFACE_VISIBILITY(0) SURFACE_VISIBILITY(1) SURFACE_VISIBILITY(2) SURFACE_VISIBILITY(3)
    SURFACE_VISIBILITY(4) SURFACE_VISIBILITY(5) SURFACE_VISIBILITY(6) SURFACE_VISIBILITY(7)
    surface_vis[2u * g] = vec4(vis0, vis1, vis2, vis3);
    if (kFused > 4u) surface_vis[2u * g + 1u] = vec4(vis4, vis5, vis6, vis7);
    return;
  }
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  if (kFused == 0u) {
    // The general shader: every light of the buffer, summed (shadow rays or none).
    GpuPoint q = load_point(i);
    Brdf b = Brdf(q.diffuse, q.f0, q.f90, q.spec_d, q.alpha);
    vec3 sum = vec3(0.0);
    for (uint k = 0u; k < pc.lights; ++k) {
      GpuLight l = load_light(k);
      Visibility vis = Visibility(l.shadows != 0u && pc.shadows == SHADOW_RAYS ? SHADOW_RAYS : SHADOW_NONE, 0u, 1u, 1u, 1.0);
      sum += shade(l, vis, maps[0], q, b, 1u, 0u);
    }
    radiance[i] = vec4(sum * q.weight, 0.0);
    return;
  }
  GpuPoint q = load_point(i);
  Brdf b = Brdf(q.diffuse, q.f0, q.f90, q.spec_d, q.alpha);
  vec4 sv0 = vec4(1.0), sv1 = vec4(1.0);
  if (kSurfaces == SURFACES_READ) {
    sv0 = SURFACE_VIS(2u * q.surface);
    if (kFused > 4u) sv1 = SURFACE_VIS(2u * q.surface + 1u);
  }
  float vis0 = sv0.x, vis1 = sv0.y, vis2 = sv0.z, vis3 = sv0.w, vis4 = sv1.x, vis5 = sv1.y, vis6 = sv1.z, vis7 = sv1.w;
  vec3 sum = vec3(0.0);
  SHADE_FUSED(0) SHADE_FUSED(1) SHADE_FUSED(2) SHADE_FUSED(3)
  SHADE_FUSED(4) SHADE_FUSED(5) SHADE_FUSED(6) SHADE_FUSED(7)
  if (kTotal != 0u) total[i] = vec4(sum, 0.0);
}
