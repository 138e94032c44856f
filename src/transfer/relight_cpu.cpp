#include "transfer/relight_cpu.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstring>

#include "core/rng.h"
#include "scene/direct.h"
#include "transfer/coarse_grid.h"
#include "transfer/direct_lanes.h"
#include "transfer/probes.h"
#include "transfer/rows_common.h"
#include "transfer/rows_cpu.h"

namespace relight {

namespace {
using clock = std::chrono::steady_clock;
double since(clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); }

// Direct light from lights at each of n points: for each light li with dest[li] non-null,
// dest[li][k] = its light at pts[k] (sides[li] x sides[li] strata, averaged; rect lights on a
// jittered grid, light_stratum, shared with the GPU). Every light sample's unshadowed term
// first, then their shadow rays traced together (RayTracer's ray streams), then the per-light
// averages: the terms of direct_from_light / standin_from_light, added stratum by stratum, so a
// light's value is theirs to the bit. sum_lights() adds the lights in their order. In a
// progressive refine a rect light shades one pass of its strata (rect_pass_stratum, of
// steps[li]^2 passes); pass[li] > 0 blends it into the mean that dest[li] holds (refine_mean).
struct LightPasses {
  const std::vector<int>& sides;
  const std::vector<int>& steps;
  const std::vector<int>& pass;
  bool lanes = false;  // view points' terms through direct_lanes.h, where the CPU has AVX2
};
void direct_batch(const RayTracer& rt, const std::vector<Light>& lights, const LightPasses& plan, Vec3* const* dest,
                  const DirectPoints& in, size_t n, bool standin, uint64_t& rays) {
  const std::vector<int>& sides = plan.sides;
  // The buffers are the thread's, kept from call to call (a film row's points make thousands
  // of terms: growing them anew each call cost more than filling them).
  thread_local std::vector<ShadedLight> shaded;
  thread_local std::vector<Vec3> term;
  thread_local std::vector<int32_t> slot;  // the term's shadow ray, or -1
  thread_local std::vector<Ray> shadow;
  thread_local std::vector<uint8_t> blocked;
  shaded.resize(lights.size());
  // Light by light (each light's terms together, point by point, stratum by stratum): the
  // light's branches are the same for every point, and its shadow rays leave neighbouring points
  // together, which Embree's coherent streams trace faster than rays of alternating lights.
  thread_local std::vector<size_t> first;  // light li's first term
  first.assign(lights.size() + 1, 0);
  size_t terms = 0;
  for (size_t li = 0; li < lights.size(); ++li) {
    first[li] = terms;
    if (!dest[li] || sides[li] == 0) continue;
    shaded[li] = shaded_light(lights[li]);
    terms += n * size_t(sides[li] / plan.steps[li]) * (sides[li] / plan.steps[li]);
  }
  first[lights.size()] = terms;
  if (terms == 0) return;
  // Sized once and written by index: growing them term by term (push_back) cost a third of
  // this function (a capacity check and a store-forwarding stall on each 32-byte ray).
  if (term.size() < terms) term.resize(terms), slot.resize(terms), shadow.resize(terms);
  size_t rays_n = 0;
  // The points as DirectPoints, for the scalar text (copied from the view samples once a call).
  thread_local std::vector<DirectPoint> copied;
  const DirectPoint* packed_pts = in.pts;
  auto packed = [&] {
    if (!packed_pts) {
      copied.resize(n);
      for (size_t k = 0; k < n; ++k) copied[k] = in[k];
      packed_pts = copied.data();
    }
    return packed_pts;
  };
  for (uint32_t li = 0; li < lights.size(); ++li) {
    const int side = sides[li];
    if (!dest[li] || side == 0) continue;
    const ShadedLight& l = shaded[li];
    const bool shadows = lights[li].shadows;
    const uint32_t step = static_cast<uint32_t>(plan.steps[li]), pass = static_cast<uint32_t>(plan.pass[li]);
    const int strata = (side / plan.steps[li]) * (side / plan.steps[li]);
    size_t t = first[li];
    // At view points: eight points at a time (direct_lanes.h), the same bits.
    const LightLanes how{li, side, static_cast<int>(step), static_cast<int>(pass), shadows};
    if (plan.lanes && !standin && light_lanes(l, how, rt, in, n, &term[t], &slot[t], shadow.data(), rays_n)) continue;
    const DirectPoint* pts = packed();
    for (size_t k = 0; k < n; ++k)
      for (int s = 0; s < strata; ++s, ++t)
        light_term(l, how, rect_pass_stratum(static_cast<uint32_t>(s), static_cast<uint32_t>(side), step, pass), standin,
                   rt, pts[k], term[t], slot[t], shadow.data(), rays_n);
  }
  blocked.resize(rays_n);
  rt.occluded(shadow.data(), rays_n, blocked.data());
  rays += rays_n;
  for (size_t li = 0; li < lights.size(); ++li) {
    const int side = sides[li];
    if (!dest[li] || side == 0) continue;
    const int strata = (side / plan.steps[li]) * (side / plan.steps[li]);
    const uint32_t pass = static_cast<uint32_t>(plan.pass[li]);
    size_t t = first[li];
    // One stratum (a delta light): the loop's value, 0 + term / 1, without its inner loop and
    // refine test (the same bits; without it the Cornell box's direct light took 2-3 ms more a
    // frame of ~40, alternated three times, a reciprocal taken once a light did not recover it).
    if (strata == 1 && pass == 0) {
      for (size_t k = 0; k < n; ++k, ++t)
        dest[li][k] = Vec3(0) + (slot[t] >= 0 && blocked[slot[t]] ? Vec3(0) : term[t]);
      continue;
    }
    for (size_t k = 0; k < n; ++k) {
      Vec3 acc(0);
      for (int s = 0; s < strata; ++s, ++t) acc += slot[t] >= 0 && blocked[slot[t]] ? Vec3(0) : term[t];
      const Vec3 value = acc / static_cast<float>(strata);
      dest[li][k] = pass > 0 ? refine_mean(dest[li][k], value, pass) : value;
    }
  }
}

// out[k] = the sum over the lit lights, in their order, of src[li][k].
void sum_lights(const std::vector<int>& sides, const Vec3* const* src, size_t n, Vec3* out) {
  for (size_t k = 0; k < n; ++k) {
    Vec3 sum(0);
    for (size_t li = 0; li < sides.size(); ++li)
      if (sides[li] > 0) sum += src[li][k];
    out[k] = sum;
  }
}

// Whether two lights shade alike (compared as their bytes: a -0 for a 0 only shades again).
bool same_light(const ShadedLight& a, const ShadedLight& b) {
  static_assert(sizeof(ShadedLight) == 18 * sizeof(float), "ShadedLight compared as its bytes: no padding");
  return std::memcmp(&a, &b, sizeof a) == 0;
}

std::atomic<uint64_t> next_relighter_id{1};
}  // namespace

