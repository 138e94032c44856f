#include "gpu/relighter_gpu.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "common.h"
#include "composite.spv.h"
#include "direct.spv.h"
#include "direct_texel.spv.h"
#include "composite_texel.spv.h"
#include "sum_texel.spv.h"
#include "sum.spv.h"
#include "refine.spv.h"
#include "gpu/bvh.h"
#include "gpu/light_cache.h"
#include "gpu/shadow_maps.h"
#include "scene/albedo.h"
#include "scene/shading.h"
#include "transfer/coarse_grid.h"

namespace relight::gpu {

static_assert(sizeof(GpuLight) == 80);
static_assert(sizeof(GpuPoint) == 96);
static_assert(sizeof(DirectPush) == 32);
static_assert(sizeof(GpuSurface) == 32);
static_assert(sizeof(FusedLight) == 96);  // std140 array stride: a multiple of 16
static_assert(sizeof(SumPush) == 16);
static_assert(sizeof(CompositePush) == 32);

namespace {
constexpr uint32_t kMaxLights = GpuRelighter::kMaxLights;
// Lights whose contributions are cached between frames (light_cache.h); with more enabled
// lights every light is recomputed every frame.
static_assert(kCacheSlots == kLightCacheSlots);
uint32_t groups(size_t n) { return static_cast<uint32_t>((n + RELIGHT_WG - 1) / RELIGHT_WG); }
void put3(float* dst, const Vec3& v) { dst[0] = v.x, dst[1] = v.y, dst[2] = v.z; }
}  // namespace

bool maps_pay_off_on_cpu(uint32_t layers, uint32_t size, size_t triangles, size_t points) {
  const double texels = static_cast<double>(size) * size;
  const double raster_s = layers * (3.5e-9 * texels + 0.26e-6 * static_cast<double>(triangles));
  const double depth = std::max(1.0, std::log2(std::max<double>(static_cast<double>(triangles), 2)) / 5);
  const double rays_s = static_cast<double>(points) * 0.17e-6 * depth * depth;
  return raster_s < rays_s;
}

struct GpuRelighter::Impl {
  const Context& ctx;
  const Transfer& t;
  float eps;
  size_t views, gathers, pixels;  // views: the shaded view points (shading_points())
  bool refine_frame = false;      // the last frame was the same again, shading a refine's next pass
  bool refining = false;          // the last frame left rect lights with passes to shade (Plan::refining)
  bool composite_valid = false;   // `out` holds the composite of the cache's last frame ...
  float composite_exposure = 0;   // ... at this exposure
  uint32_t bvh_nodes = 0;        // the shadow BVH's node count (DirectPush::nodes)
  ShadingRate rate;
  GpuTransfer transfer;
  bool texels = false;  // direct reads through texel buffers (set by make_direct)
  ComputePipeline direct, composite, sum, refine;
  std::unique_ptr<Buffer> view_points, gather_points, lights, nodes, tris, view_direct, out;
  std::unique_ptr<Buffer> pixel_first;  // per pixel, its first shaded view point (pixels + 1), then its first chain end (pixels + 1)
  std::unique_ptr<Buffer> upsample;     // a coarse-grid level's UpsampleEntry per pixel (placeholder: none)
  std::unique_ptr<Buffer> no_ratios;    // the placeholder of the truncation probes' ratios
  // The view points' surfaces (GpuSurface[], DIRECT_SPEC_SURFACES) and their visibility where
  // some has more than one point (the sample rate), else placeholders and surface_count = 0.
  std::unique_ptr<Buffer> surfaces, surface_vis, no_surface_vis;
  size_t surface_count = 0, lookup_surfaces = 0;  // lookup_surfaces: the last frame's
  std::vector<SurfaceSpread> surface_sample;      // for share_surface_lookups
  std::unique_ptr<Buffer> view_cache, gather_cache;
  std::unique_ptr<Buffer> fused;  // FusedLight[kCacheSlots]: the lights of this frame's fused pass
  std::unique_ptr<Buffer> albedo;  // the directional-albedo table (scene/albedo.h) for the stand-ins
  VkDescriptorSet view_set = VK_NULL_HANDLE, gather_set = VK_NULL_HANDLE, comp_set = VK_NULL_HANDLE;
  // The fused pass's sets (output: the caches); map element j is fused light j's maps.
  VkDescriptorSet view_cache_set = VK_NULL_HANDLE, gather_cache_set = VK_NULL_HANDLE;
  VkDescriptorSet view_lookup_set = VK_NULL_HANDLE;  // the surfaces' lookups (SURFACES_LOOKUP)
  VkDescriptorSet view_sum_set = VK_NULL_HANDLE, gather_sum_set = VK_NULL_HANDLE;
  VkDescriptorSet view_refine_set = VK_NULL_HANDLE, gather_refine_set = VK_NULL_HANDLE;
  // Which slot holds each light, what changed since the last frame, whether only the composite
  // runs (light_cache.h); per slot, its contribution in view_cache and gather_cache, and:
  LightCache cache;
  struct SlotShadows {
    std::unique_ptr<DepthLayers> maps;  // its shadow maps (SHADOW_MAPS)
    std::vector<TexelRect> drawn;       // per layer of its maps, where the last rendering drew (ShadowRaster::record)
    // How it was shaded: SHADOW_* (rays where its maps would not fit), and its views (1 or 6).
    uint32_t visibility = 0, faces = 1;
  };
  SlotShadows slot_shadows[kCacheSlots];
  std::unique_ptr<Buffer> scales;
  uint32_t relit = 0, mapped = 0;
  size_t shadow_triangles = 0;  // drawn into the last frame's maps, over its mapped lights
  double shadow_texels = 0, shadow_texels_total = 0;  // rendered, and of those maps' layers
  // Shadow maps: the raster pipeline (absent where the device has none), a 1x1 placeholder
  // bound in every unused slot, and the scene bounds the views cover.
  std::unique_ptr<ShadowRaster> raster;
  std::unique_ptr<Buffer> no_views;
  std::unique_ptr<DepthLayers> placeholder;
  std::unique_ptr<Sampler> sampler;
  SceneBounds bounds;
  // Layers of a depth array (each rendered on its own); texels per side of one map (a
  // directional view's largest size).
  uint32_t max_layers = 0, max_map = 0;
  size_t triangles = 0;
  // Whether any view point has a specular lobe: DIRECT_SPEC_SPECULAR of their passes (gather
  // points are Lambertian: 0).
  uint32_t view_specular = 1;
  Image aovs;  // the static first-hit AOVs (A, albedo, N, Z)
  size_t uploaded = 0;

