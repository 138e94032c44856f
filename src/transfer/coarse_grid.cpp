#include "transfer/coarse_grid.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "scene/shading_common.h"
#include "transfer/half.h"
#include "transfer/rows_common.h"

namespace relight {

namespace {

// A pixel's surface as the upsampling compares it: the mean of its non-background view
// samples' positions and shading normals, and its directional albedo towards the camera.
struct Guide {
  bool valid = false;
  Vec3 p, n, albedo;
  float depth = 0;
};

Guide pixel_guide(const ViewSamples& vs, size_t px) {
  Guide g;
  int n = 0;
  for (int s = 0; s < vs.spp; ++s) {
    const ViewSample& v = vs.samples[px * vs.spp + s];
    if (v.background()) continue;
    g.p += v.p, g.n += v.ns, g.depth += v.depth;
    g.albedo += directional_albedo(v.surface_brdf(), std::max(0.0f, dot(v.ns, v.wo)));
    ++n;
  }
  if (n == 0) return g;
  g.valid = true;
  g.p = g.p / float(n), g.depth /= float(n), g.albedo = g.albedo / float(n);
  const float len = length(g.n);
  g.n = len > 0 ? g.n / len : Vec3(0, 0, 1);
  return g;
}

// How alike two pixels' surfaces are, in (0, 1]: the distance of `p`'s position from `s`'s
// tangent plane against 1 % of its depth (a depth edge or a step), their normals, and their
// albedos per channel (so a material edge does not mix: demodulation handles what differs
// within a material, a texture's shades).
float similarity(const Guide& p, const Guide& s) {
  const float plane = std::fabs(dot(s.n, p.p - s.p)) / std::max(1e-6f, 0.01f * std::fabs(p.depth));
  const float normal = std::pow(std::max(0.0f, dot(p.n, s.n)), 8.0f);
  float albedo = 1;
  for (int c = 0; c < 3; ++c)
    albedo *= (std::min(p.albedo[c], s.albedo[c]) + 0.02f) / (std::max(p.albedo[c], s.albedo[c]) + 0.02f);
  return std::exp(-plane * plane) * normal * albedo;
}

uint32_t pack_half2(float a, float b) { return uint32_t(float_to_half(a)) | uint32_t(float_to_half(b)) << 16; }

}  // namespace

CoarseGrid make_coarse_grid(const ViewSamples& vs, const RowSet& F, int g) {
  if (g < 2 || g > kMaxCoarseGrid)
    throw Error("coarse grid: cells of " + std::to_string(g) + " pixels (expected 2-" + std::to_string(kMaxCoarseGrid) + ")");
  CoarseGrid out;
  out.grid = g, out.width = vs.width, out.height = vs.height;
  const int W = vs.width, H = vs.height;
  const size_t pixels = size_t(W) * H;
  const std::vector<uint32_t> first = F.target_first(pixels, "coarse grid");
  auto has_rows = [&](size_t p) { return first[p + 1] > first[p]; };
  std::vector<Guide> guide(pixels);
  tbb::parallel_for(size_t(0), pixels, [&](size_t p) { guide[p] = pixel_guide(vs, p); });
  const int CX = out.cells_x(), CY = out.cells_y();
  out.source.assign(size_t(CX) * CY, UINT32_MAX);
  for (int cy = 0; cy < CY; ++cy)
    for (int cx = 0; cx < CX; ++cx)
      for (int y = cy * g; y < std::min(H, cy * g + g) && out.source[size_t(cy) * CX + cx] == UINT32_MAX; ++y)
        for (int x = cx * g; x < std::min(W, cx * g + g); ++x)
          if (has_rows(size_t(y) * W + x) && guide[size_t(y) * W + x].valid) {
            out.source[size_t(cy) * CX + cx] = uint32_t(y * W + x);
            break;
          }
  out.entries.resize(pixels);
  tbb::parallel_for(0, H, [&](int y) {
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      UpsampleEntry& e = out.entries[p];
      const Guide& gp = guide[p];
      e.albedo_rg = pack_half2(gp.albedo.x, gp.albedo.y), e.albedo_b = pack_half2(gp.albedo.z, 0);
      if (!gp.valid) continue;  // no indirect light: weights 0
      struct Candidate {
        uint32_t corner;
        float tent, alike, d2;
      };
      std::array<Candidate, 9> cand;
      int n = 0;
      const int cx = x / g, cy = y / g;
      for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) {
          const int ax = cx + i, ay = cy + j;
          if (ax < 0 || ay < 0 || ax >= CX || ay >= CY) continue;
          const uint32_t s = out.source[size_t(ay) * CX + ax];
          if (s == UINT32_MAX) continue;
          const float dx = float(x - int(s % W)) / g, dy = float(y - int(s / W)) / g;
          cand[n++] = {out.corner(ax, ay), std::max(0.0f, 1 - std::fabs(dx)) * std::max(0.0f, 1 - std::fabs(dy)),
                       similarity(gp, guide[s]), dx * dx + dy * dy};
        }
      // Weights: tent x alike; where no corner within the tent is alike (a thin object, a
      // pixel cut off from its neighbours' surfaces), the most alike of the nine, nearest first.
      std::array<std::pair<float, uint32_t>, 9> w;
      float total = 0;
      for (int k = 0; k < n; ++k) w[k] = {cand[k].tent * cand[k].alike, cand[k].corner}, total += w[k].first;
      if (!(total > 1e-3f)) {
        int best = -1;
        for (int k = 0; k < n; ++k)
          if (best < 0 || cand[k].alike > cand[best].alike ||
              (cand[k].alike == cand[best].alike && cand[k].d2 < cand[best].d2))
            best = k;
        for (int k = 0; k < n; ++k) w[k] = {k == best ? 1.0f : 0.0f, cand[k].corner};
        total = best >= 0 ? 1.0f : 0.0f;
      }
      if (!(total > 0)) continue;
      std::sort(w.begin(), w.begin() + n, [](const auto& a, const auto& b) { return a.first > b.first; });
      const int keep = std::min(n, 4);
      float kept = 0;
      for (int k = 0; k < keep; ++k) kept += w[k].first;
      // Unorm8 weights summing to 255; the largest takes the rounding.
      int bytes[4] = {0, 0, 0, 0}, sum = 0;
      for (int k = 1; k < keep; ++k) sum += bytes[k] = int(std::lround(255.0f * w[k].first / kept));
      bytes[0] = 255 - sum;
      for (int k = 0; k < 4; ++k) {
        e.from[k] = k < keep ? w[k].second : w[0].second;
        e.weights |= uint32_t(std::clamp(bytes[k], 0, 255)) << (8 * k);
      }
    }
  });
  return out;
}

