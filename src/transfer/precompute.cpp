#include "transfer/precompute.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <numeric>

#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "scene/camera.h"
#include "scene/albedo.h"
#include "scene/direct.h"
#include "scene/shading.h"
#include "transfer/env_precompute.h"
#include "transfer/half.h"
#include "transfer/haar.h"
#include "transfer/kernel.h"
#include "transfer/probes.h"

namespace relight {

std::vector<PixelGroup> make_pixel_groups(const ViewSamples& view) {
  std::vector<PixelGroup> groups;
  const uint32_t S = static_cast<uint32_t>(view.spp);
  // The chains' ends gather with the RGB group of their pixel (their BRDF carries the lobe's
  // throughput, and a chained sub-sample has a specular lobe: its pixel has that group).
  const ViewSamples::ChainIndex chains = view.chains_by_pixel();
  for (uint32_t p = 0; p < static_cast<uint32_t>(view.width * view.height); ++p) {
    std::vector<uint32_t> diffuse, rgb;
    for (uint32_t s = 0; s < S; ++s) {
      uint32_t i = p * S + s;
      const ViewSample& v = view.samples[i];
      if (v.background()) continue;
      (v.brdf().has_specular() ? rgb : diffuse).push_back(i);
    }
    bool shared = !diffuse.empty();
    for (uint32_t i : diffuse) {
      const Vec3& a = view.samples[i].diffuse;
      const Vec3& b = view.samples[diffuse[0]].diffuse;
      shared = shared && a.x == b.x && a.y == b.y && a.z == b.z;
    }
    if (shared) {
      PixelGroup g;
      g.pixel = p;
      g.channels = 1;
      g.multiplier = view.samples[diffuse[0]].diffuse * (static_cast<float>(diffuse.size()) / S);
      g.samples = diffuse;
      groups.push_back(std::move(g));
    } else {
      rgb.insert(rgb.end(), diffuse.begin(), diffuse.end());
      std::sort(rgb.begin(), rgb.end());
    }
    rgb.insert(rgb.end(), chains.end.begin() + chains.first[p], chains.end.begin() + chains.first[p + 1]);
    if (!rgb.empty()) {
      PixelGroup g;
      g.pixel = p;
      g.channels = 3;
      g.multiplier = Vec3(1.0f / S);
      g.samples = rgb;
      groups.push_back(std::move(g));
    }
  }
  return groups;
}

namespace {

// Keeps the K most important coefficients of a row (channels x N, Haar domain; `coef` is
// modified). With a fold (the transfer's prior), the root's coefficient is always kept, first, and
// the dropped coefficients' expected contribution is folded into the kept coarser ones
// (Transfer::prior_mean: into the root's, docs/DESIGN.md "Truncation without bias").
void compress_row(std::vector<float>& coef, uint32_t channels, size_t n, int K, const std::vector<float>& sigma,
                  const std::vector<float>& fold, RowInfo& info, std::vector<uint32_t>& words,
                  std::vector<std::pair<float, uint32_t>>& order) {
  order.clear();
  double total = 0;
  for (uint32_t j = 0; j < n; ++j) {
    float e = 0;
    for (uint32_t c = 0; c < channels; ++c) e += coef[c * n + j] * coef[c * n + j];
    if (e == 0) continue;
    total += e;
    float imp = std::sqrt(e) * sigma[j];
    order.emplace_back(imp, j);
  }
  if (!fold.empty()) {  // the root first, kept whatever its size (even 0): the fold ends there
    if (!order.empty() && order.front().second == 0)
      order.front().first = INFINITY;
    else
      order.insert(order.begin(), {INFINITY, 0u});
  }
  size_t keep = K > 0 ? std::min<size_t>(K, order.size()) : order.size();
  auto before = [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); };
  if (keep < order.size()) std::nth_element(order.begin(), order.begin() + keep, order.end(), before);
  // The dropped coefficients' expected contribution goes to the root's (kept, so not among them).
  double tail[3] = {0, 0, 0};
  if (!fold.empty())
    for (size_t k = keep; k < order.size(); ++k)
      for (uint32_t c = 0; c < channels; ++c) tail[c] += double(coef[c * n + order[k].second]) * fold[order[k].second];
  order.resize(keep);
  // Most important first, so that any K' < K is a prefix (render --coeffs, level of detail).
  std::sort(order.begin(), order.end(), before);
  double kept = 0;
  for (const auto& [imp, j] : order)
    for (uint32_t c = 0; c < channels; ++c) kept += double(coef[c * n + j]) * coef[c * n + j];
  for (uint32_t c = 0; c < channels && !fold.empty() && keep > 0; ++c) coef[c * n] += static_cast<float>(tail[c]);
  words.clear();
  for (const auto& [imp, j] : order) {
    uint16_t h[3];
    for (uint32_t c = 0; c < channels; ++c) h[c] = float_to_half(std::clamp(coef[c * n + j], -65504.0f, 65504.0f));
    words.push_back(pack_scalar(j, h[0]));
    if (channels == 3) words.push_back(uint32_t(h[1]) << 16 | h[2]);
  }
  info.norm = static_cast<float>(std::sqrt(total));
  info.kept = total > 0 ? static_cast<float>(std::min(1.0, kept / total)) : 1.0f;
}

struct Scratch {
  std::vector<float> dense, coef, tmp, haar;
  std::vector<std::pair<float, uint32_t>> order;
};

struct CompressedRow {
  RowInfo info;
  std::vector<uint32_t> words;
};

// Streams: F rows by pixel, M rows by gather sample, so a row's paths never depend on which
// other rows a run computes.
uint64_t row_seed(uint32_t seed, uint64_t kind) { return mix64(uint64_t(seed) * 0x9e3779b97f4a7c15ULL + kind); }

// The expected magnitude of each Haar coefficient of the direct lighting (see
// PrecomputeSettings::prior_lights): RMS over random unit-normalized point-light setups. `fold`
// gets each coefficient's mean over the root's (Transfer::prior_mean); empty without a prior.
std::vector<float> coefficient_scales(const RayTracer& rt, const GatherSamples& gs,
                                      const HaarBasis& haar, const PrecomputeSettings& s,
                                      std::vector<float>& fold) {
  const size_t N = gs.samples.size();
  std::vector<float> sigma(N, 0);
  fold.clear();
  if (s.prior_lights <= 0) {
    for (size_t j = 0; j < N; ++j) sigma[j] = std::pow(static_cast<float>(haar.support(j)), s.importance);
    return sigma;
  }
  const float extent = rt.scene().extent();
  Rng rng(row_seed(s.seed, 3), 0);
  std::vector<double> acc(N, 0), sum(N, 0);
  std::vector<float> D(N), W(N), scratch;
  int made = 0;
  for (int attempt = 0; made < s.prior_lights && attempt < 20 * s.prior_lights; ++attempt) {
    // A light in free space in front of a random surface point.
    const GatherSample& base = gs.samples[std::min(N - 1, static_cast<size_t>(rng.uniform() * N))];
    float d = extent * (0.02f + 0.25f * rng.uniform());
    Vec3 pos = base.p + base.n * d;
    if (rt.occluded(Ray{rt.offset(base.p, base.n, base.n), base.n, 0, d})) continue;
    Light l;
    l.type = Light::Type::Point;
    l.position = pos;
    l.intensity = 1;
    uint64_t rays = 0;
    double sum2 = 0;
    for (size_t g = 0; g < N; ++g) {
      const GatherSample& gsm = gs.samples[g];
      Vec3 face = rt.scene().face_normal(gsm.prim);
      Vec3 ng = dot(face, gsm.n) < 0 ? -face : face;
      Brdf b;
      b.diffuse = Vec3(1);
      D[g] = direct_from_light(rt, l, gsm.p, ng, gsm.n, gsm.n, b, 0.5f, 0.5f, rays).x;
      sum2 += double(D[g]) * D[g];
    }
    if (!(sum2 > 0)) continue;
    float norm = static_cast<float>(1 / std::sqrt(sum2 / N));
    for (auto& v : D) v *= norm;
    haar.forward(D.data(), W.data(), scratch);
    for (size_t j = 0; j < N; ++j) acc[j] += double(W[j]) * W[j], sum[j] += W[j];
    ++made;
  }
  if (made == 0) {  // nothing could be lit: fall back to the support weighting
    PrecomputeSettings fallback = s;
    fallback.prior_lights = 0;
    return coefficient_scales(rt, gs, haar, fallback, fold);
  }
  // A floor keeps coefficients no training light excited from being ignored entirely.
  double mean = 0;
  for (size_t j = 0; j < N; ++j) mean += acc[j] / made;
  mean /= N;
  for (size_t j = 0; j < N; ++j) sigma[j] = static_cast<float>(std::sqrt(acc[j] / made + 1e-3 * mean));
  // The fold's ratios: each coefficient's mean over the root's (positive: the lights' mean D).
  if (sum[0] > 0) {
    fold.resize(N);
    for (size_t j = 0; j < N; ++j) fold[j] = static_cast<float>(sum[j] / sum[0]);
  }
  return sigma;
}

}  // namespace

