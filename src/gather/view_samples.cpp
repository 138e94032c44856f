#include "gather/view_samples.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/fileio.h"
#include "core/rng.h"
#include "scene/camera.h"

namespace relight {

namespace {
constexpr char kMagic[8] = {'R', 'L', 'V', 'I', 'E', 'W', 0, 0};
constexpr uint32_t kVersion = 3;  // 2: ViewSample has surface_alpha; 3: specular chains
}  // namespace

size_t ViewSamples::background_count() const {
  size_t n = 0;
  for (size_t i = 0; i < primaries(); ++i) n += samples[i].background();
  return n;
}

std::vector<uint32_t> ViewSamples::chain_pixels() const {
  const size_t P = primaries();
  std::vector<uint32_t> pixel(chains());
  for (size_t k = 0; k < chains(); ++k) {
    const uint32_t src = chain_source[k];
    pixel[k] = src < P ? static_cast<uint32_t>(src / spp) : pixel[src - P];
  }
  return pixel;
}

ViewSamples::ChainIndex ViewSamples::chains_by_pixel() const {
  const std::vector<uint32_t> pixel = chain_pixels();
  ChainIndex ix;
  ix.first.assign(static_cast<size_t>(width) * height + 1, 0);
  ix.end.resize(pixel.size());
  for (uint32_t q : pixel) ++ix.first[q + 1];
  for (size_t q = 0; q + 1 < ix.first.size(); ++q) ix.first[q + 1] += ix.first[q];
  std::vector<uint32_t> at(ix.first.begin(), ix.first.end() - 1);
  for (size_t k = 0; k < pixel.size(); ++k) ix.end[at[pixel[k]]++] = static_cast<uint32_t>(primaries() + k);
  return ix;
}

std::vector<uint8_t> ViewSamples::continued() const {
  std::vector<uint8_t> c(samples.size(), 0);
  for (uint32_t src : chain_source) c[src] = 1;
  return c;
}

void ViewSamples::check_chains(const std::string& file) const {
  const size_t P = primaries();
  if (samples.size() != P + chains() + dense())
    fail(file, "view samples", std::to_string(samples.size()) + " samples for " + std::to_string(P) +
                                   " primary ones, " + std::to_string(chains()) + " chain ends and " +
                                   std::to_string(dense()) + " dense ones");
  const size_t pixels = static_cast<size_t>(width) * height;
  for (size_t k = 0; k < dense(); ++k)
    if (dense_pixel[k] >= pixels || (k > 0 && dense_pixel[k] < dense_pixel[k - 1]))
      fail(file, "view samples", "dense sample " + std::to_string(k) + "'s pixel " + std::to_string(dense_pixel[k]) +
                                     " is outside the film or out of order");
  for (size_t k = 0; k < chains(); ++k) {
    const uint32_t src = chain_source[k];
    if (src >= P + k || samples[src].background() || samples[P + k].background())
      fail(file, "view samples", "chain end " + std::to_string(k) + " continues sample " + std::to_string(src) +
                                     ", which is not an earlier surface sample");
  }
}

ShadingPoints shading_points(const ViewSamples& vs, ShadingRate rate) {
  ShadingPoints sp;
  const size_t pixels = static_cast<size_t>(vs.width) * vs.height, S = static_cast<size_t>(vs.spp);
  sp.first.assign(pixels + 1, 0);
  sp.chain_first.assign(pixels + 1, 0);
  sp.sample.reserve(rate == ShadingRate::Pixel ? pixels : vs.samples.size());
  sp.weight.reserve(sp.sample.capacity());
  sp.surface_first.reserve(pixels + 1);
  std::vector<uint32_t> prims;  // the pixel's triangles, in the order they first appear
  // One pixel's points from its samples `ids` (in order), each standing for `w` sub-samples: by
  // triangle, as above.
  auto add_pixel = [&](const uint32_t* ids, size_t n, float w) {
    prims.clear();
    for (size_t s = 0; s < n; ++s) {
      const uint32_t prim = vs.samples[ids[s]].prim;
      if (prim != UINT32_MAX && std::find(prims.begin(), prims.end(), prim) == prims.end()) prims.push_back(prim);
    }
    for (uint32_t prim : prims) {
      sp.surface_first.push_back(static_cast<uint32_t>(sp.sample.size()));
      for (size_t s = 0; s < n; ++s) {
        if (vs.samples[ids[s]].prim != prim) continue;
        if (rate == ShadingRate::Pixel && sp.surface_first.back() < sp.sample.size()) {
          sp.weight.back() += w;  // the surface's point: its first sub-sample
        } else {
          sp.sample.push_back(ids[s]);
          sp.weight.push_back(w);
        }
      }
    }
  };
  std::vector<uint32_t> ids(S);
  const size_t dense0 = vs.primaries() + vs.chains();
  size_t d = 0;  // the next dense sample
  for (size_t p = 0; p < pixels; ++p) {
    sp.first[p] = static_cast<uint32_t>(sp.sample.size());
    size_t d_end = d;
    while (d_end < vs.dense() && vs.dense_pixel[d_end] == p) ++d_end;
    if (rate == ShadingRate::Sample && d_end > d) {
      std::vector<uint32_t> dense_ids(d_end - d);
      for (size_t k = d; k < d_end; ++k) dense_ids[k - d] = static_cast<uint32_t>(dense0 + k);
      add_pixel(dense_ids.data(), dense_ids.size(), static_cast<float>(S) / static_cast<float>(d_end - d));
    } else {
      for (size_t s = 0; s < S; ++s) ids[s] = static_cast<uint32_t>(p * S + s);
      add_pixel(ids.data(), S, 1.0f);
    }
    d = d_end;
  }
  sp.first[pixels] = static_cast<uint32_t>(sp.sample.size());
  // The chains' ends, by pixel (in their order within a pixel).
  const ViewSamples::ChainIndex chains = vs.chains_by_pixel();
  for (size_t p = 0; p < pixels; ++p) {
    sp.chain_first[p] = static_cast<uint32_t>(sp.sample.size());
    add_pixel(chains.end.data() + chains.first[p], chains.first[p + 1] - chains.first[p], 1.0f);
  }
  sp.chain_first[pixels] = static_cast<uint32_t>(sp.sample.size());
  sp.surface_first.push_back(static_cast<uint32_t>(sp.sample.size()));
  return sp;
}

// Specular anti-aliasing by a filtered lobe (after Kaplanyan et al. 2016, "Filtering distributions
// of normals for shading antialiasing"): the sub-samples of one pixel on one material reflect the
// eye into a spread of mirror directions r = 2 (n.wo) n - wo (a curved surface's normals, and on
// any surface the pixel's own footprint), and a lobe narrower than that spread makes the highlight
// of a small light fall between them, all or nothing. Each such sub-sample's GGX alpha is widened
// to alpha'^2 = min(1, alpha^2 + (1 - |mean r|) / 2): for small angles 1 - |mean r| is the mirror
// directions' variance per axis, the half vector (towards a light far from the pixel) moves half
// as far, so its slope variance per axis is (1 - |mean r|) / 4, and a GGX lobe of alpha has slope
// variance alpha^2 / 2: the widened lobe is the lobe convolved with the pixel's half vectors.
// A rough lobe hardly changes; the mirror directions are the fixed view's, so this is made once.
namespace {
// `footprint`: the share of the pixel's spread each sample stands for (1 for the primary
// sub-samples: the lobe convolved with the whole pixel's half vectors; 1/n for a pixel's n dense
// samples, each standing for its own part of the pixel).
void filter_lobes(ViewSample* px, const std::vector<uint32_t>& material, float footprint = 1) {
  const size_t S = material.size();
  for (size_t s = 0; s < S; ++s) {
    if (material[s] == UINT32_MAX || !px[s].brdf().has_specular()) continue;
    Vec3 sum(0);
    int count = 0;
    for (size_t k = 0; k < S; ++k)
      if (material[k] == material[s]) sum += px[k].ns * (2 * dot(px[k].ns, px[k].wo)) - px[k].wo, ++count;
    if (count < 2) continue;
    const float spread = footprint * std::max(0.0f, 1 - length(sum) / count);
    if (spread <= 0) continue;
    px[s].alpha = std::sqrt(std::min(1.0f, px[s].alpha * px[s].alpha + 0.5f * spread));
  }
}
}  // namespace

namespace {
// The chains of one row's primary samples (make_view_samples): ends in order, each with its
// source: a primary's index, or kRowLocal + the index of an earlier end of the same row.
constexpr uint32_t kRowLocal = 0x80000000u;
struct RowChains {
  std::vector<ViewSample> ends;
  std::vector<uint32_t> source;
  std::vector<ViewSample> dense;      // the row's dense samples (ViewSamples::dense_pixel)
  std::vector<uint32_t> dense_pixel;
};

// The view sample of a surface point seen along -wo, at `depth` along the camera's axis.
ViewSample surface_sample(const Scene& scene, const SurfacePoint& sp, const Vec3& wo, float depth) {
  const Brdf b = make_brdf(scene, sp.material, sp.uv);
  ViewSample v;
  v.p = sp.p;
  v.ng = sp.ng;
  v.ns = sp.ns;
  v.wo = wo;
  v.diffuse = b.diffuse;
  v.f0 = b.f0;
  v.f90 = b.f90;
  v.spec_d = b.spec_d;
  v.alpha = v.surface_alpha = b.alpha;
  v.prim = sp.prim;
  v.albedo = base_color(scene, sp.material, sp.uv);
  v.depth = depth;
  return v;
}

// Follows primary sample `i`'s specular lobe (docs/DESIGN.md "Specular chains").
// `lobe`: the first reflection's (u1, u2), stratified over the pixel's sub-samples.
void trace_chain(const RayTracer& rt, const ViewSample& v, uint32_t i, uint64_t seed, float chain_roughness,
                 Vec2 lobe, RowChains& out) {
  const Scene& scene = rt.scene();
  Rng rng(mix64(seed ^ 0xc4a1), i);
  Vec3 p = v.p, ng = v.ng, ns = v.ns, wo = v.wo, T(1);
  Brdf b = v.surface_brdf();
  uint32_t source = i;
  float parent_a2 = 0;  // the lobes' widths the chain has passed through, as alpha^2
  for (int depth = 0; depth < kMaxChainDepth && near_specular(b, chain_roughness); ++depth) {
    float u1 = rng.uniform(), u2 = rng.uniform();
    if (depth == 0) u1 = lobe.x, u2 = lobe.y;
    const BrdfSample bs = specular_sample(b, ns, wo, u1, u2);
    parent_a2 = std::min(1.0f, parent_a2 + b.alpha * b.alpha);
    if (!bs.valid || dot(ng, bs.wi) <= 0) return;
    T *= bs.weight;
    if (!(max_component(T) > 1e-4f)) return;
    const Hit hit = rt.intersect(Ray{rt.offset(p, ng, bs.wi), bs.wi});
    if (!hit.valid()) return;
    const SurfacePoint y = rt.surface(hit, bs.wi);
    // The end: that surface's sample times the throughput, looking back along the chain.
    ViewSample e = surface_sample(scene, y, -bs.wi, v.depth);
    b = e.surface_brdf();
    e.diffuse *= T;
    e.f0 *= T;
    e.f90 *= luminance(T);
    e.albedo *= T;
    // The end sees the light through the lobe it was reached by: its lobe for direct light is
    // widened by that lobe's spread of directions (half of it in its half vectors: alpha^2 adds
    // the parent's alpha^2), so a small light's highlight there is not one sample's hit or miss.
    e.alpha = std::sqrt(std::min(1.0f, b.alpha * b.alpha + parent_a2));
    out.source.push_back(source);
    source = kRowLocal + static_cast<uint32_t>(out.ends.size());
    out.ends.push_back(e);
    p = y.p, ng = y.ng, ns = y.ns, wo = e.wo;
  }
}
}  // namespace

ViewSamples make_view_samples(const RayTracer& rt, int spp, uint64_t seed, float chain_roughness) {
  const Scene& scene = rt.scene();
  if (spp <= 0) fail("", "view samples per pixel", "must be positive");
  if (!(chain_roughness >= 0 && chain_roughness <= 1)) fail("", "chain roughness", "must be in [0, 1]");
  std::vector<RowChains> row_chains(static_cast<size_t>(std::max(0, scene.film.height)));
  ViewSamples vs;
  vs.width = scene.film.width;
  vs.height = scene.film.height;
  vs.spp = spp;
  const size_t n = static_cast<size_t>(vs.width) * vs.height * spp;
  vs.samples.resize(n);
  vs.film.resize(n);
  // One camera ray's first hit into v (its material, or UINT32_MAX for background).
  auto first_hit = [&](Vec2 f, ViewSample& v) -> uint32_t {
    Ray ray = camera_ray(scene.camera, scene.film, f.x, f.y);
    Hit hit = rt.intersect(ray);
    v.wo = -ray.dir;
    if (!hit.valid()) return UINT32_MAX;
    SurfacePoint sp = rt.surface(hit, ray.dir);
    v = surface_sample(scene, sp, -ray.dir, dot(sp.p - ray.org, scene.camera.forward));
    return sp.material;
  };
  std::vector<int> want(static_cast<size_t>(vs.width) * vs.height, 0);  // dense samples a pixel asks for
  std::vector<Vec2> dense_offset(want.size());
  tbb::parallel_for(0, vs.height, [&](int y) {
    for (int x = 0; x < vs.width; ++x) {
      Rng rng(mix64(seed ^ 0x5eed), static_cast<uint64_t>(y) * vs.width + x);
      Vec2 offset{rng.uniform(), rng.uniform()};
      std::vector<uint32_t> material(spp, UINT32_MAX);
      for (int s = 0; s < spp; ++s) {
        size_t i = (static_cast<size_t>(y) * vs.width + x) * spp + s;
        Vec2 j = spp == 1 ? Vec2{0.5f, 0.5f} : r2_point(static_cast<uint32_t>(s), offset);
        Vec2 f{x + j.x, y + j.y};
        vs.film[i] = f;
        material[s] = first_hit(f, vs.samples[i]);
      }
      filter_lobes(&vs.samples[(static_cast<size_t>(y) * vs.width + x) * spp], material);
      // The first reflections' directions: an R2 set over the pixel's sub-samples (its own
      // rotation), so that a pixel's chains cover the lobe evenly.
      const Vec2 lobe_offset{rng.uniform(), rng.uniform()};
      for (int s = 0; s < spp; ++s) {
        const uint32_t i = static_cast<uint32_t>((static_cast<size_t>(y) * vs.width + x) * spp + s);
        const ViewSample& v = vs.samples[i];
        if (!v.background() && near_specular(v.surface_brdf(), chain_roughness))
          trace_chain(rt, v, i, seed, chain_roughness, r2_point(static_cast<uint32_t>(s), lobe_offset), row_chains[y]);
      }
      // Dense samples where the filtered lobe is much wider than the surface's (a narrow lobe on a
      // surface whose normals turn across the pixel): n = S (alpha' / alpha)^2 of them, so that
      // each stands for a part of the pixel no wider in normals than the lobe itself (made below,
      // once every pixel has said how many it wants).
      float need = 0;
      const ViewSample* px = &vs.samples[(static_cast<size_t>(y) * vs.width + x) * spp];
      for (int s = 0; s < spp; ++s)
        if (!px[s].background() && px[s].surface_brdf().has_specular())
          need = std::max(need, (px[s].alpha * px[s].alpha) / (px[s].surface_alpha * px[s].surface_alpha));
      const size_t pixel = static_cast<size_t>(y) * vs.width + x;
      if (need > kDenseRatio) {
        want[pixel] = std::clamp(static_cast<int>(std::ceil(spp * need)), 2 * spp, kMaxDenseSamples);
        dense_offset[pixel] = Vec2{rng.uniform(), rng.uniform()};
      }
    }
  });
  // At most kDenseBudget times the primary samples in all (a frame that is mostly curved
  // near-mirror: the counts scale down, each pixel keeping at least 2 S).
  double wanted = 0;
  for (int w : want) wanted += w;
  const double budget = kDenseBudget * static_cast<double>(n);
  const double scale = wanted > budget ? budget / wanted : 1.0;
  tbb::parallel_for(0, vs.height, [&](int y) {
    for (int x = 0; x < vs.width; ++x) {
      const size_t pixel = static_cast<size_t>(y) * vs.width + x;
      if (want[pixel] == 0) continue;
      const int count = std::max(2 * spp, static_cast<int>(want[pixel] * scale));
      std::vector<ViewSample> d(count);
      std::vector<uint32_t> dm(count);
      for (int k = 0; k < count; ++k) {
        const Vec2 j = r2_point(static_cast<uint32_t>(k), dense_offset[pixel]);
        dm[k] = first_hit(Vec2{x + j.x, y + j.y}, d[k]);
      }
      filter_lobes(d.data(), dm, 2.0f / count);  // (twice its share: the footprints overlap, so a highlight between two samples is not lost)
      RowChains& rc = row_chains[y];
      rc.dense.insert(rc.dense.end(), d.begin(), d.end());
      rc.dense_pixel.insert(rc.dense_pixel.end(), count, static_cast<uint32_t>(pixel));
    }
  });
  // The rows' chains in row order (deterministic), their row-local sources made global.
  for (const RowChains& rc : row_chains) {
    const uint32_t base = static_cast<uint32_t>(vs.primaries() + vs.chains());
    for (size_t k = 0; k < rc.ends.size(); ++k) {
      const uint32_t src = rc.source[k];
      vs.chain_source.push_back(src >= kRowLocal ? base + (src - kRowLocal) : src);
      vs.samples.push_back(rc.ends[k]);
    }
  }
  for (const RowChains& rc : row_chains) {  // then the dense samples
    vs.samples.insert(vs.samples.end(), rc.dense.begin(), rc.dense.end());
    vs.dense_pixel.insert(vs.dense_pixel.end(), rc.dense_pixel.begin(), rc.dense_pixel.end());
  }
  return vs;
}

Image first_hit_image(const ViewSamples& vs) {
  const int W = vs.width, H = vs.height, S = vs.spp;
  Image img(W, H, render_channels());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      Vec3 albedo(0), normal(0);
      float depth = 0, hits = 0;
      for (int s = 0; s < S; ++s) {
        const ViewSample& v = vs.samples[(static_cast<size_t>(y) * W + x) * S + s];
        if (v.background()) continue;
        albedo += v.albedo, normal += v.ns, depth += v.depth, hits += 1;
      }
      const float inv = 1.0f / S;
      float* p = &img.at(x, y, 0);
      p[3] = hits * inv;
      for (int c = 0; c < 3; ++c) p[10 + c] = albedo[c] * inv, p[13 + c] = normal[c] * inv;
      p[16] = depth * inv;
    }
  return img;
}