RowSet coarse_rows(const RowSet& F, const CoarseGrid& grid) {
  const size_t pixels = size_t(grid.width) * grid.height;
  const std::vector<uint32_t> first = F.target_first(pixels, "coarse grid");
  RowSet out;
  const int CX = grid.cells_x(), CY = grid.cells_y();
  for (int cy = 0; cy < CY; ++cy)
    for (int cx = 0; cx < CX; ++cx) {
      const uint32_t s = grid.source[size_t(cy) * CX + cx];
      if (s == UINT32_MAX) continue;
      const UpsampleEntry& e = grid.entries[s];
      const Vec3 albedo = upsample_albedo(e.albedo_rg, e.albedo_b);
      for (uint32_t r = first[s]; r < first[s + 1]; ++r) {
        out.append(F, r);
        RowInfo& ri = out.info.back();
        ri.target = grid.corner(cx, cy);
        for (int c = 0; c < 3; ++c) ri.multiplier[c] = albedo[c] > 1e-4f ? ri.multiplier[c] / albedo[c] : 0.0f;
      }
    }
  return out;
}

std::vector<Vec3> upsample(const CoarseGrid& grid, const std::vector<Vec3>& corner) {
  std::vector<Vec3> out(grid.entries.size(), Vec3(0));
  tbb::parallel_for(size_t(0), grid.entries.size(), [&](size_t p) {
    const UpsampleEntry& e = grid.entries[p];
    if (e.weights == 0) return;
    Vec3 acc(0);
    for (uint32_t k = 0; k < 4; ++k) acc += vmax(corner[e.from[k]], Vec3(0)) * upsample_weight(e.weights, k);
    out[p] = acc * upsample_albedo(e.albedo_rg, e.albedo_b);
  });
  return out;
}

}  // namespace relight