Transfer precompute(const RayTracer& rt, const PrecomputeSettings& s, uint32_t row_begin,
                    uint32_t row_end, bool progress, PrecomputeStats* stats, const EnvSettings& env) {
  using clock = std::chrono::steady_clock;
  const Scene& scene = rt.scene();
  if (s.view_spp < 1 || s.gather_count < 2 || s.paths < 1 || s.gather_paths < 1 || s.bounces < 0 ||
      s.coeffs < 0 || s.coeffs_m < 0 || !(s.kernel_radius > 0) || !(s.chain_roughness >= 0 && s.chain_roughness <= 1))
    throw Error("precompute: invalid settings");
  if (s.gather_count > kMaxGatherSamples)
    fail("", "--gather", "at most " + std::to_string(kMaxGatherSamples) + " gather samples (16-bit indices)");
  auto t0 = clock::now();
  Transfer t;
  t.scene_hash = scene_hash(scene);
  t.settings = s;
  t.view = make_view_samples(rt, s.view_spp, s.seed, s.chain_roughness);
  GatherOptions go;
  go.count = s.gather_count;
  go.seed = s.seed;
  t.gather = make_gather_samples(rt, go);
  const std::vector<PixelGroup> groups = make_pixel_groups(t.view);
  const uint32_t nf = static_cast<uint32_t>(groups.size());
  const uint32_t nm = s.bounces > 0 ? static_cast<uint32_t>(t.gather.samples.size()) : 0;
  if (env.order != 0 && (env.order < 1 || env.order > 16))
    fail("", "--env-order", std::to_string(env.order) + " is not an SH order in 1-16");
  const uint32_t ne = env.order > 0 ? static_cast<uint32_t>(t.view.width * t.view.height) : 0;
  t.total_rows = nf + nm + ne;
  t.row_begin = std::min(row_begin, t.total_rows);
  t.row_end = std::min(row_end, t.total_rows);
  if (row_end != UINT32_MAX && (row_begin >= row_end || row_end > t.total_rows))
    fail("", "--rows", "range " + std::to_string(row_begin) + ":" + std::to_string(row_end) +
                           " is outside this transfer's 0:" + std::to_string(t.total_rows) + " rows");
  if (stats) stats->seconds_samples = std::chrono::duration<double>(clock::now() - t0).count();

  const size_t N = t.gather.samples.size();
  const HaarBasis haar(t.gather.nodes);
  const GatherKernel kernel(t.gather, s.kernel_radius * t.gather.spacing);
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::atomic<uint64_t> rays{0};
  const std::vector<float> sigma = coefficient_scales(rt, t.gather, haar, s, t.prior_mean);
  if (!s.fold) t.prior_mean.clear();

  // Deposits a path hit at y onto the kernel's gather samples: dense[c*N + g] += w_g * value_c.
  auto deposit = [&](std::vector<float>& dense, uint32_t channels, const SurfacePoint& y, const Vec3& value) {
    KernelWeights kw = kernel.weights(y.p, y.ns);
    for (int k = 0; k < kw.count; ++k)
      for (uint32_t c = 0; c < channels; ++c) dense[c * N + kw.sample[k]] += kw.weight[k] * value[c];
  };
  // The share of a stand-in's reflected light that leaves y towards the path's origin (the
  // reverse of wi): standin_spread, RGB, or for a scalar row its luminance (the row has one
  // channel; the receiver's colour differs little between channels where the spread is not 1).
  auto spread = [&](const SurfacePoint& y, const Vec3& wi, uint32_t channels) {
    const Brdf by = make_brdf(scene, y.material, y.uv);
    if (channels == 3) return standin_spread(by, dot(y.ns, -wi));
    const float avg = luminance(hemispherical_albedo(by));
    return Vec3(avg > 0 ? luminance(directional_albedo(by, dot(y.ns, -wi))) / avg : 1.0f);
  };
  auto finish_row = [&](Scratch& sc, uint32_t channels, int K, CompressedRow& out) {
    sc.coef.assign(channels * N, 0);
    for (uint32_t c = 0; c < channels; ++c) haar.forward(&sc.dense[c * N], &sc.coef[c * N], sc.haar);
    compress_row(sc.coef, channels, N, K, sigma, t.prior_mean, out.info, out.words, sc.order);
  };

  // The truncation probes' pixels keep their F rows long (transfer/probes.h): the relighters
  // divide the bias of everyone else's cut out by them.
  std::vector<uint8_t> probe(size_t(t.view.width) * t.view.height, 0);
  {
    std::vector<uint8_t> has_rows(probe.size(), 0);
    for (const PixelGroup& g : groups) has_rows[g.pixel] = 1;
    for (uint32_t q : probe_pixels(has_rows, t.view.width, t.view.height)) probe[q] = 1;
  }
  const int probe_coeffs = s.coeffs > 0 ? std::max(s.coeffs, int(kProbeCoefficients)) : 0;

  // F: the final gather from view samples. A sub-sample whose specular lobe a chain carries
  // gathers its diffuse layer only (the chain's end gathers the rest).
  const std::vector<uint8_t> continued = t.view.continued();
  const uint32_t f_begin = std::min(t.row_begin, nf), f_end = std::min(t.row_end, nf);
  std::vector<CompressedRow> frows(f_end - f_begin);
  auto t1 = clock::now();
  {
    Progress bar("precompute F", frows.size(), progress && !frows.empty());
    const uint32_t n_s = static_cast<uint32_t>(std::max(1, s.paths / s.view_spp));
    tbb::parallel_for(tbb::blocked_range<uint32_t>(f_begin, f_end, 16), [&](const auto& range) {
      Scratch& sc = scratch.local();
      uint64_t local_rays = 0;
      for (uint32_t r = range.begin(); r != range.end(); ++r) {
        const PixelGroup& g = groups[r];
        sc.dense.assign(g.channels * N, 0);
        const float scale = 1.0f / (n_s * (g.channels == 1 ? g.samples.size() : 1));
        for (uint32_t vi : g.samples) {
          const ViewSample& v = t.view.samples[vi];
          Brdf b = v.surface_brdf();
          if (continued[vi]) b.f0 = Vec3(0), b.f90 = 0;  // the diffuse layer (1 - F_d kept)
          Rng rng(row_seed(s.seed, 1), vi);
          const Frame frame(v.ns);
          // Directions from a rotated Halton sequence: stratified over the hemisphere.
          const Vec2 offset{rng.uniform(), rng.uniform()};
          for (uint32_t i = 0; i < n_s; ++i) {
            Vec2 uv = halton_point(i, 2, 3, offset);
            float u0 = rng.uniform(), u1 = uv.x, u2 = uv.y;
            Vec3 wi, w;
            if (g.channels == 1) {
              // Cosine sampling: f cos / p = diffuse, factored out into the multiplier.
              float rr = std::sqrt(u1), phi = 2 * kPi * u2;
              wi = frame.to_world(Vec3(rr * std::cos(phi), rr * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u1))));
              w = Vec3(1);
            } else {
              BrdfSample bs = brdf_sample(b, v.ns, v.wo, u0, u1, u2);
              if (!bs.valid) continue;
              wi = bs.wi;
              w = bs.weight;
            }
            if (dot(v.ng, wi) <= 0) continue;
            ++local_rays;
            Hit h = rt.intersect(Ray{rt.offset(v.p, v.ng, wi), wi});
            if (!h.valid()) continue;
            SurfacePoint y = rt.surface(h, wi);
            if (y.flipped) continue;  // back faces carry no gather samples
            deposit(sc.dense, g.channels, y, w * spread(y, wi, g.channels) * scale);
          }
        }
        CompressedRow& out = frows[r - f_begin];
        finish_row(sc, g.channels, probe[g.pixel] ? probe_coeffs : s.coeffs, out);
        out.info.target = g.pixel;
        out.info.channels = g.channels;
        out.info.multiplier = g.multiplier;
        bar.advance();
      }
      rays += local_rays;
    });
  }
  auto t2 = clock::now();
  if (stats) {
    stats->seconds_f = std::chrono::duration<double>(t2 - t1).count();
    stats->rays_f = rays.exchange(0);
  }

  // M: every further bounce between gather samples, M = G + G^2 + ... + G^bounces.
  const uint32_t m_begin = std::min(std::max(t.row_begin, nf) - nf, nm), m_end = std::min(std::max(t.row_end, nf) - nf, nm);
  std::vector<CompressedRow> mrows(m_end - m_begin);
  {
    Progress bar("precompute M", mrows.size(), progress && !mrows.empty());
    tbb::parallel_for(tbb::blocked_range<uint32_t>(m_begin, m_end, 16), [&](const auto& range) {
      Scratch& sc = scratch.local();
      uint64_t local_rays = 0;
      for (uint32_t h = range.begin(); h != range.end(); ++h) {
        const GatherSample& gh = t.gather.samples[h];
        sc.dense.assign(3 * N, 0);
        Rng rng(row_seed(s.seed, 2), h);
        Vec3 face = scene.face_normal(gh.prim);
        const Vec3 ng0 = dot(face, gh.n) < 0 ? -face : face;
        const float inv = 1.0f / s.gather_paths;
        const Vec2 offset{rng.uniform(), rng.uniform()};
        // Each vertex reflects as its stand-in: the path's weight takes the vertex's
        // directional albedo E(n.wi) for the direction wi it continues in (cosine-sampled, so
        // the mean of E over them is the stand-in's reflectance under uniform light). Russian
        // roulette decides at a hit whether the path goes on, from the throughput times the
        // vertex's mean reflectance (the direction is not drawn yet); its 1/q is applied with
        // the vertex's E. (For Lambertian surfaces this is the former gather-albedo walk to the
        // bit: the same random numbers in the same order, the same products.)
        for (int i = 0; i < s.gather_paths; ++i) {
          Vec3 beta(1), p = gh.p, n = gh.n, ng = ng0;
          Brdf brdf = gh.brdf;
          float survive = 1;  // q of the roulette the path passed at its current vertex
          for (int bounce = 1; bounce <= s.bounces; ++bounce) {
            float u1 = rng.uniform(), u2 = rng.uniform();
            if (bounce == 1) {  // stratify the first bounce
              Vec2 uv = halton_point(static_cast<uint32_t>(i), 2, 3, offset);
              u1 = uv.x, u2 = uv.y;
            }
            float rr = std::sqrt(u1), phi = 2 * kPi * u2;
            Vec3 wi = Frame(n).to_world(Vec3(rr * std::cos(phi), rr * std::sin(phi), std::sqrt(std::max(0.0f, 1 - u1))));
            if (dot(ng, wi) <= 0) break;
            beta *= directional_albedo(brdf, dot(n, wi));
            if (survive != 1) beta /= survive;
            ++local_rays;
            Hit hit = rt.intersect(Ray{rt.offset(p, ng, wi), wi});
            if (!hit.valid()) break;
            SurfacePoint y = rt.surface(hit, wi);
            if (y.flipped) break;
            deposit(sc.dense, 3, y, beta * spread(y, wi, 3) * inv);
            if (bounce == s.bounces) break;
            brdf = make_brdf(scene, y.material, y.uv);
            float q = std::min(0.95f, max_component(beta * hemispherical_albedo(brdf)));
            if (q < 1e-4f) break;  // what is left is negligible
            survive = 1;
            if (bounce >= 2) {  // Russian roulette
              if (!(rng.uniform() < q)) break;
              survive = q;
            }
            p = y.p, n = y.ns, ng = y.ng;
          }
        }
        CompressedRow& out = mrows[h - m_begin];
        finish_row(sc, 3, s.coeffs_m, out);
        out.info.target = h;
        out.info.channels = 3;
        out.info.multiplier = Vec3(1);
        bar.advance();
      }
      rays += local_rays;
    });
  }
  if (stats) {
    stats->seconds_m = std::chrono::duration<double>(clock::now() - t2).count();
    stats->rays_m = rays.load();
  }
  for (const auto& r : frows) t.F.append(r.info, r.words);
  for (const auto& r : mrows) t.M.append(r.info, r.words);
  // The environment's rows: one per pixel, after M's.
  if (env.order > 0) {
    const uint32_t e0 = nf + nm;
    const uint32_t e_begin = std::max(t.row_begin, e0) - e0, e_end = std::max(t.row_end, e0) - e0;
    auto t3 = clock::now();
    uint64_t env_rays = 0;
    if (e_end > e_begin)
      t.env = precompute_env(rt, t.view, env, s.bounces, s.seed, e_begin, e_end, progress, &env_rays);
    if (stats) {
      stats->seconds_env = std::chrono::duration<double>(clock::now() - t3).count();
      stats->rays_env = env_rays;
    }
  }
  return t;
}

}  // namespace relight
