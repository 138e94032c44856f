#include "gpu/shadow_maps.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

#include <tbb/parallel_for.h>

#include "shadow_vert.spv.h"

namespace relight::gpu {

static_assert(sizeof(ShadowView) == 64);
static_assert(sizeof(ShadowPush) == 16);

namespace {

void put3(float* dst, const Vec3& v) { dst[0] = v.x, dst[1] = v.y, dst[2] = v.z; }
Vec3 get3(const float* v) { return {v[0], v[1], v[2]}; }

// Just beyond the farthest corner of the bounds from `eye`.
float far_plane_from(Vec3 eye, const SceneBounds& b) {
  float far = 0;
  for (int c = 0; c < 8; ++c) {
    Vec3 corner((c & 1) ? b.hi.x : b.lo.x, (c & 2) ? b.hi.y : b.lo.y, (c & 4) ? b.hi.z : b.lo.z);
    far = std::max(far, length(corner - eye));
  }
  return std::max(far * 1.01f, 1e-6f);
}

// The six 90-degree faces of a cube around `eye`, +X -X +Y -Y +Z -Z, far enough to see every
// corner of the bounds. direct.comp rebuilds a face's axes from the major axis of the
// direction (map_visibility): change both together.
void add_cube(std::vector<ShadowView>& out, Vec3 eye, const SceneBounds& b) {
  const float far = far_plane_from(eye, b);
  const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const Vec3 ups[6] = {{0, 1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
  for (int f = 0; f < 6; ++f) {
    ShadowView v;
    std::memset(&v, 0, sizeof v);
    Vec3 right = cross(ups[f], axes[f]);
    put3(v.eye, eye), put3(v.forward, axes[f]), put3(v.right, right), put3(v.up, ups[f]);
    v.near_plane = far * 1e-5f;
    v.far_plane = far;
    v.half_size = 0;
    v.layer = static_cast<uint32_t>(out.size());
    out.push_back(v);
  }
}

}  // namespace

ShadowPlan plan_shadow_views(const GpuLight& l, const SceneBounds& b, uint32_t map_size, uint32_t max_size) {
  ShadowPlan plan;
  const Vec3 pos = get3(l.position);
  if (l.type == LIGHT_SPOT && l.cos_outer >= kSpotSingleViewCos) {
    // One perspective view down the cone (just wider than it): outside it there is no light.
    plan.size = map_size;
    plan.faces = 1;
    const Vec3 fwd = normalize(get3(l.direction));
    Vec3 helper = std::fabs(fwd.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
    Vec3 right = normalize(cross(helper, fwd)), up = cross(fwd, right);
    const float sin_outer = std::sqrt(std::max(0.0f, 1 - l.cos_outer * l.cos_outer));
    const float tan_half = std::min(sin_outer / std::max(l.cos_outer, 1e-6f), 1.0f / kSpotSingleViewCos) * 1.05f + 1e-3f;
    const float far = far_plane_from(pos, b);
    ShadowView v;
    std::memset(&v, 0, sizeof v);
    put3(v.eye, pos), put3(v.forward, fwd), put3(v.right, right * (1 / tan_half)), put3(v.up, up * (1 / tan_half));
    v.near_plane = far * 1e-5f;
    v.far_plane = far;
    plan.views.push_back(v);
  } else if (l.type == LIGHT_POINT || l.type == LIGHT_SPOT) {
    plan.size = map_size;
    plan.faces = 6;
    add_cube(plan.views, pos, b);
  } else if (l.type == LIGHT_RECT) {
    return plan;  // ray traced
  } else {
    // Orthographic along the light's direction: across, just the shaded points' footprint
    // (every occluder of a shaded point projects inside it); in depth, the whole scene.
    plan.size = std::min(map_size * kDirectionalMapScale, max_size);
    plan.faces = 1;
    const Vec3 centre = (b.lo + b.hi) * 0.5f;
    const float radius = std::max(length(b.hi - b.lo) * 0.5f * 1.01f, 1e-6f);
    const Vec3 fwd = normalize(get3(l.direction));
    Vec3 helper = std::fabs(fwd.y) < 0.9f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
    Vec3 right = normalize(cross(helper, fwd)), up = cross(fwd, right);
    float a0 = 1e30f, a1 = -1e30f, c0 = 1e30f, c1 = -1e30f;
    for (int k = 0; k < 8; ++k) {
      Vec3 q((k & 1) ? b.shaded_hi.x : b.shaded_lo.x, (k & 2) ? b.shaded_hi.y : b.shaded_lo.y,
             (k & 4) ? b.shaded_hi.z : b.shaded_lo.z);
      float a = dot(q - centre, right), c = dot(q - centre, up);
      a0 = std::min(a0, a), a1 = std::max(a1, a), c0 = std::min(c0, c), c1 = std::max(c1, c);
    }
    const float half = std::min(std::max(std::max(a1 - a0, c1 - c0) * 0.5f * 1.02f, radius * 1e-4f), radius);
    const Vec3 mid = centre + right * (0.5f * (a0 + a1)) + up * (0.5f * (c0 + c1));
    ShadowView v;
    std::memset(&v, 0, sizeof v);
    put3(v.eye, mid - fwd * (radius * 1.01f)), put3(v.forward, fwd), put3(v.right, right), put3(v.up, up);
    v.near_plane = 0;
    v.far_plane = radius * 2.02f;
    v.half_size = half;
    v.layer = 0;
    plan.views.push_back(v);
  }
  return plan;
}

bool share_surface_lookups(const ShadowPlan& plan, const GpuLight& light, const std::vector<SurfaceSpread>& sample) {
  if (plan.views.empty()) return false;
  const bool directional = light.type == LIGHT_DIRECTIONAL;
  const Vec3 pos = get3(light.position), towards = -get3(light.direction);
  size_t reached = 0, within = 0;
  for (const SurfaceSpread& s : sample) {
    if (!(s.radius > 0)) continue;  // one point (or all at one place): its lookup is its own
    const Vec3 wi = directional ? towards : normalize(pos - s.p);
    if (!(dot(s.ng, wi) > 0)) continue;
    const ShadowView& v0 = plan.views[0];
    const Vec3 d = s.p - get3(v0.eye);
    float texel;
    if (plan.faces == 6) {
      const float depth = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z), v0.near_plane});
      texel = 2 * depth / static_cast<float>(plan.size);  // a cube face's right is a unit vector
    } else if (v0.half_size > 0) {
      texel = 2 * v0.half_size / static_cast<float>(plan.size);
    } else {
      const float depth = dot(d, get3(v0.forward));
      if (depth <= v0.near_plane) continue;
      const Vec3 right = get3(v0.right), up = get3(v0.up);
      if (std::fabs(dot(d, right)) > depth || std::fabs(dot(d, up)) > depth) continue;  // outside the cone
      texel = 2 * depth / (length(right) * static_cast<float>(plan.size));
    }
    ++reached;
    within += s.radius <= kSharedLookupTexels * texel;
  }
  return reached > 0 && static_cast<double>(within) >= kSharedLookupFraction * static_cast<double>(reached);
}

namespace {
// Triangle t's unit normal ((v1 - v0) x (v2 - v0)) and offset (n.x = d on its plane); false
// where it is degenerate or not finite.
bool triangle_plane(const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices, size_t t, Vec3& n,
                    float& d) {
  const Vec3 &a = positions[indices[3 * t]], &b = positions[indices[3 * t + 1]], &c = positions[indices[3 * t + 2]];
  const Vec3 cr = cross(b - a, c - a);
  const float len = length(cr);
  if (!(len > 0) || !std::isfinite(len)) return false;
  n = cr / len;
  d = dot(n, a);
  return std::isfinite(d);
}
}  // namespace

std::vector<int8_t> occluder_sides(const std::vector<Vec3>& positions, const std::vector<uint32_t>& indices,
                                   const std::vector<Vec3>& shaded, float tol) {
  const size_t tris = indices.size() / 3;
  std::vector<int8_t> sides(tris, 0);
  if (shaded.empty()) return sides;
  // Boxes of kRun consecutive points (neighbours on the film or in the gather hierarchy), and a
  // sparse set of the points themselves: two of them on either side settle most triangles.
  constexpr size_t kRun = 256, kSparse = 4096;
  struct Box {
    Vec3 lo, hi;
  };
  std::vector<Box> boxes;
  for (size_t i = 0; i < shaded.size(); i += kRun) {
    Box b{shaded[i], shaded[i]};
    for (size_t j = i + 1; j < std::min(shaded.size(), i + kRun); ++j) b.lo = vmin(b.lo, shaded[j]), b.hi = vmax(b.hi, shaded[j]);
    boxes.push_back(b);
  }
  std::vector<Vec3> sparse;
  for (size_t i = 0; i < shaded.size(); i += kSparse) sparse.push_back(shaded[i]);
  tbb::parallel_for(size_t(0), tris, [&](size_t t) {
    Vec3 n;
    float d;
    if (!triangle_plane(positions, indices, t, n, d)) return;
    bool below = false, above = false;
    for (size_t k = 0; k < sparse.size() && !(below && above); ++k) {
      const float s = dot(n, sparse[k]) - d;
      below |= s < -tol, above |= s > tol;
    }
    for (size_t k = 0; k < boxes.size() && !(below && above); ++k) {
      const Box& bx = boxes[k];
      // The box's corners nearest and farthest along n.
      const Vec3 lo(n.x >= 0 ? bx.lo.x : bx.hi.x, n.y >= 0 ? bx.lo.y : bx.hi.y, n.z >= 0 ? bx.lo.z : bx.hi.z);
      const Vec3 hi(n.x >= 0 ? bx.hi.x : bx.lo.x, n.y >= 0 ? bx.hi.y : bx.lo.y, n.z >= 0 ? bx.hi.z : bx.lo.z);
      below |= dot(n, lo) - d < -tol, above |= dot(n, hi) - d > tol;
    }
    if (below != above) sides[t] = above ? 1 : -1;
  });
  return sides;
}

ShadowRaster::ShadowRaster(const Context& ctx, const std::vector<Vec3>& positions,
                           const std::vector<uint32_t>& indices, const std::vector<Vec3>& shaded, float tol)
    : ctx_(ctx), tol_(tol) {
  if (!ctx.raster()) throw Error("Vulkan: raster shadow maps unavailable on " + ctx.name() + ": " + ctx.raster_note());
  // The triangles that may shadow from anywhere first, then the one-sided ones by plane.
  const std::vector<int8_t> sides = occluder_sides(positions, indices, shaded, tol);
  std::vector<uint32_t> order;
  for (size_t t = 0; t < sides.size(); ++t)
    if (sides[t] == 0) order.push_back(static_cast<uint32_t>(t));
  always_ = static_cast<uint32_t>(order.size());
  std::vector<std::pair<OneSided, uint32_t>> one_sided;
  for (size_t t = 0; t < sides.size(); ++t) {
    if (sides[t] == 0) continue;
    OneSided o{Vec3(0), 0, sides[t]};
    triangle_plane(positions, indices, t, o.n, o.d);  // (not degenerate: it has a side)
    one_sided.push_back({o, static_cast<uint32_t>(t)});
  }
  std::sort(one_sided.begin(), one_sided.end(), [](const auto& x, const auto& y) {
    return std::tie(x.first.side, x.first.n.x, x.first.n.y, x.first.n.z, x.first.d) <
           std::tie(y.first.side, y.first.n.x, y.first.n.y, y.first.n.z, y.first.d);
  });
  for (const auto& [plane, t] : one_sided) one_sided_.push_back(plane), order.push_back(t);
  std::vector<float> corners;
  corners.reserve(indices.size() * 4);
  corners_host_.reserve(indices.size());
  for (uint32_t t : order)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = positions[indices[3 * t + k]];
      corners.insert(corners.end(), {p.x, p.y, p.z, 1.0f});
      corners_host_.push_back(p);
    }
  corners_ = std::make_unique<Buffer>(ctx, corners.size() * 4, false);
  corners_->upload(corners.data(), corners.size() * 4);
  views_ = std::make_unique<Buffer>(ctx, sizeof(ShadowView) * RELIGHT_CACHE_SLOTS * RELIGHT_MAX_VIEWS_PER_SLOT, true);