CpuRelighter::CpuRelighter(const RayTracer& rt, const Transfer& transfer)
    : rt_(rt),
      t_(transfer),
      id_(next_relighter_id++),
      haar_(transfer.gather.nodes),
      aovs_(first_hit_image(transfer.view)),
      points_{shading_points(transfer.view, ShadingRate::Sample), shading_points(transfer.view, ShadingRate::Pixel)},
      // (At most twice the rows' bytes: tiles that share few indices take more and gain nothing.)
      f_tiles_(make_f_tiles(transfer.F, size_t(transfer.view.width), size_t(transfer.view.height), SIZE_MAX,
                            transfer.f_grid ? size_t(transfer.f_grid->grid) : 1, false, 2 * transfer.F.bytes())) {}

CpuRelighter::LightPlan CpuRelighter::plan(const std::vector<Light>& lights, const RelightOptions& o,
                                           CpuLightCache* cache) const {
  LightPlan p;
  p.sides.resize(lights.size());
  p.shade.assign(lights.size(), 1);
  p.slot.assign(lights.size(), nullptr);
  p.steps.assign(lights.size(), 1);
  p.pass.assign(lights.size(), 0);
  for (size_t li = 0; li < lights.size(); ++li)
    p.sides[li] = !lights[li].enabled ? 0 : lights[li].type == Light::Type::Rect ? rect_side(o.rect_samples) : 1;
  if (!cache) return p;
  if (cache->owner_ != id_ || cache->rate_ != o.shading_rate || cache->rect_samples_ != o.rect_samples) {
    cache->clear();
    cache->owner_ = id_, cache->rate_ = o.shading_rate, cache->rect_samples_ = o.rect_samples;
  }
  const ShadingPoints& sp = points(o.shading_rate);
  // A progressive refine's next pass: in a frame where no cached light changed, the first rect
  // light with passes left, alone (as on the GPU path).
  size_t next_pass = SIZE_MAX;
  bool changed = false;
  for (size_t li = 0; li < std::min(lights.size(), CpuLightCache::kSlots); ++li) {
    if (p.sides[li] == 0) continue;  // (a disabled light's slot is kept for when it returns)
    CpuLightCache::Slot& s = cache->slots_[li];
    p.slot[li] = &s;
    const ShadedLight l = shaded_light(lights[li]);
    // A rect light in a progressive refine shades its passes frame by frame, into its slot.
    const int step = lights[li].type == Light::Type::Rect ? rect_pass_step(o.rect_samples, o.rect_pass_samples) : 1;
    p.steps[li] = step;
    if (s.valid && s.shadows == lights[li].shadows && same_light(s.light, l) && s.step == step &&
        s.view.size() == sp.size() && s.gather.size() == t_.gather.samples.size()) {
      p.shade[li] = 0;
      if (s.passes < step * step && next_pass == SIZE_MAX) next_pass = li;
      continue;
    }
    changed = true;
    s.valid = false;  // (until the frame has written it)
    s.passes = 1, s.step = step;
    s.light = l, s.shadows = lights[li].shadows;
    s.view.resize(sp.size());  // (the chain ends are shading points after the primary ones)
    s.gather.resize(t_.gather.samples.size());
  }
  if (!changed && next_pass != SIZE_MAX) {
    CpuLightCache::Slot& s = *p.slot[next_pass];
    p.shade[next_pass] = 1;
    p.pass[next_pass] = s.passes++;  // (blended into the mean the slot holds)
    s.valid = false;
  }
  for (size_t li = 0; li < lights.size(); ++li)
    if (p.slot[li]) p.refining |= p.slot[li]->passes < p.steps[li] * p.steps[li];
  return p;
}

