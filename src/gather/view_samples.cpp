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
constexpr uint32_t kVersion = 2;  // 2: ViewSample has surface_alpha
}  // namespace

size_t ViewSamples::background_count() const {
  size_t n = 0;
  for (const auto& s : samples) n += s.background();
  return n;
}

ShadingPoints shading_points(const ViewSamples& vs, ShadingRate rate) {
  ShadingPoints sp;
  const size_t pixels = static_cast<size_t>(vs.width) * vs.height, S = static_cast<size_t>(vs.spp);
  sp.first.assign(pixels + 1, 0);
  sp.sample.reserve(rate == ShadingRate::Pixel ? pixels : vs.samples.size());
  sp.weight.reserve(sp.sample.capacity());
  sp.surface_first.reserve(pixels + 1);
  std::vector<uint32_t> prims;  // the pixel's triangles, in the order they first appear
  for (size_t p = 0; p < pixels; ++p) {
    sp.first[p] = static_cast<uint32_t>(sp.sample.size());
    prims.clear();
    for (size_t s = 0; s < S; ++s) {
      const uint32_t prim = vs.samples[p * S + s].prim;
      if (prim != UINT32_MAX && std::find(prims.begin(), prims.end(), prim) == prims.end()) prims.push_back(prim);
    }
    for (uint32_t prim : prims) {
      sp.surface_first.push_back(static_cast<uint32_t>(sp.sample.size()));
      for (size_t s = 0; s < S; ++s) {
        const size_t i = p * S + s;
        if (vs.samples[i].prim != prim) continue;
        if (rate == ShadingRate::Pixel && sp.surface_first.back() < sp.sample.size()) {
          sp.weight.back() += 1.0f;  // the surface's point: its first sub-sample
        } else {
          sp.sample.push_back(static_cast<uint32_t>(i));
          sp.weight.push_back(1.0f);
        }
      }
    }
  }
  sp.first[pixels] = static_cast<uint32_t>(sp.sample.size());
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
void filter_lobes(ViewSample* px, const std::vector<uint32_t>& material) {
  const size_t S = material.size();
  for (size_t s = 0; s < S; ++s) {
    if (material[s] == UINT32_MAX || !px[s].brdf().has_specular()) continue;
    Vec3 sum(0);
    int count = 0;
    for (size_t k = 0; k < S; ++k)
      if (material[k] == material[s]) sum += px[k].ns * (2 * dot(px[k].ns, px[k].wo)) - px[k].wo, ++count;
    if (count < 2) continue;
    const float spread = std::max(0.0f, 1 - length(sum) / count);
    if (spread <= 0) continue;
    px[s].alpha = std::sqrt(std::min(1.0f, px[s].alpha * px[s].alpha + 0.5f * spread));
  }
}
}  // namespace

ViewSamples make_view_samples(const RayTracer& rt, int spp, uint64_t seed) {
  const Scene& scene = rt.scene();
  if (spp <= 0) fail("", "view samples per pixel", "must be positive");
  ViewSamples vs;
  vs.width = scene.film.width;
  vs.height = scene.film.height;
  vs.spp = spp;
  const size_t n = static_cast<size_t>(vs.width) * vs.height * spp;
  vs.samples.resize(n);
  vs.film.resize(n);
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
        Ray ray = camera_ray(scene.camera, scene.film, f.x, f.y);
        Hit hit = rt.intersect(ray);
        ViewSample& v = vs.samples[i];
        v.wo = -ray.dir;
        if (!hit.valid()) continue;
        SurfacePoint sp = rt.surface(hit, ray.dir);
        Brdf b = make_brdf(scene, sp.material, sp.uv);
        v.p = sp.p;
        v.ng = sp.ng;
        v.ns = sp.ns;
        v.diffuse = b.diffuse;
        v.f0 = b.f0;
        v.f90 = b.f90;
        v.spec_d = b.spec_d;
        v.alpha = v.surface_alpha = b.alpha;
        v.prim = sp.prim;
        v.albedo = base_color(scene, sp.material, sp.uv);
        v.depth = dot(sp.p - ray.org, scene.camera.forward);
        material[s] = sp.material;
      }
      filter_lobes(&vs.samples[(static_cast<size_t>(y) * vs.width + x) * spp], material);
    }
  });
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

void save_view_samples(const std::filesystem::path& path, const ViewSamples& vs) {
  ByteWriter w;
  w.put<int32_t>(vs.width);
  w.put<int32_t>(vs.height);
  w.put<int32_t>(vs.spp);
  w.put_vector(vs.samples);
  w.put_vector(vs.film);
  write_container(path, kMagic, kVersion, w.bytes());
}

ViewSamples load_view_samples(const std::filesystem::path& path) {
  std::vector<uint8_t> payload = read_container(path, kMagic, kVersion);
  ByteReader r(payload.data(), payload.size(), path.string());
  ViewSamples vs;
  vs.width = r.get<int32_t>();
  vs.height = r.get<int32_t>();
  vs.spp = r.get<int32_t>();
  vs.samples = r.get_vector<ViewSample>();
  vs.film = r.get_vector<Vec2>();
  size_t n = static_cast<size_t>(std::max(0, vs.width)) * std::max(0, vs.height) * std::max(0, vs.spp);
  if (vs.samples.size() != n || vs.film.size() != n || !r.at_end())
    fail(path.string(), "", "view samples are inconsistent with their header");
  return vs;
}

}  // namespace relight
