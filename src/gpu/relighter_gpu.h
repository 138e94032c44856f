#pragma once
// A whole relit frame on the GPU, recorded into one command buffer:
//   direct(view samples) -> direct(gather samples) = D -> transfer stage (Haar, M, Haar, F)
//   -> composite (exposure) -> read-back.
// Uploaded once: view and gather samples, the scene's triangles (BVH for shadow rays, corners
// for shadow maps), F and M. Per frame only the light parameters (and shadow views) go up.
// Shadows: raster shadow maps per changed light (src/gpu/shadow_maps.h), else shadow rays. Disabled lights are not uploaded (they cost nothing); a light whose
// parameters did not change since the last frame is not re-shadowed (its contribution is
// cached); a frame whose lights and settings equal the last one's (an exposure edit) runs only
// the composite (those decisions, in plain C++: gpu/light_cache.h); background samples are
// skipped; background pixels have no F rows. render_into records the frame pass by pass
// (relighter_gpu.cpp: direct light, with the shadow pass; the multiplies; the composite; the
// read-back).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/image.h"
#include "gpu/transfer_gpu.h"
#include "gpu/vulkan.h"
#include "scene/scene.h"
#include "scene/shading.h"

namespace relight::gpu {

// Lights whose per-light contributions are kept between frames (with up to this many enabled
// lights, the ones that changed are shaded together in one fused pass, by a shader variant
// specialized for their types and shadow techniques; with more, every light is shaded every
// frame by the general shader).
inline constexpr uint32_t kLightCacheSlots = 8;

// Shadow-map resolution: `map_size` texels per side of a point or spot light's views (GpuFrameOptions::
// map_size, `render --shadow-map-size`), kDirectionalMapScale times that for a directional
// light's one view across the shaded points (clamped to the device's framebuffer limit;
// src/gpu/shadow_maps.h).
// The default was chosen on the bundled scenes against ray-traced shadows (gpu_test) at the
// tests' small frames, where shadow edges cross a large share of the pixels: the glossy
// spheres' sun needs 4096 (at 2048, 1.7% of pixels of a 48x30 frame differ by > 5% at the
// shadow edges on the floor; at 4096, under 1%). At 640x480, 512 meets the same criterion on
// both scenes (0.3-0.7% of pixels, bench/README.md): a setting for interactive previews.
inline constexpr uint32_t kDirectionalMapScale = 4;
enum class ShadowTechnique { Auto, Maps, Rays };
// "auto", "maps", "rays"; throws Error naming the value otherwise.
ShadowTechnique parse_shadow_technique(const std::string& name);

struct GpuFrameOptions {
  int rect_samples = 16;   // shadow samples per rect light per point (as the CPU path)
  // A progressive refine (RelightOptions::rect_pass_samples, the same on both paths): cached
  // rect lights shade this many strata a frame until they hold all (refining()); 0: all at once.
  int rect_pass_samples = 0;
  bool shadows = true;     // false: no light casts shadows
  // How shadows are made: Maps, raster shadow maps for point, spot and directional lights
  // (where the device has the raster pipeline, Context::raster; rect lights always use rays,
  // see shadow_maps.h); Rays, shadow rays through the BVH; Auto: maps on hardware GPUs; on CPU
  // devices, per light, maps only where rendering them is estimated to cost less than the
  // rays they replace (maps_pay_off_on_cpu: the Cornell box at 640x480 yes, the ~100k-triangle
  // glossy spheres at 160x100 no). On lavapipe, timestamps go wrong after raster work.
  ShadowTechnique technique = ShadowTechnique::Auto;
  // Shadow-map resolution: texels per side of a point or spot light's views (a directional
  // light's view: kDirectionalMapScale times that), in [kMinShadowMapSize, kMaxShadowMapSize]
  // (scene/shading.h).
  uint32_t map_size = kDefaultShadowMapSize;
  bool multibounce = true; // apply M
  float exposure = 0;      // stops, applied to beauty, direct and indirect
  // Shadow maps at the sample rate: a light whose texels are coarse against a pixel's
  // sub-samples on one triangle (within 4 texels: share_surface_lookups, shadow_maps.h) has its
  // maps looked up once per such surface, at their centroid, the visibility shared by them
  // (SHADOW_SURFACE, shaders/common.h);
  // false: at every sub-sample (at 4 samples a pixel ~4x the lookups, which are most of the
  // direct pass's cost). `render`/`bench --map-lookups surface|sample`.
  bool surface_lookups = true;
};

// ShadowTechnique::Auto on a CPU device: whether a light's maps (`layers` of size^2 texels) cost less to render
// than the shadow rays they replace at `points` shaded points. Llvmpipe rasterizes slowly but
// traces slower still once there are many points; the constants are its costs measured on the
// 2-core development VM (bench, 4 lights; Cornell box, 30 triangles, at 640x480; glossy
// spheres, ~100k, at 160x100): a depth layer ~3.5 ns per texel plus ~0.26 us per triangle, a
// shadow ray ~0.17 us more than a map lookup in a small scene, growing with the square of the
// BVH's depth (~2.5 us through the spheres' 100k triangles).
bool maps_pay_off_on_cpu(uint32_t layers, uint32_t size, size_t triangles, size_t points);

class GpuRelighter {
 public:
  // The most lights a frame may have that cost anything (lit_lights): the light buffer's size.
  static constexpr uint32_t kMaxLights = 1024;
  // The lights a frame uploads: enabled, with non-zero radiance (the others cost nothing).
  static bool lit(const Light& light);
  static uint32_t lit_lights(const std::vector<Light>& lights);
  // `rate`: where direct light is shaded (scene/shading.h), fixed for the relighter's life.
  // `f_values`: how the F tiles store their values (transfer_gpu.h; CPU devices).
  GpuRelighter(const Context& ctx, const Scene& scene, const Transfer& transfer,
               ShadingRate rate = ShadingRate::Sample, FValues f_values = FValues::Half);
  ~GpuRelighter();
  // Channels: render_channels(). `timings`: (stage, ms) from GPU timestamps.
  Image render(const std::vector<Light>& lights, const GpuFrameOptions& options,
               std::vector<std::pair<std::string, double>>* timings = nullptr);
  // The same frame into `frame`, whose storage is reused when it already has this relighter's
  // size and channels (a frame loop then allocates nothing); every channel is rewritten, unless
  // `static_aovs` is false: then `frame` holds this relighter's static AOVs (coverage, albedo, N,
  // Z: the same every frame) from an earlier render_into, and only beauty, direct and indirect
  // are written (a frame loop over its own frame writes 9 floats a pixel instead of copying 17).
  // A frame of another size or channel set is filled whole either way.
  void render_into(Image& frame, const std::vector<Light>& lights, const GpuFrameOptions& options,
                   std::vector<std::pair<std::string, double>>* timings = nullptr, bool static_aovs = true);
  // The frame's passes alone, its result left on the device (composite()): for a viewer that
  // displays it there. read_back_into then gives the host frame of the last one.
  void render_on_device(const std::vector<Light>& lights, const GpuFrameOptions& options,
                        std::vector<std::pair<std::string, double>>* timings = nullptr);
  void read_back_into(Image& frame, bool static_aovs = true) const;
  // The last frame's composite: per pixel two vec4 (direct RGB, 0; indirect RGB, 0) with the
  // exposure applied, pixels in row order; beauty is their sum. Host-visible.
  const Buffer& composite() const;
  size_t pixels() const;
  size_t uploaded_bytes() const;
  const GpuTransfer& transfer() const;
  // Lights whose direct light the last frame recomputed (the others were unchanged: cached).
  uint32_t lights_recomputed() const;
  // Of those, the lights whose shadows came from shadow maps (the others: rays or none).
  uint32_t lights_mapped() const;
  // Triangles drawn into those lights' maps, summed over them: a triangle with every shaded
  // point on its light's side of its plane (a wall, a floor) shadows none of them and is left
  // out (ShadowRaster).
  size_t shadow_triangles() const;
  // The share of those maps' texels rendered (cleared, then drawn), over their layers: only
  // where their triangles may write and where the last rendering wrote (ShadowRaster::record).
  double shadow_texels_rendered() const;
  // Whether the last frame ran only the composite: its lights and settings (all but the
  // exposure) were the previous frame's, so its direct and indirect light were still current.
  bool composited_only() const;
  // The last frame left rect lights of a progressive refine with passes to shade: the same
  // frame again shades the next (GpuFrameOptions::rect_pass_samples).
  bool refining() const;
  ShadingRate shading_rate() const;
  // The view points whose direct light a frame shades (shading_points() for the rate).
  size_t view_points() const;
  // The surfaces (a pixel's view points on one triangle) where the last frame looked up its
  // shadow maps once for all their points (GpuFrameOptions::surface_lookups); 0 where every
  // point looked up its own (no maps, the pixel rate, or surface_lookups off).
  size_t lookup_surfaces() const;
  // Whether the direct-light pass reads its arrays through texel buffers (Context::texel_loads).
  bool texel_loads() const;
  // Specialized variants of the direct-light shader compiled so far (one per combination of
  // changed lights' types, shadow techniques and view counts seen, for view and gather points).
  size_t direct_variants() const;
  // Compiles, without running anything, up to `budget` of the direct-light variants a frame of
  // `lights` needs when one of them changes alone (an artist drags one light, the others stay
  // cached): per lit light, each way its shadows may be made with `options` (maps, maps looked
  // up once a surface, rays). On lavapipe a variant costs 100-200 ms to compile, so the first
  // frame after a drag would wait for one; a viewer calls this while idle. Returns how many of
  // those variants are still to compile.
  size_t warm_variants(const std::vector<Light>& lights, const GpuFrameOptions& options, size_t budget);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace relight::gpu