void CpuRelighter::LightPlan::place(size_t n, std::vector<Vec3> CpuLightCache::Slot::*values, size_t offset,
                                    std::vector<Vec3>& scratch, Vec3** src, Vec3** dest) const {
  size_t scratched = 0;
  for (size_t li = 0; li < sides.size(); ++li) scratched += sides[li] > 0 && !slot[li];
  scratch.resize(scratched * n);
  for (size_t li = 0, u = 0; li < sides.size(); ++li) {
    src[li] = dest[li] = nullptr;
    if (sides[li] == 0) continue;
    src[li] = slot[li] ? (slot[li]->*values).data() + offset : scratch.data() + n * u++;
    if (shade[li]) dest[li] = src[li];
  }
}

std::vector<Vec3> CpuRelighter::gather_direct(const std::vector<Light>& lights, const RelightOptions& o,
                                              uint64_t& rays) const {
  return gather_direct_planned(lights, plan(lights, o, nullptr), rays);
}

std::vector<Vec3> CpuRelighter::gather_direct_planned(const std::vector<Light>& lights, const LightPlan& plan,
                                                      uint64_t& rays) const {
  const auto& gs = t_.gather.samples;
  const size_t L = lights.size();
  std::vector<Vec3> D(gs.size());
  std::atomic<uint64_t> total{0};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, gs.size(), 256), [&](const auto& r) {
    uint64_t local = 0;
    const size_t n = r.size();
    std::vector<DirectPoint> pts;
    pts.reserve(n);
    for (size_t g = r.begin(); g != r.end(); ++g) {
      const GatherSample& s = gs[g];
      Vec3 face = rt_.scene().face_normal(s.prim);
      Vec3 ng = dot(face, s.n) < 0 ? -face : face;
      pts.push_back({s.p, ng, s.n, s.n, s.brdf, gather_point_id(g)});
    }
    // Each light's values: in its cache slot, else in the block's scratch.
    std::vector<Vec3> scratch;
    std::vector<Vec3*> dest(L), src(L);
    plan.place(n, &CpuLightCache::Slot::gather, r.begin(), scratch, src.data(), dest.data());
    direct_batch(rt_, lights, {plan.sides, plan.steps, plan.pass}, dest.data(), {pts.data()}, n, true, local);
    sum_lights(plan.sides, src.data(), n, &D[r.begin()]);
    total += local;
  });
  rays += total;
  return D;
}

std::vector<float> CpuRelighter::haar3(const std::vector<Vec3>& D) const {
  const size_t N = D.size();
  std::vector<float> in(N), out(3 * N), scratch;
  for (int c = 0; c < 3; ++c) {
    for (size_t g = 0; g < N; ++g) in[g] = D[g][c];
    haar_.forward(in.data(), &out[c * N], scratch);
  }
  return out;
}


std::vector<Vec3> CpuRelighter::multibounce(const std::vector<Vec3>& D) const {
  const std::vector<Coef4> H = interleave_rgb(haar3(D));
  std::vector<Vec3> Dp = D;
  const RowSet& M = t_.M;
  std::vector<Vec3> row_value(M.rows());
  multiply_rows_cpu(M, H, row_value.data());
  for (size_t r = 0; r < M.rows(); ++r) Dp[M.info[r].target] += row_value[r];
  return Dp;
}