void put_view_samples(ByteWriter& w, const ViewSamples& vs) {
  w.put<int32_t>(vs.width);
  w.put<int32_t>(vs.height);
  w.put<int32_t>(vs.spp);
  w.put_vector(vs.samples);
  w.put_vector(vs.film);
  w.put_vector(vs.chain_source);
  w.put_vector(vs.dense_pixel);
}

ViewSamples get_view_samples(ByteReader& r, const std::string& file) {
  ViewSamples vs;
  vs.width = r.get<int32_t>();
  vs.height = r.get<int32_t>();
  vs.spp = r.get<int32_t>();
  vs.samples = r.get_vector<ViewSample>();
  vs.film = r.get_vector<Vec2>();
  vs.chain_source = r.get_vector<uint32_t>();
  vs.dense_pixel = r.get_vector<uint32_t>();
  const size_t n = static_cast<size_t>(std::max(0, vs.width)) * std::max(0, vs.height) * std::max(0, vs.spp);
  if (vs.film.size() != n) fail(file, "view samples", "inconsistent with the film size");
  vs.check_chains(file);
  return vs;
}

void save_view_samples(const std::filesystem::path& path, const ViewSamples& vs) {
  ByteWriter w;
  put_view_samples(w, vs);
  write_container(path, kMagic, kVersion, w.bytes());
}

ViewSamples load_view_samples(const std::filesystem::path& path) {
  std::vector<uint8_t> payload = read_container(path, kMagic, kVersion);
  ByteReader r(payload.data(), payload.size(), path.string());
  ViewSamples vs = get_view_samples(r, path.string());
  if (!r.at_end()) fail(path.string(), "", "view samples are inconsistent with their header");
  return vs;
}

}  // namespace relight