  VkDevice d = ctx.device();
  auto module = [&](const uint32_t* code, size_t bytes) {
    VkShaderModuleCreateInfo smi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    smi.codeSize = bytes;
    smi.pCode = code;
    VkShaderModule m;
    RELIGHT_VK(vkCreateShaderModule(d, &smi, nullptr, &m));
    return m;
  };
  vert_ = module(kShadowVertSpv, sizeof kShadowVertSpv);
  VkDescriptorSetLayoutBinding b[1] = {
      {SHADOW_BIND_VIEWS, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr}};
  VkDescriptorSetLayoutCreateInfo dli{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dli.bindingCount = 1;
  dli.pBindings = b;
  RELIGHT_VK(vkCreateDescriptorSetLayout(d, &dli, nullptr, &set_layout_));
  VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(ShadowPush)};
  VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pli.setLayoutCount = 1;
  pli.pSetLayouts = &set_layout_;
  pli.pushConstantRangeCount = 1;
  pli.pPushConstantRanges = &range;
  RELIGHT_VK(vkCreatePipelineLayout(d, &pli, nullptr, &layout_));

  // No fragment stage: the rasterizer writes the depth of shadow.vert's clip z.
  VkPipelineShaderStageCreateInfo stages[1] = {
      {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, vert_, "main", nullptr}};
  VkPipelineVertexInputStateCreateInfo vin{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  VkVertexInputBindingDescription vb{0, 16, VK_VERTEX_INPUT_RATE_VERTEX};
  VkVertexInputAttributeDescription va{SHADOW_BIND_CORNERS, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 0};
  vin.vertexBindingDescriptionCount = 1;
  vin.pVertexBindingDescriptions = &vb;
  vin.vertexAttributeDescriptionCount = 1;
  vin.pVertexAttributeDescriptions = &va;
  VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vp.viewportCount = 1;
  vp.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = VK_CULL_MODE_NONE;  // occluders are two-sided, as for shadow rays
  rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  rs.lineWidth = 1;
  VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  ds.depthTestEnable = VK_TRUE;
  ds.depthWriteEnable = VK_TRUE;
  ds.depthCompareOp = VK_COMPARE_OP_GREATER;  // reversed depth (shadow_common.glsl)
  VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  VkDynamicState dyn[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dy.dynamicStateCount = 2;
  dy.pDynamicStates = dyn;
  VkPipelineRenderingCreateInfoKHR pr{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO_KHR};
  pr.depthAttachmentFormat = VK_FORMAT_D32_SFLOAT;
  VkGraphicsPipelineCreateInfo gpi{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  gpi.pNext = &pr;
  gpi.stageCount = 1;
  gpi.pStages = stages;
  gpi.pVertexInputState = &vin;
  gpi.pInputAssemblyState = &ia;
  gpi.pViewportState = &vp;
  gpi.pRasterizationState = &rs;
  gpi.pMultisampleState = &ms;
  gpi.pDepthStencilState = &ds;
  gpi.pColorBlendState = &cb;
  gpi.pDynamicState = &dy;
  gpi.layout = layout_;
  RELIGHT_VK(vkCreateGraphicsPipelines(d, VK_NULL_HANDLE, 1, &gpi, nullptr, &pipeline_));

  VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1};
  VkDescriptorPoolCreateInfo dpi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  dpi.maxSets = 1;
  dpi.poolSizeCount = 1;
  dpi.pPoolSizes = &ps;
  RELIGHT_VK(vkCreateDescriptorPool(d, &dpi, nullptr, &pool_));
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool_;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &set_layout_;
  RELIGHT_VK(vkAllocateDescriptorSets(d, &ai, &set_));
  VkDescriptorBufferInfo info{views_->handle(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, set_, SHADOW_BIND_VIEWS, 0, 1,
                         VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, nullptr, &info, nullptr};
  vkUpdateDescriptorSets(d, 1, &w, 0, nullptr);
}

ShadowRaster::~ShadowRaster() {
  VkDevice d = ctx_.device();
  if (pool_) vkDestroyDescriptorPool(d, pool_, nullptr);
  ctx_.destroy_pipeline(pipeline_);
  if (layout_) vkDestroyPipelineLayout(d, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(d, set_layout_, nullptr);
  if (vert_) vkDestroyShaderModule(d, vert_, nullptr);
}

uint32_t cube_faces(Vec3 eye, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 d[3] = {a - eye, b - eye, c - eye};
  // Most triangles lie inside one face's frustum (a convex cone), clear of its planes.
  auto inside = [](const Vec3& p) -> int {
    const Vec3 q(std::fabs(p.x), std::fabs(p.y), std::fabs(p.z));
    const int axis = q.x >= q.y && q.x >= q.z ? 0 : q.y >= q.z ? 1 : 2;
    const float others = std::max(q[(axis + 1) % 3], q[(axis + 2) % 3]);
    if (!(q[axis] - others > 1e-4f * (q.x + q.y + q.z))) return -1;
    return 2 * axis + (p[axis] >= 0 ? 0 : 1);
  };
  const int f0 = inside(d[0]);
  if (f0 >= 0 && inside(d[1]) == f0 && inside(d[2]) == f0) return 1u << f0;
  uint32_t faces = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int f = 0; f < 2; ++f) {
      const float s = f == 0 ? 1.0f : -1.0f;
      // Face (axis, s) sees s d[axis] >= |d[u]|, |d[v]|: outside where every corner is beyond
      // one plane (the four sides, or behind the eye), by more than the margin.
      bool out[5] = {true, true, true, true, true};
      for (const Vec3& p : d) {
        const float m = s * p[axis], e = 1e-4f * (std::fabs(p[axis]) + std::fabs(p[u]) + std::fabs(p[v]));
        out[0] = out[0] && m - p[u] < -e, out[1] = out[1] && m + p[u] < -e;
        out[2] = out[2] && m - p[v] < -e, out[3] = out[3] && m + p[v] < -e;
        out[4] = out[4] && m < -e;
      }
      if (!(out[0] || out[1] || out[2] || out[3] || out[4])) faces |= 1u << (2 * axis + f);
    }
  }
  return faces;
}

bool view_may_cover(const ShadowView& v, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 eye = get3(v.eye), fwd = get3(v.forward), right = get3(v.right), up = get3(v.up);
  // The view sees |x|, |y| <= z (perspective: right and up divided by the half-field's tangent)
  // or <= half_size (orthographic), z >= 0.
  bool out[5] = {true, true, true, true, true};
  for (const Vec3& p : {a, b, c}) {
    const Vec3 d = p - eye;
    const float x = dot(d, right), y = dot(d, up), z = dot(d, fwd);
    const float w = v.half_size > 0 ? v.half_size : z;
    const float e = 1e-4f * (std::fabs(x) + std::fabs(y) + std::fabs(w));
    out[0] = out[0] && x > w + e, out[1] = out[1] && x < -w - e;
    out[2] = out[2] && y > w + e, out[3] = out[3] && y < -w - e;
    out[4] = out[4] && v.half_size <= 0 && z < -e;
  }
  return !(out[0] || out[1] || out[2] || out[3] || out[4]);
}

void TexelRect::add(const TexelRect& r) {
  if (r.empty()) return;
  if (empty()) {
    *this = r;
    return;
  }
  x0 = std::min(x0, r.x0), y0 = std::min(y0, r.y0), x1 = std::max(x1, r.x1), y1 = std::max(y1, r.y1);
}

TexelRect triangle_texels(const ShadowView& v, uint32_t size, Vec3 a, Vec3 b, Vec3 c) {
  const Vec3 eye = get3(v.eye), fwd = get3(v.forward), right = get3(v.right), up = get3(v.up);
  const bool ortho = v.half_size > 0;
  // The corners in the view's frame (x, y as shadow.vert's clip coordinates, z the depth),
  // a perspective view's clipped at z = near / 2 (at most four corners).
  Vec3 in[3], out[4];
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const Vec3 d = (k == 0 ? a : k == 1 ? b : c) - eye;
    in[k] = Vec3(dot(d, right), dot(d, up), dot(d, fwd));
  }
  if (ortho) {
    for (int k = 0; k < 3; ++k) out[n++] = in[k];
  } else {
    const float z_min = 0.5f * v.near_plane;
    for (int k = 0; k < 3; ++k) {
      const Vec3 &p = in[k], &q = in[(k + 1) % 3];
      if (p.z >= z_min) out[n++] = p;
      if ((p.z >= z_min) != (q.z >= z_min)) out[n++] = p + (q - p) * ((z_min - p.z) / (q.z - p.z));
    }
  }
  if (n == 0) return {};  // wholly behind the eye
  float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (int k = 0; k < n; ++k) {
    const float w = ortho ? v.half_size : out[k].z;
    const float f[2] = {out[k].x / w, out[k].y / w};
    for (int i = 0; i < 2; ++i) {
      // The viewport's mapping of normalized coordinates to texels.
      const float t = (f[i] * 0.5f + 0.5f) * float(size);
      lo[i] = std::min(lo[i], t), hi[i] = std::max(hi[i], t);
    }
  }
  if (!(std::isfinite(lo[0]) && std::isfinite(lo[1]) && std::isfinite(hi[0]) && std::isfinite(hi[1])))
    return TexelRect::whole(size);
  const float last = float(size) - 1;
  if (hi[0] < -1 || hi[1] < -1 || lo[0] > last + 2 || lo[1] > last + 2) return {};
  // A texel is written where its centre (i + 0.5) is covered; one more on every side.
  auto first = [&](float t) { return int(std::clamp(std::floor(t) - 1.0f, 0.0f, last)); };
  return {first(lo[0]), first(lo[1]), first(hi[0] + 2.0f), first(hi[1] + 2.0f)};
}

size_t ShadowRaster::record(VkCommandBuffer cmd, const DepthLayers& target, uint32_t view_first,
                            const GpuLight& light, const std::vector<ShadowView>& views,
                            std::vector<TexelRect>& footprint, size_t* rendered) const {
  // The one-sided triangles facing the shaded points away from the light, in runs (at most
  // kMaxRuns draws: past that, every one-sided triangle in one draw).
  const Vec3 pos = get3(light.position), towards = -get3(light.direction);
  const bool directional = light.type == LIGHT_DIRECTIONAL;
  std::vector<std::pair<uint32_t, uint32_t>> runs;  // [first, end) triangles
  constexpr size_t kMaxRuns = 64;
  for (uint32_t i = 0; i < one_sided_.size(); ++i) {
    const OneSided& o = one_sided_[i];
    // The light's side of the plane: strictly the points' side, and it shadows none of them.
    const float s = directional ? dot(o.n, towards) : dot(o.n, pos) - o.d;
    if (o.side > 0 ? s > (directional ? 0.0f : tol_) : s < (directional ? 0.0f : -tol_)) continue;
    const uint32_t t = always_ + i;
    if (!runs.empty() && runs.back().second == t)
      ++runs.back().second;
    else
      runs.push_back({t, t + 1});
  }
  if (runs.size() > kMaxRuns) runs = {{always_, always_ + static_cast<uint32_t>(one_sided_.size())}};
  if (always_ > 0) runs.insert(runs.begin(), {0u, always_});
  size_t drawn = 0;
  for (const auto& [first, end] : runs) drawn += end - first;
  const uint32_t slot = view_first / RELIGHT_MAX_VIEWS_PER_SLOT;
  const bool cube = target.layers() == 6 && !directional;
  // Each triangle only into the layers it may cover: of a cube (add_cube's faces around the
  // light) ~1.2 of six; of a single view, none where it lies outside (the rasterizer would clip
  // it whole either way).
  const bool per_layer =
      (cube || target.layers() == 1) && views.size() == target.layers() && slot < RELIGHT_CACHE_SLOTS;
  std::vector<uint8_t> layers;  // per triangle of the runs, in order: a bit per layer
  size_t kept = drawn;
  if (per_layer) {
    layers.reserve(drawn);
    kept = 0;
    for (const auto& [first, end] : runs)
      for (uint32_t t = first; t < end; ++t) {
        const Vec3 &a = corners_host_[3 * t], &b = corners_host_[3 * t + 1], &c = corners_host_[3 * t + 2];
        layers.push_back(static_cast<uint8_t>(cube ? cube_faces(pos, a, b, c) : view_may_cover(views[0], a, b, c)));
        kept += layers.back() != 0;
      }
  }
  // (A single view that sees every triangle keeps the plain draws: no index list to upload.)
  const bool indexed = per_layer && (cube || kept < drawn);
  // Per layer, the texels its triangles may write (every texel where they are not known per
  // layer) and, drawing indexed, the triangles' corner indices.
  std::vector<TexelRect> writes(target.layers(), per_layer ? TexelRect{} : TexelRect::whole(target.size()));
  std::vector<uint32_t> face[6];
  if (indexed)
    for (uint32_t f = 0; f < target.layers(); ++f) face[f].reserve(cube ? 3 * drawn / 4 : 3 * kept);
  if (per_layer) {
    size_t i = 0;
    for (const auto& [first, end] : runs)
      for (uint32_t t = first; t < end; ++t, ++i)
        for (uint32_t f = 0; f < target.layers(); ++f) {
          if (!(layers[i] >> f & 1u)) continue;
          writes[f].add(triangle_texels(views[f], target.size(), corners_host_[3 * t], corners_host_[3 * t + 1],
                                        corners_host_[3 * t + 2]));
          if (indexed) face[f].insert(face[f].end(), {3 * t, 3 * t + 1, 3 * t + 2});
        }
  }
  // What each layer's rendering clears: those texels and the ones its last rendering drew
  // (every texel of a new image).
  const bool known = footprint.size() == target.layers();
  std::vector<TexelRect> clears =
      known ? footprint : std::vector<TexelRect>(target.layers(), TexelRect::whole(target.size()));
  for (uint32_t f = 0; f < target.layers(); ++f) clears[f].add(writes[f]);
  footprint = writes;
  if (indexed) {
    size_t total = 0;
    for (const auto& f : face) total += f.size();
    std::unique_ptr<Buffer>& buffer = face_indices_[slot];
    if (!buffer || buffer->size() < std::max<size_t>(total, 1) * 4)
      buffer = std::make_unique<Buffer>(ctx_, std::max<size_t>(total, 1024) * 4 * 5 / 4, true);
    size_t offset = 0;
    for (const auto& f : face) {
      if (!f.empty()) buffer->upload(f.data(), f.size() * 4, offset * 4);
      offset += f.size();
    }
  }

  target.to_attachment(cmd, known);
  // Bound once: pipeline, descriptor, vertex, index and dynamic state outlive each rendering
  // (but the scissor: the layer's texels to write).
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &set_, 0, nullptr);
  const VkBuffer vertex_buffer = corners_->handle();
  const VkDeviceSize vertex_offset = 0;
  vkCmdBindVertexBuffers(cmd, 0, 1, &vertex_buffer, &vertex_offset);
  if (indexed) vkCmdBindIndexBuffer(cmd, face_indices_[slot]->handle(), 0, VK_INDEX_TYPE_UINT32);
  VkViewport viewport{0, 0, float(target.size()), float(target.size()), 0, 1};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  ShadowPush push{view_first, 0, 0, 0};
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof push, &push);
  // One rendering per layer that has texels to clear, its view's draws with firstInstance =
  // the layer: shadow.vert's view is view_first + gl_InstanceIndex. Each rendering covers the
  // whole layer and keeps its contents (load, store); the texels to clear are cleared inside it
  // (to the far plane) and the scissor keeps the draws to the texels `footprint` names. (A
  // render area over just those texels clears the same texels, but lavapipe 22.3 then makes a
  // framebuffer smaller than the image and re-creates the view's surface at every rendering:
  // docs/DESIGN.md, "lavapipe". The images are the same to the bit.)
  VkRenderingAttachmentInfoKHR depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO_KHR};
  depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
  depth.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  VkRenderingInfoKHR ri{VK_STRUCTURE_TYPE_RENDERING_INFO_KHR};
  ri.layerCount = 1;
  ri.pDepthAttachment = &depth;
  ri.renderArea = TexelRect::whole(target.size()).vk();
  VkClearAttachment far_plane{VK_IMAGE_ASPECT_DEPTH_BIT, 0, {}};
  far_plane.clearValue.depthStencil = {0.0f, 0};  // reversed: the far plane
  size_t index_offset = 0;
  for (uint32_t f = 0; f < target.layers(); ++f) {
    const size_t first_index = index_offset;  // face f's indices (indexed draws)
    index_offset += face[f].size();
    if (clears[f].empty()) continue;
    if (rendered) *rendered += clears[f].texels();
    depth.imageView = target.layer_view(f);
    ctx_.begin_rendering()(cmd, &ri);
    const VkClearRect clear{clears[f].vk(), 0, 1};
    vkCmdClearAttachments(cmd, 1, &far_plane, 1, &clear);
    if (writes[f].empty()) {
      // (only clearing what the last rendering drew)
    } else {
      const VkRect2D scissor = writes[f].vk();
      vkCmdSetScissor(cmd, 0, 1, &scissor);
      if (indexed) {
        if (!face[f].empty())
          vkCmdDrawIndexed(cmd, static_cast<uint32_t>(face[f].size()), 1, static_cast<uint32_t>(first_index), 0, f);
      } else {
        for (const auto& [first, end] : runs) vkCmdDraw(cmd, 3 * (end - first), 1, 3 * first, f);
      }
    }
    ctx_.end_rendering()(cmd);
  }
  target.to_shader_read(cmd);
  return drawn;
}

}  // namespace relight::gpu