std::vector<float> CpuRelighter::apply_f_rows(const std::vector<Vec3>& Dp) const {
  std::vector<float> H = haar3(Dp);
  const RowSet& F = t_.F;
  std::vector<float> out(F.rows());
  tbb::parallel_for(size_t(0), F.rows(), [&](size_t r) {
    float acc = 0;
    const uint64_t step = F.info[r].channels == 1 ? 1 : 2;
    for (uint64_t w = F.wbegin[r]; w < F.wbegin[r + 1]; w += step) {
      acc += row_scalar(F.words[w]) * H[row_index(F.words[w])];
    }
    out[r] = acc;
  });
  return out;
}

namespace {
// Per target of `rows` (`targets` of them), the sum of its rows' values against H (rows in
// target order, summed in row order: deterministic).
std::vector<Vec3> multiply_rows(const RowSet& F, const std::vector<Coef4>& H, size_t targets) {
  std::vector<Vec3> row_value(F.rows());
  multiply_rows_cpu(F, H, row_value.data());
  std::vector<Vec3> out(targets, Vec3(0));
  for (size_t r = 0; r < F.rows(); ++r) out[F.info[r].target] += row_value[r];
  return out;
}
}  // namespace

std::vector<Vec3> CpuRelighter::indirect(const std::vector<Vec3>& Dp) const {
  const std::vector<Coef4> H = interleave_rgb(haar3(Dp));
  const int W = t_.view.width, Hh = t_.view.height;
  // A pixel may have two rows (diffuse + RGB): their sum.
  std::vector<Vec3> pixel;
  if (f_tiled()) {
    pixel.assign(static_cast<size_t>(W) * Hh, Vec3(0));
    multiply_f_tiles_cpu(f_tiles_, H, pixel.data());
  } else {
    pixel = multiply_rows(t_.F, H, static_cast<size_t>(W) * Hh);
  }
  // F cut at render time: this frame's truncation bias, measured at the probes, divided out.
  if (t_.f_probes) {
    const TruncationProbes& p = *t_.f_probes;
    const std::vector<Vec3> ratios = probe_ratios(p, multiply_rows(p.rows, H, p.rows.rows()), pixel);
    scale_by_probe_ratios(ratios, W, Hh, pixel.data());
  }
  // A coarse-grid level's rows are the cells' corners: every pixel from them (clamped first).
  if (t_.f_grid) return upsample(*t_.f_grid, pixel);
  return pixel;
}

