#pragma once
// Shadow maps through the raster pipeline (shaders/shadow.vert, depth only): each light slot
// of the relighter's cache owns a layered depth image holding the views of its light (a cube
// per point light or wide spot, one perspective view per narrower spot, one orthographic view
// per directional light), re-rendered only when the light moves. direct.comp reads them
// (map_visibility) in place of shadow rays. Conventions: shaders/common.h (ShadowView).
#include <memory>
#include <vector>

#include "common.h"
#include "core/math.h"
#include "gpu/relighter_gpu.h"
#include "gpu/vulkan.h"

namespace relight::gpu {

// The views of one light and the depth array they need.
struct ShadowPlan {
  uint32_t size = 0;    // texels per side
  uint32_t faces = 0;   // views per light sample point: 6 (cube) or 1 (orthographic)
  std::vector<ShadowView> views;  // layer i = views[i]
  uint32_t layers() const { return static_cast<uint32_t>(views.size()); }
};

// Scene bounds the maps must cover: all geometry (occluders), and the points that are shaded
// (view and gather samples), which a directional light's map is fitted to.
struct SceneBounds {
  Vec3 lo, hi;
  Vec3 shaded_lo, shaded_hi;
};

// A spot light whose cone is at most 60 degrees off its axis gets one perspective view, wider
// ones a cube.
inline constexpr float kSpotSingleViewCos = 0.5f;
// Rect lights keep ray-traced shadows (their stratified samples, as on the CPU path). Measured
// against that, a cube map per stratum centre (16 cubes of 512^2: 96 layers to rasterize)
// differs by more than 5% on 2-3% of the pixels of the bundled scenes (penumbrae quantized to
// 16 points against jittered samples), over the 1% allowed, and costs more than the rays
// wherever the scene has more than a few hundred triangles.
// The views of a point, spot or directional `light` (as uploaded) at `map_size` (in [kMinShadowMapSize,
// kMaxShadowMapSize], relighter_gpu.h; a directional view at most `max_size`). Empty for rect lights (ray traced).
ShadowPlan plan_shadow_views(const GpuLight& light, const SceneBounds& bounds, uint32_t map_size, uint32_t max_size);

// A pixel's view points on one triangle (ShadingPoints' surfaces): their centroid, the
// triangle's geometric normal, and the largest distance of a point from the centroid.
struct SurfaceSpread {
  Vec3 p, ng;
  float radius = 0;
};

// Whether a light's shadow-map lookups may be shared by each surface's points (looked up once,
// at the centroid: SHADOW_SURFACE). True where, of the sampled surfaces of more than one point
// that `light` reaches through `plan`'s views (inside a view, facing it), at least
// kSharedLookupFraction lie within kSharedLookupTexels map texels of their centroid (the texel
// size as map_visibility computes it): a shadow edge through such a surface is then resolved
// to the pixel rather than to the texel, and the lookups are most of the direct pass's cost.
// False where the texels are finer (small frames, lights near the points): there shadow edges
// cross many pixels and sub-sample lookups resolve them. Chosen on the bundled scenes against
// ray-traced shadows (bench/results/frames-cornell-640x480-lavapipe-surface-lookups.txt): on
// the Cornell box at 640x480 with 1024^2 faces the median surface spans ~2.6 texels, and sharing
// moves the pixels whose direct light differs by > 5% from 0.256% to 0.263% (direct relRMSE
// 0.0042 to 0.0066); at the tests' 32x32 to 48x48 frames it spans ~20, and sharing there would
// fail the 1% criterion (2.8-4.8% of pixels).
inline constexpr float kSharedLookupTexels = 4.0f, kSharedLookupFraction = 0.5f;
bool share_surface_lookups(const ShadowPlan& plan, const GpuLight& light, const std::vector<SurfaceSpread>& sample);

// Which side of each triangle's plane every shaded point lies on, within `tol` of the plane:
// +1 the side its normal (v1 - v0) x (v2 - v0) points to, -1 the other, 0 both (or a degenerate
// triangle, or every point on the plane). A triangle with every shaded point on one side
// shadows none of them from a light on that side: the segment from the light to a point never
// crosses the plane. (Conservative: points are bounded by boxes of consecutive ones, so a
// triangle may get 0 where the points themselves are all on one side.)
std::vector<int8_t> occluder_sides(const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices,
                                   const std::vector<Vec3>& shaded, float tol);

// The faces of a cube map around `eye` (bit f: add_cube's face f, +X -X +Y -Y +Z -Z) that the
// triangle (a, b, c) may cover: conservative (a face is left out only where the triangle lies
// wholly outside one of its frustum's planes, with a margin for rounding), so leaving the
// triangle out of the other faces' draws changes no depth.
uint32_t cube_faces(Vec3 eye, Vec3 a, Vec3 b, Vec3 c);
// Whether the triangle (a, b, c) may cover some of a single view (a narrow spot's perspective
// view or a sun's orthographic one, as plan_shadow_views makes them): false only where it lies
// wholly beyond one side of the view or behind its eye, with a margin for rounding.
bool view_may_cover(const ShadowView& v, Vec3 a, Vec3 b, Vec3 c);

// A rectangle of a view's texels, bounds inclusive; empty where x0 > x1 or y0 > y1.
struct TexelRect {
  int x0 = 1, y0 = 1, x1 = 0, y1 = 0;
  static TexelRect whole(uint32_t size) { return {0, 0, int(size) - 1, int(size) - 1}; }
  bool empty() const { return x0 > x1 || y0 > y1; }
  size_t texels() const { return empty() ? 0 : size_t(x1 - x0 + 1) * size_t(y1 - y0 + 1); }
  void add(const TexelRect& r);  // this becomes the bounding rectangle of both
  VkRect2D vk() const { return {{x0, y0}, {uint32_t(x1 - x0 + 1), uint32_t(y1 - y0 + 1)}}; }
};
// The texels of view `v` (size^2 texels) that rasterizing the triangle (a, b, c) may write:
// the bounding rectangle of its part in front of the eye (clipped at half the near plane; the
// rasterizer clips at the near plane) as shadow.vert projects it, widened by a texel on every
// side for rounding; empty where that lies outside the view, the whole view where it does not
// project to finite coordinates.
TexelRect triangle_texels(const ShadowView& v, uint32_t size, Vec3 a, Vec3 b, Vec3 c);

class ShadowRaster {
 public:
  // The scene's triangles (corners uploaded once, device-local) and the points whose shadows the
  // maps are for (view and gather samples): a triangle that can shadow none of them from a
  // light (occluder_sides) is not drawn into that light's maps; `tol`: the scene's ray offset.
  ShadowRaster(const Context& ctx, const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices,
               const std::vector<Vec3>& shaded, float tol);
  ~ShadowRaster();
  ShadowRaster(const ShadowRaster&) = delete;
  ShadowRaster& operator=(const ShadowRaster&) = delete;
  // Every ShadowView of every slot (RELIGHT_CACHE_SLOTS x RELIGHT_MAX_VIEWS_PER_SLOT), host-visible.
  Buffer& views() { return *views_; }
  // Renders all layers of `target` through views [view_first, view_first + target.layers()) (as
  // uploaded: `views`, the light's plan), the triangles that can shadow a shaded point from
  // `light` (as uploaded), each only into the layers it may cover, leaving it ready for
  // compute-shader reads. Every texel of every layer then holds the far plane but where the
  // triangles are, and only what that needs is rendered: `footprint` holds, per layer, where the
  // last rendering of `target` drew (empty: a new image, nothing known), and becomes where this
  // one draws (the rectangle its triangles may write: the scissor); a layer is cleared over the
  // bounding rectangle of both (a light that moves a little clears little more than its
  // triangles' texels), the rest of it kept (clearing every texel of the Cornell box's 24 cube
  // faces cost lavapipe 7-10 ms a frame). `rendered` (if not null) gets the texels cleared.
  // Returns the triangles that can shadow a shaded point from the light.
  size_t record(VkCommandBuffer cmd, const DepthLayers& target, uint32_t view_first, const GpuLight& light,
                const std::vector<ShadowView>& views, std::vector<TexelRect>& footprint,
                size_t* rendered = nullptr) const;

 private:
  const Context& ctx_;
  std::unique_ptr<Buffer> corners_, views_;
  // The corners as uploaded, for cube_faces() and view_may_cover(); per cache slot, the corner
  // indices of the triangles each of its layers draws (host-visible, grown on demand: a frame's
  // draws are recorded and waited for before the next frame's).
  std::vector<Vec3> corners_host_;
  mutable std::unique_ptr<Buffer> face_indices_[RELIGHT_CACHE_SLOTS];
  // Triangles [0, always_) may shadow a shaded point from anywhere; each one after them has
  // every shaded point on one side (side_ +-1, plane n.x = d): it is drawn only for a light
  // strictly on the other side. Sorted by plane, so the triangles of one wall are one run.
  uint32_t always_ = 0;
  struct OneSided {
    Vec3 n;
    float d;
    int side;
  };
  std::vector<OneSided> one_sided_;
  float tol_ = 0;
  VkShaderModule vert_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

}  // namespace relight::gpu
