// Shared by C++ (src/gpu) and GLSL (shaders/*.comp): bindings, workgroup sizes and push
// constants, written once. Every struct is std430/scalar-compatible with explicit padding;
// the C++ side static_asserts their sizes.
#ifndef RELIGHT_SHADERS_COMMON_H
#define RELIGHT_SHADERS_COMMON_H

#include "scene/light_types.h"  // LIGHT_* (with src/ on the include path, as for every shader)
#include "transfer/f_tile_layout.h"  // RELIGHT_F_TILE, RELIGHT_F_TILE_W (rows_tiles.comp, below)

#ifdef __cplusplus
#include <cstdint>
namespace relight::gpu {
using uint = uint32_t;
#endif

// Workgroup sizes (local_size_x) of every compute pass.
#define RELIGHT_WG 64
// rows.comp gives each target one subgroup; devices with larger subgroups than a workgroup
// are not used.
#define RELIGHT_MAX_SUBGROUP 64

// Haar pass (haar_forward.comp): one level of the tree, bottom-up.
// bindings: 0 nodes (HaarNode[]), 1 level node ids (uint[]), 2 input D (vec4 per sample),
//           3 scaling scratch (vec4 per node), 4 output coefficients (vec4 per coefficient)
#define HAAR_BIND_NODES 0
#define HAAR_BIND_LEVEL 1
#define HAAR_BIND_INPUT 2
#define HAAR_BIND_SCRATCH 3
#define HAAR_BIND_OUTPUT 4
struct HaarNode {
  int left;    // -1 for a leaf
  int right;
  uint leaf;   // sample index (leaves)
  uint coef;   // coefficient index (internal nodes)
  float a;     // sqrt(n_L / n)
  float b;     // sqrt(n_R / n)
  uint pad0;
  uint pad1;
};
struct HaarPush {
  uint first;  // first entry of this level in the level list
  uint count;  // nodes in this level
  uint leaves; // 1: this dispatch initializes leaves from the input
  uint pad;
};

// Row multiply (rows.comp): rows of packed words (see src/transfer/transfer.h).
// bindings: 0 row headers (RowHeader[]), 1 words (uint[]), 2 Haar coefficients of the input
//           (vec4 per coefficient), 3 output (vec4 per target), 4 addend (vec4 per target)
#define ROWS_BIND_HEADERS 0
#define ROWS_BIND_WORDS 1
#define ROWS_BIND_COEFS 2
#define ROWS_BIND_OUTPUT 3
#define ROWS_BIND_ADDEND 4
struct RowHeader {
  uint word_begin;
  uint word_end;
  uint channels;  // 1 or 3
  uint target;
  float mr, mg, mb;  // multiplier
  uint pad;
};
// One invocation per target; a target's rows are [row_begin[t], row_begin[t+1]).
#define ROWS_BIND_TARGET_ROWS 5
struct RowsPush {
  uint targets;
  uint clamp_negative;  // 1: clamp the sum at 0 (indirect radiance); 0: add to the addend (M)
  uint pad0;
  uint pad1;
};

// rows_tiles.comp: the F multiply on CPU devices in tiles of up to RELIGHT_F_TILE rows ("slots")
// of the pixels of one block RELIGHT_F_TILE_W wide (src/transfer/f_tiles.h, make_f_tiles). A
// tile's entries are the union of its slots' indices (padded to a multiple of 8), each with one
// value per slot: a Haar coefficient is fetched once per tile instead of once per row using it.
#define TILE_BIND_HEADERS 0   // RGBA32UI a tile: the block's first pixel, first entry, entries, and
                              // slot j's pixel n (x + n % W, y + n / W) in bits 4j..4j+3, 15: none
#define TILE_BIND_INDICES 1   // RGBA32UI: eight 16-bit indices a texel
#define TILE_BIND_VALUES 2    // RGBA32UI: the slots' halves, slot j in half j; per entry one texel
                              // in scalar tiles, three (R, G, B) in RGB tiles
#define TILE_BIND_MULT 3      // RGBA32F a (tile, slot): the slot's row multiplier
#define TILE_BIND_COEFS 4     // RGBA32F: the Haar coefficients of D'
#define TILE_BIND_OUTPUT 5    // vec4 a pixel: indirect radiance, clamped at 0
#define TILE_SPEC_RGB 0       // specialization: 0 scalar tiles, 1 RGB tiles
#define TILE_SPEC_SNORM8 1    // specialization: 1 values as snorm8 (RG32UI: slot j in byte j), 0 halves
// probes.comp (transfer/probes.h: the truncation probes' ratios per cell; the composite scales
// every pixel's indirect light by them).
#define PROBES_BIND_VALUES 0    // vec4 a probe's chunk: its rows' value (rows.comp, not clamped)
#define PROBES_BIND_PIXELS 1    // uint a probe: its pixel
#define PROBES_BIND_CELLS 2     // uint a cell + 1: its first probe
#define PROBES_BIND_RATIOS 3    // vec4 a cell: the ratio
#define PROBES_BIND_INDIRECT 4  // vec4 a pixel: the F multiply's output
#define PROBES_BIND_CHUNKS 5    // uint a probe + 1: its first chunk
#define RELIGHT_PROBE_CELLS 8   // kProbeCells
#define RELIGHT_PROBE_RATIO_MIN 0.25  // kProbeRatioMin, kProbeRatioMax
#define RELIGHT_PROBE_RATIO_MAX 4.0

struct TilesPush {
  uint tiles;
  uint width;  // the image's, in pixels
  uint grid;   // a block's pixels are `grid` apart (a coarse-grid level's corners), else 1
  uint pad1;
};

// A 3-vector member followed by a 4-byte scalar: std430 puts both in one 16-byte slot.
#ifdef __cplusplus
#define RL_VEC3(name) float name[3]
#else
#define RL_VEC3(name) vec3 name
#endif

// Lights (direct.comp; what scene/shading_common.h's ShadedLight stands for). type: LIGHT_*.
struct GpuLight {
  RL_VEC3(position);
  uint type;
  RL_VEC3(direction);
  uint shadows;    // 1: cast shadows
  RL_VEC3(scaled); // color * intensity * 2^exposure
  float cos_outer; // spot: cos(cone_angle)
  RL_VEC3(rect_u);
  float cos_inner; // spot: cos(cone_angle * (1 - softness))
  RL_VEC3(rect_v);
  uint index;      // index in the scene's light list (for light_jitter)
};

// Points to shade (direct.comp): the view samples that are not background (6 vec4) or gather
// samples (same layout: ns = n, wo = n, the surface's BRDF, surface = POINT_STANDIN: shaded as
// their Lambertian stand-ins, standin_light of scene/shading_common.h).
struct GpuPoint {
  RL_VEC3(p);
  float f90;
  RL_VEC3(ng);
  float spec_d;
  RL_VEC3(ns);
  float alpha;
  RL_VEC3(wo);
  float weight;     // the sub-samples a view point stands for (ShadingPoints), 1 for gather points
  RL_VEC3(diffuse);
  uint id;          // light_jitter point id
  RL_VEC3(f0);
  uint surface;     // view points: its surface (ShadingPoints::surface_first), for DIRECT_SPEC_SURFACES
};
#define POINT_STANDIN 0xffffffffu  // GpuPoint::surface of a gather point

// direct.comp bindings and push constants.
#define DIRECT_BIND_POINTS 0
#define DIRECT_BIND_LIGHTS 1  // the general shader's lights (GpuLight[])
#define DIRECT_BIND_NODES 2
#define DIRECT_BIND_TRIS 3
#define DIRECT_BIND_OUTPUT 4
#define DIRECT_BIND_VIEWS 5  // uniform block of ShadowView[RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT]
#define DIRECT_BIND_FUSED 6  // uniform block of FusedLight[RELIGHT_CACHE_SLOTS]: the lights a fused pass shades
#define DIRECT_BIND_TOTAL 7  // fused pass with DIRECT_SPEC_TOTAL: the scaled sum of its lights (vec4[])
#define DIRECT_BIND_SCALES 8 // uniform block of vec4[RELIGHT_CACHE_SLOTS]: fused light j's radiance (as sum.comp's)
#define DIRECT_BIND_SURFACES 9     // DIRECT_SPEC_SURFACES: the view points' surfaces (GpuSurface[])
#define DIRECT_BIND_SURFACE_VIS 10 // ... their visibility from each fused light (2 vec4 a surface: lights 0-3, 4-7)
#define DIRECT_BIND_SURFACE_VIS_READ 11  // the same buffer, as SURFACES_READ reads it (texel variant: RGBA32F texels)
#define DIRECT_BIND_ALBEDO 12  // uniform block of vec4[RL_ALBEDO_FLOATS / 4]: the directional-albedo table
#define DIRECT_BIND_MAPS 13  // sampler2DArray[RELIGHT_CACHE_SLOTS]: element j, fused light j's depth maps
// How direct.comp decides visibility.
#define SHADOW_NONE 0u  // unshadowed
#define SHADOW_RAYS 1u  // shadow rays through the flat BVH (any device; the fallback)
#define SHADOW_MAPS 2u  // the light's depth maps, rendered by the raster pipeline
#define SHADOW_SURFACE 3u  // its maps, looked up once per surface of view points (DIRECT_SPEC_SURFACES;
                           // share_surface_lookups in src/gpu/shadow_maps.h decides), else as SHADOW_MAPS
// DIRECT_SPEC_SURFACES: how the fused SHADOW_SURFACE lights' visibility is found.
#define SURFACES_NONE 0u    // every point looks it up itself (gather points; no such light)
#define SURFACES_LOOKUP 1u  // one invocation per surface: looked up at its centroid, into DIRECT_BIND_SURFACE_VIS
#define SURFACES_READ 2u    // view points: read from DIRECT_BIND_SURFACE_VIS by the point's surface
// Specialization constants of direct.comp (constant_id), set per dispatch by relighter_gpu.cpp.
// A fused pass shades DIRECT_SPEC_FUSED lights (1..RELIGHT_CACHE_SLOTS: the cached lights that
// changed) in one dispatch, each light fixed in the variant (its type, shadow technique and view
// count), so a point is loaded once for all of them and the code a light cannot reach is
// compiled out. DIRECT_SPEC_FUSED = 0 (the default) is the general shader: lights from the
// light buffer, every choice read at run time (more enabled lights than cache slots).
#define DIRECT_SPEC_SPECULAR 0     // 0: no point shaded has a specular lobe; otherwise 1
#define DIRECT_SPEC_FUSED 1        // lights in the fused pass, or 0: the general shader
#define DIRECT_SPEC_FUSED_LIGHT 2  // fused light j: constant_id 2 + 3j its LIGHT_*, 3 + 3j its
                                   // SHADOW_*, 4 + 3j its shadow views (1 or 6)
// 1: the fused lights are all of the frame's lights, and the pass also writes their sum, each
// scaled by its light's radiance (DIRECT_BIND_TOTAL, in the order of DIRECT_BIND_SCALES), which
// the sum pass would otherwise read back from the cache: the same sum to the bit (light_sum.glsl).
#define DIRECT_SPEC_TOTAL (DIRECT_SPEC_FUSED_LIGHT + 3 * RELIGHT_CACHE_SLOTS)
// SURFACES_*: the maps of the fused SHADOW_SURFACE lights are looked up once per surface (a
// pixel's sample-rate view points on one triangle, ShadingPoints), at its centroid, by a
// SURFACES_LOOKUP dispatch over the surfaces; the shading dispatch (SURFACES_READ) shades each
// point with its surface's visibility. The lookups are most of the pass's cost. Each point
// keeps its own position, normals, BRDF and light direction; SHADOW_MAPS lights and rays (rect
// lights, the fallback) stay per point.
#define DIRECT_SPEC_SURFACES (DIRECT_SPEC_TOTAL + 1)
// With DIRECT_SPEC_TOTAL, bit j set: fused light j's contribution is not written to its cache
// slot (a light that changed in this frame and the one before it, most likely to change again:
// only the total uses it, and a frame that finds it unchanged shades it again).
#define DIRECT_SPEC_UNCACHED (DIRECT_SPEC_SURFACES + 1)
#define DIRECT_SPEC_COUNT (DIRECT_SPEC_UNCACHED + 1)
// A pixel's view points on one triangle (ShadingPoints::surface_first), for DIRECT_SPEC_SURFACES.
struct GpuSurface {
  RL_VEC3(p);   // the centroid of its points' positions
  uint pad0;
  RL_VEC3(ng);  // the triangle's geometric normal, as its points hold it
  uint pad1;
};
struct DirectPush {
  uint count;      // points
  uint lights;     // general shader: lights [0, lights) of the light buffer
  uint rect_side;  // rect lights: rect_side^2 jittered samples
  uint shadows;    // general shader: SHADOW_NONE or SHADOW_RAYS for the lights that cast shadows
  float eps;       // RayTracer's scene-scale offset
  uint surfaces;   // SURFACES_LOOKUP: the surfaces dispatched
  uint nodes;      // the shadow BVH's (src/gpu/bvh.h)
  uint rect_step;  // fused rect lights: passes of a progressive refine, rect_step^2 (1: none)
};
struct FusedLight {
  GpuLight light;   // at unit radiance (scaled = 1); its type also fixed by the variant
  uint slot;        // its cache slot: the output of point i goes to slot * count + i
  uint view_first;  // shadow maps: its first ShadowView
  uint map_size;    // shadow maps: texels per side
  uint rect_pass;   // rect lights in a progressive refine: the pass shaded (> 0: alone, slot 0 of the frame's direct buffers)
};

// Shadow maps (shadow.vert renders them; direct.comp reads them). A point light (or a spot
// wider than 60 degrees) has a cube of six 90-degree views, faces in the order +X -X +Y -Y
// +Z -Z; a narrower spot one perspective view down its axis; a directional light one
// orthographic view fitted to the shaded points. Rect lights are ray traced. Each view is one
// layer of its slot's depth array, storing the occluders' depth along forward as
// shadow_common.glsl encodes it (reversed).
#define RELIGHT_CACHE_SLOTS 8
#define RELIGHT_MAX_VIEWS_PER_SLOT 6  // a cube
#define SHADOW_BIND_CORNERS 0  // vertex attribute location (and binding 0): vec4 per triangle corner
// SHADOW_BIND_VIEWS: the uniform block of ShadowView[RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT]
#define SHADOW_BIND_VIEWS 1
struct ShadowView {
  RL_VEC3(eye);
  uint layer;        // layer of the slot's depth array
  RL_VEC3(forward);
  float near_plane;
  RL_VEC3(right);    // perspective: divided by tan(half the field of view) (1 for cube faces)
  float far_plane;   // perspective: beyond every scene point; orthographic: depth of the far side
  RL_VEC3(up);       // (as right)
  float half_size;   // orthographic: half the side of the view; 0: perspective
};
struct ShadowPush {
  uint view_first;
  uint pad0, pad1, pad2;
};

// sum.comp: out[i] = sum over j < lights of scales[j].rgb * cache[uint(scales[j].w) * count + i]
// (a frame where some lights were cached; where every light changed, the fused direct pass
// writes the same sum itself).
// The cache holds each light's contribution at unit radiance (scaled = 1) in its slot, kept
// between frames: a light whose position, aim, cone or shadows did not change is neither
// re-shadowed nor re-shaded, and changing only its intensity, exposure or colour is free.
#define SUM_BIND_CACHE 0
#define SUM_BIND_OUTPUT 1
#define SUM_BIND_SCALES 2  // uniform block: vec4 scales[RELIGHT_CACHE_SLOTS]
#define SUM_SPEC_LIGHTS 0  // specialization constant: the lights summed (every dispatch sets it)
struct SumPush {
  uint count;
  uint pad0, pad1, pad2;
};

// refine.comp: a progressive refine's pass (shaded into the frame's direct-light buffer)
// blended into its light's slot.
#define REFINE_BIND_CACHE 0
#define REFINE_BIND_PASS 1
struct RefinePush {
  uint count;  // points
  uint slot;   // the light's slot: the mean of passes 0 to pass - 1, then of 0 to pass
  uint pass;   // > 0
  uint pad;
};

// composite.comp: per pixel, the mean of its S sub-samples' direct light and its indirect light
// (two vec4 at COMP_BIND_OUTPUT; the read-back sums them into beauty).
#define COMP_BIND_DIRECT 0
#define COMP_BIND_INDIRECT 1
#define COMP_BIND_OUTPUT 2
#define COMP_BIND_FIRST 3  // uint per pixel + 1: the pixel's first shaded view sample
#define COMP_BIND_UPSAMPLE 4  // a coarse-grid level's UpsampleEntry per pixel (two uvec4), else a placeholder
#define COMP_BIND_RATIOS 5    // the truncation probes' ratios, vec4 a cell (probes.comp), else a placeholder
struct CompositePush {
  uint pixels;
  uint spp;
  float exposure_scale;  // 2^exposure applied to every output
  uint upsample;         // 1: indirect from a coarse grid's corners (COMP_BIND_UPSAMPLE), 0: per pixel
  uint width, height;    // the film's
  uint probes;           // 1: indirect times the truncation probes' ratios (COMP_BIND_RATIOS), 0: as it is
  uint pad;
};

// stream.comp (the bench's shader streaming-read probe): 16-byte texels in, one word out per
// invocation.
#define STREAM_BIND_INPUT 0
#define STREAM_BIND_OUTPUT 1
struct StreamPush {
  uint per_lane;  // texels each invocation reads
  uint pad0, pad1, pad2;
};

#ifdef __cplusplus
}  // namespace relight::gpu
#endif
#endif