Image CpuRelighter::render(const std::vector<Light>& lights, const RelightOptions& o, RelightStats* stats,
                           CpuLightCache* cache) const {
  RelightStats st;
  const ViewSamples& vs = t_.view;
  const int W = vs.width, H = vs.height, S = vs.spp;
  const LightPlan lp = plan(lights, o, cache);
  // A frame this relighter made, given back to the cache, holds its AOVs and coverage (A)
  // already: R, G, B, direct and indirect are all written below.
  Image img;
  if (cache && cache->spare_owner_ == id_ && cache->spare_.width == aovs_.width &&
      cache->spare_.height == aovs_.height && cache->spare_.channels == aovs_.channels &&
      cache->spare_.data.size() == aovs_.data.size())
    img = std::move(cache->spare_);
  else
    img = aovs_;
  if (cache) cache->spare_ = {}, cache->spare_owner_ = 0;
  const size_t L = lights.size();
  for (size_t li = 0; li < L; ++li)
    if (lp.sides[li] > 0) ++(lp.shade[li] ? st.lights_shaded : st.lights_cached);

  // 1. Direct light at the shaded points (view samples or one per pixel and surface),
  // averaged per pixel.
  auto t0 = clock::now();
  std::atomic<uint64_t> rays{0};
  const ShadingPoints& sp = points(o.shading_rate);
  // The chains' ends' direct light is the pixel's indirect (added in 4).
  std::vector<Vec3> chained(vs.chains() ? static_cast<size_t>(W) * H : 0, Vec3(0));
  tbb::parallel_for(0, H, [&](int y) {
    uint64_t local = 0;
    // The row's points (its pixels' primary points, then their chains' ends), shaded together.
    const size_t row0 = static_cast<size_t>(y) * W, row1 = row0 + W;
    const uint32_t p0 = sp.first[row0], p1 = sp.first[row1], c0 = sp.chain_first[row0], c1 = sp.chain_first[row1];
    const size_t np = p1 - p0, n = np + (c1 - c0);
    // (Read in place: the lanes read the view samples, the scalar text a copy direct_batch makes.)
    const DirectPoints primary{nullptr, vs.samples.data(), sp.sample.data() + p0},
        chain{nullptr, vs.samples.data(), sp.sample.data() + c0};
    // Each light's values at the row's points and at its chain ends (apart in a cache slot: the
    // chain ends follow every primary point): in its cache slot, else in the row's scratch.
    std::vector<Vec3> scratch, chain_scratch;
    std::vector<Vec3*> dest(2 * L), src(2 * L);  // [0, L): points; [L, 2L): chain ends
    lp.place(np, &CpuLightCache::Slot::view, p0, scratch, src.data(), dest.data());
    lp.place(n - np, &CpuLightCache::Slot::view, c0, chain_scratch, src.data() + L, dest.data() + L);
    direct_batch(rt_, lights, {lp.sides, lp.steps, lp.pass, o.direct_lanes}, dest.data(), primary, np, false, local);
    if (c1 > c0) direct_batch(rt_, lights, {lp.sides, lp.steps, lp.pass, o.direct_lanes}, dest.data() + L, chain, n - np, false, local);
    std::vector<Vec3> radiance(n);
    sum_lights(lp.sides, src.data(), np, radiance.data());
    sum_lights(lp.sides, src.data() + L, n - np, radiance.data() + np);
    auto shade = [&](uint32_t begin, uint32_t end) {
      Vec3 sum(0);
      for (uint32_t k = begin; k < end; ++k) {
        const size_t at = k < p1 ? k - p0 : (p1 - p0) + (k - c0);
        sum += radiance[at] * sp.weight[k];
      }
      for (int c = 0; c < 3; ++c) sum[c] /= static_cast<float>(S);  // (per channel: the former sums to the bit)
      return sum;
    };
    for (int x = 0; x < W; ++x) {
      const size_t px = static_cast<size_t>(y) * W + x;
      const Vec3 direct = shade(sp.first[px], sp.first[px + 1]);
      if (!chained.empty()) chained[px] = shade(sp.chain_first[px], sp.chain_first[px + 1]);
      float* p = &img.at(x, y, 0);
      for (int c = 0; c < 3; ++c) p[4 + c] = direct[c];
    }
    rays += local;
  });
  st.seconds_direct_view = since(t0);

  // 2. Direct light at gather samples.
  t0 = clock::now();
  uint64_t grays = 0;
  std::vector<Vec3> D = gather_direct_planned(lights, lp, grays);
  // Every slot this frame shaded now holds its light.
  for (size_t li = 0; li < L; ++li)
    if (lp.slot[li]) lp.slot[li]->valid = true;
  st.seconds_direct_gather = since(t0);
  st.shadow_rays = rays + grays;

  // 3. D' = D + M D.
  t0 = clock::now();
  std::vector<Vec3> Dp = o.multibounce ? multibounce(D) : D;
  st.seconds_m = since(t0);

  // 4. Indirect = multiplier * F Haar(D'); composite.
  t0 = clock::now();
  std::vector<Vec3> ind = indirect(Dp);
  st.seconds_f = since(t0);
  t0 = clock::now();
  const float exposure = std::exp2(o.exposure);
  // Per film row in parallel; the statistics summed over the rows in order afterwards.
  struct RowStats {
    size_t negative_pixels = 0;
    double negative_energy = 0, indirect_energy = 0;
  };
  std::vector<RowStats> row_stats(static_cast<size_t>(H));
  tbb::parallel_for(0, H, [&](int y) {
    RowStats& rs = row_stats[static_cast<size_t>(y)];
    for (int i = y * W; i < (y + 1) * W; ++i) {
      float* p = &img.data[static_cast<size_t>(i) * img.nc()];
      Vec3 v = ind[i];
      if (!chained.empty()) v += chained[i];
      float lum = luminance(v);
      bool negative = v.x < 0 || v.y < 0 || v.z < 0;
      if (negative) {
        ++rs.negative_pixels;
        rs.negative_energy += std::min(0.0f, lum) * -1.0;
        v = vmax(v, Vec3(0));
      }
      rs.indirect_energy += luminance(v);
      for (int c = 0; c < 3; ++c) {
        p[4 + c] *= exposure;
        p[7 + c] = v[c] * exposure;
        p[c] = p[4 + c] + p[7 + c];
      }
    }
  });
  for (const RowStats& rs : row_stats) {
    st.negative_pixels += rs.negative_pixels;
    st.negative_energy += rs.negative_energy;
    st.indirect_energy += rs.indirect_energy;
  }
  st.seconds_composite = since(t0);
  st.refining = lp.refining;
  if (stats) *stats = st;
  return img;
}

}  // namespace relight