  Impl(const Context& c, const Scene& scene, const Transfer& tr, FValues f_values)
      : ctx(c),
        t(tr),
        eps(scene.ray_epsilon()),
        views(0),
        gathers(tr.gather.samples.size()),
        pixels(static_cast<size_t>(tr.view.width) * tr.view.height),
        transfer(c, tr, true, f_values),
        direct(make_direct(c, scene, tr, texels)),
        composite(plain_or_texel(c, texels, kCompositeSpv, sizeof(kCompositeSpv), kCompositeTexelSpv,
                                 sizeof(kCompositeTexelSpv), 6,
                                 {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_UNDEFINED,
                                  VK_FORMAT_R32_UINT, VK_FORMAT_R32G32B32A32_UINT, VK_FORMAT_R32G32B32A32_SFLOAT},
                                 sizeof(CompositePush), "composite", "composite (texels)")),
        sum(plain_or_texel(c, texels, kSumSpv, sizeof(kSumSpv), kSumTexelSpv, sizeof(kSumTexelSpv), 3,
                           {VK_FORMAT_R32G32B32A32_SFLOAT}, sizeof(SumPush), "sum", "sum (texels)",
                           1u << SUM_BIND_SCALES)),
        refine(c, kRefineSpv, sizeof(kRefineSpv) / 4, 2, sizeof(RefinePush), "refine") {}

  // The storage-buffer shader, or its texel variant, whose bindings read as texel buffers of
  // `texel_formats` (ComputePipeline's `texels`).
  static ComputePipeline plain_or_texel(const Context& c, bool texel, const uint32_t* plain, size_t plain_bytes,
                                        const uint32_t* texel_spv, size_t texel_bytes, uint32_t bindings,
                                        std::vector<VkFormat> texel_formats, uint32_t push_bytes, const char* name,
                                        const char* texel_name, uint32_t uniforms = 0) {
    if (!texel) return ComputePipeline(c, plain, plain_bytes / 4, bindings, push_bytes, name, 0, {}, uniforms);
    return ComputePipeline(c, texel_spv, texel_bytes / 4, bindings, push_bytes, texel_name, 0,
                           std::move(texel_formats), uniforms);
  }

  // direct.comp or, where the context reads through texel buffers and every array fits (a
  // BVH has fewer than 2 nodes per triangle), its texel variant: one RGBA32UI texel per
  // 16 bytes of each struct, the output still a storage buffer.
  static ComputePipeline make_direct(const Context& c, const Scene& scene, const Transfer& tr, bool& texel) {
    const size_t limit = c.max_texel_elements(), points = std::max(tr.view.samples.size(), tr.gather.samples.size());
    // (sum reads the per-light cache: RELIGHT_CACHE_SLOTS texels per point.)
    // (The surfaces' visibility, 2 texels a surface, fits where the points' 6 a point do.)
    texel = c.texel_loads() && std::max<size_t>(6, RELIGHT_CACHE_SLOTS) * points <= limit &&
            3 * scene.triangles.size() + 8 <= limit;
    const uint32_t uniforms =
        1u << DIRECT_BIND_VIEWS | 1u << DIRECT_BIND_FUSED | 1u << DIRECT_BIND_SCALES | 1u << DIRECT_BIND_ALBEDO;
    static_assert(DIRECT_BIND_SURFACES == 9 && DIRECT_BIND_SURFACE_VIS == 10 && DIRECT_BIND_SURFACE_VIS_READ == 11);
    static_assert(DIRECT_BIND_ALBEDO == 12 && DIRECT_BIND_MAPS == 13);  // after the 13 buffer bindings
    if (!texel)
      return ComputePipeline(c, kDirectSpv, sizeof(kDirectSpv) / 4, 13, sizeof(DirectPush), "direct", kCacheSlots, {},
                             uniforms);
    const VkFormat u4 = VK_FORMAT_R32G32B32A32_UINT, f4 = VK_FORMAT_R32G32B32A32_SFLOAT, none = VK_FORMAT_UNDEFINED;
    return ComputePipeline(c, kDirectTexelSpv, sizeof(kDirectTexelSpv) / 4, 13, sizeof(DirectPush), "direct (texels)",
                           kCacheSlots, {u4, u4, u4, u4, none, none, none, none, none, u4, none, f4, none}, uniforms);
  }

  // A frame as its passes record it (render_into).
  struct Frame {
    Commands& cmd;
    VkCommandBuffer cb;
    const std::vector<GpuLight>& lights;  // as uploaded (upload_lights)
    const GpuFrameOptions& o;
    uint32_t side;        // rect lights' shadow samples per side
    uint32_t step;        // rect lights: a progressive refine's step (rect_pass_step; 1: none)
    uint32_t shadows;     // SHADOW_NONE, SHADOW_RAYS or SHADOW_MAPS (maps: for cached lights only)
    bool weigh_maps;      // Auto on a CPU device: per light, maps only where they cost less than rays
    const Buffer* shadow_views;  // ShadowView[] (a placeholder without the raster pipeline)
  };
  // A light of the frame in the order its terms are shaded and summed: by its shading variant
  // (type, visibility, views), then by its place `k` in the frame's list.
  struct Term {
    uint32_t type, visibility, faces, k;
    bool operator<(const Term& o) const {
      return std::tie(type, visibility, faces, k) < std::tie(o.type, o.visibility, o.faces, o.k);
    }
  };

  // The passes, in frame order: direct light (the view and gather points' D), the multiplies
  // (GpuTransfer::record), the composite, the read-back.
  void record_direct(Frame& f);
  void record_no_lights(Frame& f);
  void record_every_light(Frame& f);
  void record_cached_lights(Frame& f);
  void record_shadow_maps(Frame& f, const LightCache::Plan& plan);
  std::vector<Term> record_scales(const Frame& f, const LightCache::Plan& plan);
  void record_changed_lights(Frame& f, const LightCache::Plan& plan, const std::vector<Term>& fuse);
  std::vector<uint32_t> bind_fused_lights(const LightCache::Plan& plan, const std::vector<Term>& fuse);
  void record_sum(Frame& f);
  void record_refine(uint32_t slot, uint32_t pass, Frame& f);
  void record_composite(Frame& f);

  // The frame's shadow technique for lights that change (SHADOW_NONE, SHADOW_MAPS for the
  // cache's lights where the device has the raster pipeline, else SHADOW_RAYS), and whether
  // Auto weighs maps against rays per light (a CPU device).
  uint32_t frame_shadows(const GpuFrameOptions& o, size_t lit) const;
  bool weighs_maps(const GpuFrameOptions& o) const;
  // How a changed light's shadows are made (its visibility SHADOW_* and views), given the
  // frame's `shadows`; `plan` gets its maps' views where they are maps (record_shadow_maps,
  // warm_variants).
  struct Way {
    uint32_t visibility = SHADOW_NONE, faces = 1;
  };
  Way shadow_way(const GpuLight& light, uint32_t shadows, bool weigh_maps, const GpuFrameOptions& o,
                 ShadowPlan& plan) const;
  // The direct pass's specialization for the fused lights (type, visibility, faces each, in
  // Term order), whether it also writes their sum and which of them stay out of the cache
  // (DIRECT_SPEC_*; the view points' lobe, SURFACES_NONE).
  std::vector<uint32_t> direct_spec(const std::vector<std::array<uint32_t, 3>>& fuse, bool total,
                                    uint32_t uncached) const;
  void read_back(Image& img, bool static_aovs) const;
};

ShadowTechnique parse_shadow_technique(const std::string& name) {
  if (name == "auto") return ShadowTechnique::Auto;
  if (name == "maps") return ShadowTechnique::Maps;
  if (name == "rays") return ShadowTechnique::Rays;
  throw Error("--gpu-shadows: '" + name + "' is not one of auto, maps, rays");
}

GpuRelighter::GpuRelighter(const Context& ctx, const Scene& scene, const Transfer& t, ShadingRate rate,
                           FValues f_values)
    : impl_(std::make_unique<Impl>(ctx, scene, t, f_values)) {
  Impl& m = *impl_;
  m.rate = rate;
  auto upload = [&](const void* data, size_t bytes) {
    auto b = std::make_unique<Buffer>(ctx, bytes, false);
    b->upload(data, bytes);
    m.uploaded += bytes;
    return b;
  };
  // The shaded view points (full BRDF; shading_points(): every view sample that is not
  // background, or one per pixel and surface) with their weights, gather samples as Lambertian
  // points of weight 1. Every per-view-point pass runs over the shaded ones, and the composite
  // finds a pixel's by `pixel_first`.
  const ShadingPoints sp = shading_points(t.view, rate);
  std::vector<GpuPoint> vp(sp.size());
  bool any_specular = false;
  for (size_t k = 0; k < sp.size(); ++k) {
    const ViewSample& v = t.view.samples[sp.sample[k]];
    GpuPoint& q = vp[k];
    std::memset(&q, 0, sizeof q);
    put3(q.p, v.p), put3(q.ng, v.ng), put3(q.ns, v.ns), put3(q.wo, v.wo);
    put3(q.diffuse, v.diffuse), put3(q.f0, v.f0);
    q.f90 = v.f90, q.spec_d = v.spec_d, q.alpha = v.alpha;
    q.id = view_point_id(sp.sample[k]);
    q.weight = sp.weight[k];
    if (v.f90 > 0 || std::max({v.f0.x, v.f0.y, v.f0.z}) > 0) any_specular = true;
  }
  m.views = vp.size();
  {  // first, then chain_first (the composite reads both)
    std::vector<uint32_t> firsts(sp.first);
    firsts.insert(firsts.end(), sp.chain_first.begin(), sp.chain_first.end());
    m.pixel_first = upload(firsts.data(), firsts.size() * 4);
  }
  if (sp.surfaces() < sp.size()) {  // (else no point reads its surface)
    std::vector<GpuSurface> surfaces(sp.surfaces());
    const size_t step = std::max<size_t>(1, surfaces.size() / 4096);  // the sample share_surface_lookups weighs
    for (size_t g = 0; g < surfaces.size(); ++g) {
      const uint32_t first = sp.surface_first[g], end = sp.surface_first[g + 1];
      Vec3 c(0);
      for (uint32_t k = first; k < end; ++k) c += t.view.samples[sp.sample[k]].p, vp[k].surface = static_cast<uint32_t>(g);
      c /= static_cast<float>(end - first);
      const Vec3 ng = t.view.samples[sp.sample[first]].ng;
      GpuSurface& s = surfaces[g];
      std::memset(&s, 0, sizeof s);
      put3(s.p, c), put3(s.ng, ng);
      // (The weighing is of the primary sub-samples' surfaces: a near-mirror's dense samples
      // and the chains' ends are many small surfaces that would outvote the film's own.)
      if (g % step || sp.sample[first] >= t.view.primaries()) continue;
      SurfaceSpread ss{c, ng, 0.0f};
      for (uint32_t k = first; k < end; ++k) ss.radius = std::max(ss.radius, length(t.view.samples[sp.sample[k]].p - c));
      m.surface_sample.push_back(ss);
    }
    m.surface_count = surfaces.size();
    m.surfaces = upload(surfaces.data(), surfaces.size() * sizeof(GpuSurface));
    m.surface_vis = std::make_unique<Buffer>(ctx, surfaces.size() * 32, false);
  } else {
    const GpuSurface none{};
    m.surfaces = upload(&none, sizeof none);
    m.surface_vis = std::make_unique<Buffer>(ctx, 32, false);
  }
  m.view_specular = any_specular ? 1u : 0u;
  std::vector<GpuPoint> gp(m.gathers);
  for (size_t g = 0; g < m.gathers; ++g) {
    const GatherSample& s = t.gather.samples[g];
    Vec3 face = scene.face_normal(s.prim);
    Vec3 ng = dot(face, s.n) < 0 ? -face : face;
    GpuPoint& q = gp[g];
    std::memset(&q, 0, sizeof q);
    put3(q.p, s.p), put3(q.ng, ng), put3(q.ns, s.n), put3(q.wo, s.n), put3(q.diffuse, s.brdf.diffuse);
    put3(q.f0, s.brdf.f0);
    q.f90 = s.brdf.f90;
    q.spec_d = s.brdf.spec_d;
    q.alpha = s.brdf.alpha;
    q.weight = 1;
    q.id = gather_point_id(g);
    q.surface = POINT_STANDIN;
  }
  m.view_points = upload(vp.data(), vp.size() * sizeof(GpuPoint));
  m.gather_points = upload(gp.data(), gp.size() * sizeof(GpuPoint));
  std::vector<uint32_t> idx;
  idx.reserve(scene.triangles.size() * 3);
  for (const Triangle& tri : scene.triangles) idx.insert(idx.end(), {tri.v[0], tri.v[1], tri.v[2]});
  Bvh bvh = build_bvh(scene.positions, idx);
  m.bvh_nodes = static_cast<uint32_t>(bvh.nodes.size());
  m.nodes = upload(bvh.nodes.data(), bvh.nodes.size() * sizeof(BvhNode));
  m.tris = upload(bvh.triangles.data(), bvh.triangles.size() * sizeof(BvhTriangle));
  m.lights = std::make_unique<Buffer>(ctx, kMaxLights * sizeof(GpuLight), true);
  m.view_direct = std::make_unique<Buffer>(ctx, m.views * 16, false);
  m.out = std::make_unique<Buffer>(ctx, m.pixels * 32, true);

  m.bounds = {Vec3(1e30f), Vec3(-1e30f), Vec3(1e30f), Vec3(-1e30f)};
  for (const Vec3& p : scene.positions) m.bounds.lo = vmin(m.bounds.lo, p), m.bounds.hi = vmax(m.bounds.hi, p);
  for (const ViewSample& v : t.view.samples)
    if (!v.background()) m.bounds.shaded_lo = vmin(m.bounds.shaded_lo, v.p), m.bounds.shaded_hi = vmax(m.bounds.shaded_hi, v.p);
  for (const GatherSample& g : t.gather.samples)
    m.bounds.shaded_lo = vmin(m.bounds.shaded_lo, g.p), m.bounds.shaded_hi = vmax(m.bounds.shaded_hi, g.p);
  if (scene.positions.empty()) m.bounds = {Vec3(0), Vec3(0), Vec3(0), Vec3(0)};
  if (m.bounds.shaded_lo.x > m.bounds.shaded_hi.x) m.bounds.shaded_lo = m.bounds.lo, m.bounds.shaded_hi = m.bounds.hi;
  if (ctx.raster() && !idx.empty()) {
    std::vector<Vec3> shaded;  // the points the maps are for
    shaded.reserve(sp.size() + m.gathers);
    for (uint32_t k : sp.sample) shaded.push_back(t.view.samples[k].p);
    for (const GatherSample& g : t.gather.samples) shaded.push_back(g.p);
    m.raster = std::make_unique<ShadowRaster>(ctx, scene.positions, idx, shaded, m.eps);
  }
  m.no_views = std::make_unique<Buffer>(ctx, sizeof(ShadowView) * RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT, false);
  const Buffer* views = m.raster ? &m.raster->views() : m.no_views.get();
  {
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(ctx.physical(), &props);
    m.max_layers = props.limits.maxImageArrayLayers;
    m.max_map = std::min({props.limits.maxFramebufferWidth, props.limits.maxFramebufferHeight,
                          props.limits.maxImageDimension2D, kMaxShadowMapSize * kDirectionalMapScale});
    m.triangles = scene.triangles.size();
  }
  // Every slot's map binding starts at a 1x1 placeholder (in SHADER_READ_ONLY_OPTIMAL).
  m.sampler = std::make_unique<Sampler>(ctx);
  {
    m.placeholder = std::make_unique<DepthLayers>(ctx, 1, 1);
    Commands once(ctx, 0);
    m.placeholder->to_placeholder(once.begin());
    once.submit_and_wait();
  }
  m.fused = std::make_unique<Buffer>(ctx, kCacheSlots * sizeof(FusedLight), true);
  m.albedo = std::make_unique<Buffer>(ctx, RL_ALBEDO_FLOATS * sizeof(float), true);
  m.albedo->upload(albedo_table(), RL_ALBEDO_FLOATS * sizeof(float));
  m.scales = std::make_unique<Buffer>(ctx, kCacheSlots * 16, true);
  // (total: where a fused pass that shades every light writes their sum; the general shader's
  // sets name their output, unused.)
  // The surfaces' visibility is written through one binding (SURFACES_LOOKUP) and read through
  // another (SURFACES_READ): each set binds it to one of them, a placeholder to the other.
  m.no_surface_vis = std::make_unique<Buffer>(ctx, 32, false);
  auto direct_set = [&](const Buffer* points, const Buffer* out, const Buffer* total, bool reads_surface_vis = false) {
    const Buffer *vis_write = m.surface_vis.get(), *vis_read = m.no_surface_vis.get();
    if (reads_surface_vis) std::swap(vis_write, vis_read);
    VkDescriptorSet set = m.direct.bind({points, m.lights.get(), m.nodes.get(), m.tris.get(), out, views, m.fused.get(),
                                         total, m.scales.get(), m.surfaces.get(), vis_write, vis_read, m.albedo.get()});
    for (uint32_t j = 0; j < kCacheSlots; ++j) m.direct.set_image(set, j, m.placeholder->view(), m.sampler->handle());
    return set;
  };
  m.view_set = direct_set(m.view_points.get(), m.view_direct.get(), m.view_direct.get());
  m.gather_set = direct_set(m.gather_points.get(), &m.transfer.d_buffer(), &m.transfer.d_buffer());
  // A coarse-grid level's upsampling (transfer/coarse_grid.h), else a placeholder.
  if (t.f_grid) {
    const auto& e = t.f_grid->entries;
    m.upsample = upload(e.data(), e.size() * sizeof(UpsampleEntry));
  } else {
    m.upsample = std::make_unique<Buffer>(ctx, 32, false);
  }
  // The truncation probes' ratios (F cut at render time), else a placeholder.
  m.no_ratios = std::make_unique<Buffer>(ctx, 16, false);
  const Buffer* ratios = m.transfer.probe_ratios() ? m.transfer.probe_ratios() : m.no_ratios.get();
  m.comp_set = m.composite.bind({m.view_direct.get(), &m.transfer.indirect_buffer(), m.out.get(), m.pixel_first.get(),
                                 m.upsample.get(), ratios});
  m.view_cache = std::make_unique<Buffer>(ctx, m.views * 16 * kCacheSlots, false);
  m.gather_cache = std::make_unique<Buffer>(ctx, m.gathers * 16 * kCacheSlots, false);
  m.view_cache_set = direct_set(m.view_points.get(), m.view_cache.get(), m.view_direct.get(), true);
  m.view_lookup_set = direct_set(m.view_points.get(), m.view_cache.get(), m.view_direct.get());
  m.gather_cache_set = direct_set(m.gather_points.get(), m.gather_cache.get(), &m.transfer.d_buffer(), true);
  m.view_sum_set = m.sum.bind({m.view_cache.get(), m.view_direct.get(), m.scales.get()});
  m.gather_sum_set = m.sum.bind({m.gather_cache.get(), &m.transfer.d_buffer(), m.scales.get()});
  m.view_refine_set = m.refine.bind({m.view_cache.get(), m.view_direct.get()});
  m.gather_refine_set = m.refine.bind({m.gather_cache.get(), &m.transfer.d_buffer()});

  m.aovs = first_hit_image(t.view);  // static: the same for every frame
}

GpuRelighter::~GpuRelighter() = default;

const GpuTransfer& GpuRelighter::transfer() const { return impl_->transfer; }

uint32_t GpuRelighter::lights_recomputed() const { return impl_->relit; }

uint32_t GpuRelighter::lights_mapped() const { return impl_->mapped; }
size_t GpuRelighter::shadow_triangles() const { return impl_->shadow_triangles; }
double GpuRelighter::shadow_texels_rendered() const {
  return impl_->shadow_texels_total > 0 ? impl_->shadow_texels / impl_->shadow_texels_total : 0.0;
}
ShadingRate GpuRelighter::shading_rate() const { return impl_->rate; }
bool GpuRelighter::composited_only() const { return impl_->cache.composited_only() && !impl_->refine_frame; }
bool GpuRelighter::refining() const { return impl_->refining; }
size_t GpuRelighter::view_points() const { return impl_->views; }
size_t GpuRelighter::lookup_surfaces() const { return impl_->lookup_surfaces; }
bool GpuRelighter::texel_loads() const { return impl_->texels; }
size_t GpuRelighter::direct_variants() const { return impl_->direct.variants(); }

size_t GpuRelighter::warm_variants(const std::vector<Light>& lights, const GpuFrameOptions& o, size_t budget) {
  Impl& m = *impl_;
  const std::vector<GpuLight> gl = upload_lights(lights);
  if (gl.empty() || gl.size() > kCacheSlots) return 0;  // (more lights: the general shader, no variants)
  std::vector<std::vector<uint32_t>> specs;  // (in order of priority, each once: a Lambertian
  // scene's view and gather passes are one variant)
  auto push = [&](const std::vector<uint32_t>& spec) {
    if (std::find(specs.begin(), specs.end(), spec) == specs.end()) specs.push_back(spec);
  };
  // A variant's view-point pass (or passes, with lookups by surface) and gather-point pass, as
  // record_changed_lights dispatches them.
  auto add_passes = [&](std::vector<uint32_t> spec, bool by_surface) {
    if (by_surface) {
      spec[DIRECT_SPEC_SURFACES] = SURFACES_LOOKUP, push(spec);
      spec[DIRECT_SPEC_SURFACES] = SURFACES_READ, push(spec);
    } else {
      push(spec);
    }
    spec[DIRECT_SPEC_SPECULAR] = 0, spec[DIRECT_SPEC_SURFACES] = SURFACES_NONE;
    push(spec);
  };
  const uint32_t shadows = m.frame_shadows(o, gl.size());
  std::vector<std::array<uint32_t, 3>> now;  // per light: (type, visibility, faces) as it is
  for (const GpuLight& l : gl) {
    // The way a frame of this rig shades the light (shadow_way, as record_shadow_maps), then,
    // for maps, the other way (looked up once a surface or not) a move may bring.
    ShadowPlan plan;
    const Impl::Way way = m.shadow_way(l, shadows, m.weighs_maps(o), o, plan);
    std::vector<uint32_t> ways = {way.visibility};
    if (way.visibility == SHADOW_SURFACE) ways.push_back(SHADOW_MAPS);
    if (way.visibility == SHADOW_MAPS && o.surface_lookups && m.surface_count > 0) ways.push_back(SHADOW_SURFACE);
    now.push_back({l.type, way.visibility, way.faces});
    // One light changed: fused alone; with no other light the pass also writes the total, and
    // the light may have been left out of the cache (DIRECT_SPEC_UNCACHED) or not.
    const bool alone = gl.size() == 1;
    for (const uint32_t visibility : ways)
      for (uint32_t uncached = 0; uncached <= (alone ? 1u : 0u); ++uncached)
        add_passes(m.direct_spec({{l.type, visibility, way.faces}}, alone, uncached), visibility == SHADOW_SURFACE);
    // A progressive refine's later passes of a lone rect light: fused alone without the total.
    if (alone && l.type == LIGHT_RECT && rect_pass_step(o.rect_samples, o.rect_pass_samples) > 1)
      add_passes(m.direct_spec({{l.type, way.visibility, way.faces}}, false, 0), false);
  }
  // Every light changed (a level's first frame, e.g. the dragging level's at the first drag):
  // fused in Term order, writing the total.
  if (gl.size() > 1) {
    std::sort(now.begin(), now.end());
    bool by_surface = false;
    for (const auto& w : now) by_surface |= w[1] == SHADOW_SURFACE;
    add_passes(m.direct_spec(now, true, 0), by_surface);
  }
  size_t missing = 0;
  for (const auto& spec : specs) {
    if (m.direct.has_variant(spec)) continue;
    if (budget > 0) {
      m.direct.warm(spec);
      --budget;
    } else {
      ++missing;
    }
  }
  return missing;
}

size_t GpuRelighter::uploaded_bytes() const { return impl_->uploaded + impl_->transfer.uploaded_bytes(); }

Image GpuRelighter::render(const std::vector<Light>& lights, const GpuFrameOptions& o,
                           std::vector<std::pair<std::string, double>>* timings) {
  Image img;
  render_into(img, lights, o, timings);
  return img;
}

bool GpuRelighter::lit(const Light& l) { return lit_light(l); }

uint32_t GpuRelighter::lit_lights(const std::vector<Light>& lights) {
  return static_cast<uint32_t>(std::count_if(lights.begin(), lights.end(), lit));
}

void GpuRelighter::render_into(Image& img, const std::vector<Light>& lights, const GpuFrameOptions& o,
                               std::vector<std::pair<std::string, double>>* timings, bool static_aovs) {
  render_on_device(lights, o, timings);
  impl_->read_back(img, static_aovs);
}

void GpuRelighter::read_back_into(Image& img, bool static_aovs) const { impl_->read_back(img, static_aovs); }
const Buffer& GpuRelighter::composite() const { return *impl_->out; }
size_t GpuRelighter::pixels() const { return impl_->pixels; }

void GpuRelighter::render_on_device(const std::vector<Light>& lights, const GpuFrameOptions& o,
                                    std::vector<std::pair<std::string, double>>* timings) {
  Impl& m = *impl_;
  // (Whether the last frame left a refine's passes; a frame that fails leaves none.)
  const bool was_refining = m.refining;
  m.refining = false;
  // Only enabled lights with non-zero radiance go up: the others cost nothing.
  const std::vector<GpuLight> gl = upload_lights(lights);
  if (gl.size() > kMaxLights)  // (the CLI checks it first, naming the file)
    throw Error("GPU: " + std::to_string(gl.size()) + " lit lights, over the GPU path's " + std::to_string(kMaxLights) +
                " (the CPU path takes any number)");
  const uint32_t side = static_cast<uint32_t>(rect_side(o.rect_samples));
  const uint32_t step = static_cast<uint32_t>(rect_pass_step(o.rect_samples, o.rect_pass_samples));
  check_shadow_map_size(o.map_size, "", "GpuFrameOptions::map_size");
  // (The options are checked: from here on, state changes.) Everything up to the composite
  // depends only on the uploaded lights and the frame key; when they equal the last complete
  // frame's (an exposure edit, or the same frame again), direct light, D and the indirect light
  // are still in their buffers: only the composite runs.
  const FrameKey key{side, o.shadows ? 1u : 0u, static_cast<uint32_t>(o.technique), o.multibounce ? 1u : 0u,
                     o.map_size, o.surface_lookups ? 1u : 0u, step};
  const LightCache::Start start = m.cache.begin_frame(gl, key);
  if (start.reset)
    for (Impl::SlotShadows& slot : m.slot_shadows) slot.drawn.clear();
  // The same lights, settings and exposure as the last complete frame (an environment turned,
  // the window redrawn): its composite is still in `out`, nothing to record. (Unless it left a
  // progressive refine's passes to shade: then this frame shades the next.)
  const bool refine = start.unchanged && was_refining;
  m.refine_frame = refine;
  if (start.unchanged && !refine && m.composite_valid && m.composite_exposure == o.exposure) {
    m.cache.end_frame();
    m.relit = 0, m.mapped = 0, m.shadow_triangles = 0, m.shadow_texels = 0, m.shadow_texels_total = 0;
    if (timings) timings->clear();
    return;
  }
  m.composite_valid = false;

  Commands cmd(m.ctx);
  // Maps for the cached lights where the device can; rays otherwise (and for > kCacheSlots
  // lights). Auto on a CPU device: per light, whichever costs less (maps_pay_off_on_cpu).
  Impl::Frame f{cmd,
                cmd.begin(),
                gl,
                o,
                side,
                step,
                m.frame_shadows(o, gl.size()),
                m.weighs_maps(o),
                m.raster ? &m.raster->views() : m.no_views.get()};
  cmd.timestamp("start");
  m.relit = 0, m.mapped = 0, m.shadow_triangles = 0, m.shadow_texels = 0, m.shadow_texels_total = 0;
  if (!start.unchanged || refine) {
    m.lookup_surfaces = 0;
    m.record_direct(f);  // (record_cached_lights sets `refining` from its plan)
    m.transfer.record(cmd, o.multibounce);  // the multiplies: Haar, M, Haar, F
  }
  m.record_composite(f);
  cmd.submit_and_wait();
  m.cache.end_frame();
  m.composite_valid = true, m.composite_exposure = o.exposure;
  if (timings) *timings = cmd.timings();
}

// The direct light of the view and gather points (view_direct, D): none, every light (more
// than the cache holds), or the light cache's lights.
void GpuRelighter::Impl::record_direct(Frame& f) {
  if (f.lights.empty())
    record_no_lights(f);
  else if (f.lights.size() > kCacheSlots)
    record_every_light(f);
  else
    record_cached_lights(f);
}

void GpuRelighter::Impl::record_no_lights(Frame& f) {
  f.cmd.pass({}, {view_direct.get(), &transfer.d_buffer()});
  vkCmdFillBuffer(f.cb, view_direct->handle(), 0, VK_WHOLE_SIZE, 0);
  vkCmdFillBuffer(f.cb, transfer.d_buffer().handle(), 0, VK_WHOLE_SIZE, 0);
  f.cmd.timestamp("direct light");
}

// Too many lights to cache: all of them, every frame, by the general shader (the cache slots are
// left as they are).
void GpuRelighter::Impl::record_every_light(Frame& f) {
  const uint32_t nl = static_cast<uint32_t>(f.lights.size());
  lights->upload(f.lights.data(), f.lights.size() * sizeof(GpuLight));
  DirectPush dp{static_cast<uint32_t>(views), nl, f.side, f.shadows, eps, 0, bvh_nodes, 1};  // (no refine)
  f.cmd.pass({view_points.get(), gather_points.get(), lights.get(), nodes.get(), tris.get()},
             {view_direct.get(), &transfer.d_buffer()});
  direct.dispatch(f.cb, view_set, &dp, groups(views));
  dp.count = static_cast<uint32_t>(gathers);
  direct.dispatch(f.cb, gather_set, &dp, groups(gathers));
  f.cmd.timestamp("direct light");
  relit = nl;
}

// The light cache's lights (light_cache.h): each keeps its slot; the changed ones are shadowed
// and shaded again, into their slots, and the frame's direct light is the scaled sum of the slots.
void GpuRelighter::Impl::record_cached_lights(Frame& f) {
  const LightCache::Plan plan =
      cache.assign(f.lights, {f.side, f.shadows, f.o.map_size, f.o.surface_lookups, f.step});
  refining = plan.refining;
  record_shadow_maps(f, plan);
  f.cmd.timestamp("shadow maps");
  const std::vector<Term> fuse = record_scales(f, plan);
  if (!fuse.empty()) record_changed_lights(f, plan, fuse);
  f.cmd.timestamp("direct light (changed lights)");
  if (plan.blend < kCacheSlots) record_refine(plan.blend, plan.pass[plan.blend], f);
  if (!plan.total) record_sum(f);  // (else the fused pass wrote the sum)
}

// Shadow maps of the changed shadow-casting lights (a light whose views do not fit a slot, or
// exceed the device's image array layers, falls back to rays).
void GpuRelighter::Impl::record_shadow_maps(Frame& f, const LightCache::Plan& plan) {
  for (uint32_t s : plan.recompute) {
    const GpuLight& light = cache.slot(s).light;
    SlotShadows& slot = slot_shadows[s];
    ShadowPlan sp;
    const Way way = shadow_way(light, f.shadows, f.weigh_maps, f.o, sp);
    slot.visibility = way.visibility, slot.faces = way.faces;
    if (way.visibility != SHADOW_MAPS && way.visibility != SHADOW_SURFACE) continue;
    if (!slot.maps || slot.maps->size() != sp.size || slot.maps->layers() != sp.layers()) {
      slot.maps.reset();
      slot.maps = std::make_unique<DepthLayers>(ctx, sp.size, sp.layers());
      slot.drawn.clear();  // (a new image: nothing known of its texels)
    }
    raster->views().upload(sp.views.data(), sp.views.size() * sizeof(ShadowView),
                           sizeof(ShadowView) * RELIGHT_MAX_VIEWS_PER_SLOT * s);
    size_t rendered = 0;
    shadow_triangles += raster->record(f.cb, *slot.maps, RELIGHT_MAX_VIEWS_PER_SLOT * s, light, sp.views, slot.drawn,
                                       &rendered);
    shadow_texels += static_cast<double>(rendered);
    shadow_texels_total += static_cast<double>(sp.size) * sp.size * sp.layers();
    ++mapped;
  }
}

// Every light in one order (Term): the changed lights are shaded in it, all in one fused pass
// (DIRECT_SPEC_FUSED: each point is loaded once and shaded for every one of them, each light's
// code specialized, each writing its own cache slot; the same kinds of lights give the same
// variant whichever slots they hold), and the sum of lights adds them up in it, so a frame's
// image does not depend on which of its lights were cached. Uploads each light's radiance and
// slot in that order (scales); returns the changed lights, in order.
std::vector<GpuRelighter::Impl::Term> GpuRelighter::Impl::record_scales(const Frame& f,
                                                                        const LightCache::Plan& plan) {
  const uint32_t nl = static_cast<uint32_t>(f.lights.size());
  std::vector<Term> order, fuse;
  for (uint32_t k = 0; k < nl; ++k) {
    const uint32_t s = plan.slot_of[k];
    order.push_back({cache.slot(s).light.type, slot_shadows[s].visibility, slot_shadows[s].faces, k});
  }
  std::sort(order.begin(), order.end());
  float scale[kCacheSlots * 4];
  for (uint32_t j = 0; j < nl; ++j) {
    const uint32_t k = order[j].k;
    scale[4 * j + 0] = f.lights[k].scaled[0], scale[4 * j + 1] = f.lights[k].scaled[1];
    scale[4 * j + 2] = f.lights[k].scaled[2], scale[4 * j + 3] = static_cast<float>(plan.slot_of[k]);
    if (plan.fresh[plan.slot_of[k]]) fuse.push_back(order[j]);
  }
  scales->upload(scale, nl * 16);
  return fuse;
}

uint32_t GpuRelighter::Impl::frame_shadows(const GpuFrameOptions& o, size_t lit) const {
  const bool want_maps = o.technique == ShadowTechnique::Maps || o.technique == ShadowTechnique::Auto;
  const bool maps = o.shadows && want_maps && raster && lit <= kCacheSlots;
  return !o.shadows ? SHADOW_NONE : maps ? SHADOW_MAPS : SHADOW_RAYS;
}

bool GpuRelighter::Impl::weighs_maps(const GpuFrameOptions& o) const {
  return o.technique == ShadowTechnique::Auto && ctx.cpu_device();
}

GpuRelighter::Impl::Way GpuRelighter::Impl::shadow_way(const GpuLight& light, uint32_t shadows, bool weigh_maps,
                                                       const GpuFrameOptions& o, ShadowPlan& plan) const {
  Way way;
  way.visibility = light.shadows ? shadows : SHADOW_NONE;
  if (way.visibility != SHADOW_MAPS) return way;
  plan = plan_shadow_views(light, bounds, o.map_size, max_map);
  if (plan.layers() == 0 || plan.layers() > max_layers ||
      (weigh_maps && !maps_pay_off_on_cpu(plan.layers(), plan.size, triangles, views + gathers))) {
    way.visibility = SHADOW_RAYS;
    return way;
  }
  way.faces = plan.faces;
  if (o.surface_lookups && surface_count > 0 && share_surface_lookups(plan, light, surface_sample))
    way.visibility = SHADOW_SURFACE;
  return way;
}

std::vector<uint32_t> GpuRelighter::Impl::direct_spec(const std::vector<std::array<uint32_t, 3>>& fuse, bool total,
                                                      uint32_t uncached) const {
  std::vector<uint32_t> spec(DIRECT_SPEC_COUNT, 0);
  spec[DIRECT_SPEC_SPECULAR] = view_specular;
  spec[DIRECT_SPEC_FUSED] = static_cast<uint32_t>(fuse.size());
  spec[DIRECT_SPEC_TOTAL] = total ? 1u : 0u;
  spec[DIRECT_SPEC_UNCACHED] = uncached;
  for (uint32_t j = 0; j < kCacheSlots; ++j) {
    uint32_t* c = &spec[DIRECT_SPEC_FUSED_LIGHT + 3 * j];
    c[0] = LIGHT_POINT, c[1] = SHADOW_NONE, c[2] = 1;  // the defaults of an unused light
    if (j < fuse.size()) c[0] = fuse[j][0], c[1] = fuse[j][1], c[2] = fuse[j][2];
  }
  return spec;
}

// The fused pass's lights (`fuse`, FusedLight[] and each one's maps) and its specialization.
std::vector<uint32_t> GpuRelighter::Impl::bind_fused_lights(const LightCache::Plan& plan,
                                                            const std::vector<Term>& fuse) {
  FusedLight fl[kCacheSlots];
  std::memset(fl, 0, sizeof fl);
  // When every light changed, the fused pass also writes their sum (DIRECT_SPEC_TOTAL, the
  // scales in fused order), in place of the sum pass reading every slot back; the lights it
  // leaves out of the cache (LightCache::assign) are DIRECT_SPEC_UNCACHED.
  std::vector<std::array<uint32_t, 3>> kinds;
  uint32_t uncached = 0;
  for (uint32_t j = 0; j < fuse.size(); ++j) {
    kinds.push_back({fuse[j].type, fuse[j].visibility, fuse[j].faces});
    if (!cache.slot(plan.slot_of[fuse[j].k]).cached) uncached |= 1u << j;
  }
  std::vector<uint32_t> spec = direct_spec(kinds, plan.total, uncached);
  for (uint32_t j = 0; j < kCacheSlots; ++j) {
    VkImageView maps_view = placeholder->view();  // (every element stays valid)
    if (j < fuse.size()) {
      const uint32_t s = plan.slot_of[fuse[j].k];
      fl[j].light = cache.slot(s).light;
      fl[j].slot = s == plan.blend ? 0u : s;  // (a refine's pass > 0: into view_direct and D, record_refine)
      fl[j].rect_pass = plan.pass[s];
      if (fuse[j].visibility == SHADOW_MAPS || fuse[j].visibility == SHADOW_SURFACE) {
        fl[j].view_first = RELIGHT_MAX_VIEWS_PER_SLOT * s;
        fl[j].map_size = slot_shadows[s].maps->size();
        maps_view = slot_shadows[s].maps->view();
      }
    }
    direct.set_image(view_cache_set, j, maps_view, sampler->handle());
    direct.set_image(view_lookup_set, j, maps_view, sampler->handle());
    direct.set_image(gather_cache_set, j, maps_view, sampler->handle());
  }
  fused->upload(fl, sizeof fl);
  return spec;
}

// The changed lights, shaded at unit radiance into their cache slots in one fused pass over the
// view points and one over the gather points.
void GpuRelighter::Impl::record_changed_lights(Frame& f, const LightCache::Plan& plan,
                                               const std::vector<Term>& fuse) {
  std::vector<uint32_t> spec = bind_fused_lights(plan, fuse);
  // Where a changed light shares its lookups by surface (SHADOW_SURFACE), they come first, one
  // invocation per surface; the view points then read them. Gather points look up their own.
  bool by_surface = false;
  for (const Term& term : fuse) by_surface |= term.visibility == SHADOW_SURFACE;
  DirectPush dp{static_cast<uint32_t>(views), 0, f.side, SHADOW_NONE, eps, static_cast<uint32_t>(surface_count),
                bvh_nodes, f.step};
  if (by_surface) {
    spec[DIRECT_SPEC_SURFACES] = SURFACES_LOOKUP;
    f.cmd.pass({surfaces.get(), f.shadow_views, fused.get()}, {surface_vis.get()});
    direct.dispatch(f.cb, view_lookup_set, &dp, groups(surface_count), spec);
    f.cmd.timestamp("direct light: surface lookups");
    spec[DIRECT_SPEC_SURFACES] = SURFACES_READ;
  }
  // (The sums are declared written either way: without the total, the sum pass writes them.)
  f.cmd.pass({view_points.get(), gather_points.get(), nodes.get(), tris.get(), f.shadow_views, fused.get(), scales.get(),
              surface_vis.get()},
             {view_cache.get(), gather_cache.get(), view_direct.get(), &transfer.d_buffer()});
  // (A refine's pass > 0, alone in its frame, is shaded into view_direct and D: the sets of the
  // general shader, whose outputs they are, maps placeholders: rect lights trace rays.)
  const bool blend = plan.blend < kCacheSlots;
  direct.dispatch(f.cb, blend ? view_set : view_cache_set, &dp, groups(views), spec);
  lookup_surfaces = by_surface ? surface_count : 0;
  dp.count = static_cast<uint32_t>(gathers);
  spec[DIRECT_SPEC_SPECULAR] = 0;  // gather points are Lambertian
  spec[DIRECT_SPEC_SURFACES] = SURFACES_NONE;
  direct.dispatch(f.cb, blend ? gather_set : gather_cache_set, &dp, groups(gathers), spec);
  relit = static_cast<uint32_t>(fuse.size());
}

// A progressive refine's pass > 0, shaded into view_direct and D (the sum of lights overwrites
// them next): blended into slot `slot`'s mean.
void GpuRelighter::Impl::record_refine(uint32_t slot, uint32_t pass, Frame& f) {
  RefinePush rp{static_cast<uint32_t>(views), slot, pass, 0};
  f.cmd.pass({view_direct.get(), &transfer.d_buffer()}, {view_cache.get(), gather_cache.get()});
  refine.dispatch(f.cb, view_refine_set, &rp, groups(views));
  rp.count = static_cast<uint32_t>(gathers);
  refine.dispatch(f.cb, gather_refine_set, &rp, groups(gathers));
  f.cmd.timestamp("refine (blend a pass)");
}

// The sum of lights: each slot's contribution times its light's radiance, in Term order.
void GpuRelighter::Impl::record_sum(Frame& f) {
  SumPush sp{static_cast<uint32_t>(views), 0, 0, 0};
  f.cmd.pass({view_cache.get(), gather_cache.get(), scales.get()}, {view_direct.get(), &transfer.d_buffer()});
  const std::vector<uint32_t> sum_spec = {static_cast<uint32_t>(f.lights.size())};
  sum.dispatch(f.cb, view_sum_set, &sp, groups(views), sum_spec);
  sp.count = static_cast<uint32_t>(gathers);
  sum.dispatch(f.cb, gather_sum_set, &sp, groups(gathers), sum_spec);
  f.cmd.timestamp("sum of lights");
}

// Direct and indirect light per pixel, with the exposure (out: two vec4 a pixel).
void GpuRelighter::Impl::record_composite(Frame& f) {
  const Buffer* ratios = transfer.probe_ratios();
  CompositePush cp{static_cast<uint32_t>(pixels),
                   static_cast<uint32_t>(t.view.spp),
                   std::exp2(f.o.exposure),
                   t.f_grid ? 1u : 0u,
                   static_cast<uint32_t>(t.view.width),
                   static_cast<uint32_t>(t.view.height),
                   ratios ? 1u : 0u,
                   0};
  f.cmd.pass({view_direct.get(), &transfer.indirect_buffer(), upsample.get(), ratios ? ratios : no_ratios.get()},
             {out.get()});
  composite.dispatch(f.cb, comp_set, &cp, groups(pixels));
  f.cmd.timestamp("composite");
}

// The static AOVs and the composite's direct and indirect (two vec4 a pixel; beauty is their
// sum), read in place from the mapped buffer, in parallel blocks of pixels.
void GpuRelighter::Impl::read_back(Image& img, bool static_aovs) const {
  if (img.width != aovs.width || img.height != aovs.height || img.channels != aovs.channels ||
      img.data.size() != aovs.data.size()) {
    img.width = aovs.width, img.height = aovs.height, img.channels = aovs.channels;
    img.data.resize(aovs.data.size());
    static_aovs = true;
  }
  const size_t nc = aovs.channels.size();
  out->read(pixels * 32, [&](const void* data) {
    const float* px = static_cast<const float*>(data);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 4096), [&](const tbb::blocked_range<size_t>& r) {
      if (static_aovs)
        std::memcpy(&img.data[r.begin() * nc], &aovs.data[r.begin() * nc], r.size() * nc * sizeof(float));
      for (size_t p = r.begin(); p < r.end(); ++p) {
        float* d = &img.data[p * nc];
        const float* s = px + p * 8;
        for (int c = 0; c < 3; ++c) d[c] = s[c] + s[4 + c], d[4 + c] = s[c], d[7 + c] = s[4 + c];
      }
    });
  });
}

}  // namespace relight::gpu
