#include "gather/gather_samples.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <fstream>
#include <unordered_map>

#include "core/error.h"
#include "core/fileio.h"
#include "core/rng.h"
#include "gather/grid.h"
#include "scene/albedo.h"
#include "scene/shading.h"

namespace relight {

namespace {

constexpr char kMagic[8] = {'R', 'L', 'G', 'A', 'T', 'H', 0, 0};
constexpr uint32_t kVersion = 1;
// Samples on surfaces facing away from each other (thin walls, opposite sides) never interact.
constexpr float kMinNormalDot = 0.25f;

// Indexed binary max-heap over weights, supporting decrease-key.
class MaxHeap {
 public:
  explicit MaxHeap(const std::vector<double>& w) : w_(w), heap_(w.size()), pos_(w.size()) {
    for (uint32_t i = 0; i < w.size(); ++i) heap_[i] = pos_[i] = i;
    for (size_t i = heap_.size() / 2; i-- > 0;) down(i);
  }
  bool empty() const { return heap_.empty(); }
  size_t size() const { return heap_.size(); }
  uint32_t pop() {
    uint32_t top = heap_[0];
    swap(0, heap_.size() - 1);
    heap_.pop_back();
    pos_[top] = UINT32_MAX;
    if (!heap_.empty()) down(0);
    return top;
  }
  void decreased(uint32_t i) {
    if (pos_[i] != UINT32_MAX) down(pos_[i]);
  }

 private:
  void swap(size_t a, size_t b) {
    std::swap(heap_[a], heap_[b]);
    pos_[heap_[a]] = uint32_t(a);
    pos_[heap_[b]] = uint32_t(b);
  }
  void down(size_t i) {
    for (;;) {
      size_t l = 2 * i + 1, r = l + 1, m = i;
      if (l < heap_.size() && w_[heap_[l]] > w_[heap_[m]]) m = l;
      if (r < heap_.size() && w_[heap_[r]] > w_[heap_[m]]) m = r;
      if (m == i) return;
      swap(i, m);
      i = m;
    }
  }
  const std::vector<double>& w_;
  std::vector<uint32_t> heap_, pos_;
};

// Top-down median split on the widest of (position / extent, normal * kNormalWeight).
constexpr float kNormalWeight = 0.25f;

int32_t build_tree(std::vector<GatherSample>& s, std::vector<GatherNode>& nodes, uint32_t first,
                   uint32_t count, float inv_extent) {
  int32_t id = static_cast<int32_t>(nodes.size());
  nodes.push_back({first, count, -1, -1});
  if (count <= 1) return id;
  float lo[6], hi[6];
  std::fill(lo, lo + 6, INFINITY);
  std::fill(hi, hi + 6, -INFINITY);
  auto coord = [&](const GatherSample& g, int k) {
    return k < 3 ? g.p[k] * inv_extent : g.n[k - 3] * kNormalWeight;
  };
  for (uint32_t i = first; i < first + count; ++i)
    for (int k = 0; k < 6; ++k) {
      lo[k] = std::min(lo[k], coord(s[i], k));
      hi[k] = std::max(hi[k], coord(s[i], k));
    }
  int axis = 0;
  for (int k = 1; k < 6; ++k)
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  uint32_t half = count / 2;
  std::nth_element(s.begin() + first, s.begin() + first + half, s.begin() + first + count,
                   [&](const GatherSample& a, const GatherSample& b) {
                     return coord(a, axis) < coord(b, axis);
                   });
  int32_t l = build_tree(s, nodes, first, half, inv_extent);
  int32_t r = build_tree(s, nodes, first + half, count - half, inv_extent);
  nodes[id].left = l;
  nodes[id].right = r;
  return id;
}

}  // namespace

double GatherSamples::total_area() const {
  double a = 0;
  for (const auto& s : samples) a += s.area;
  return a;
}

GatherSamples make_gather_samples(const RayTracer& rt, const GatherOptions& opt) {
  const Scene& scene = rt.scene();
  if (opt.count <= 0) fail("", "gather samples", "count must be positive");
  const size_t N = static_cast<size_t>(opt.count);
  const size_t M = N * static_cast<size_t>(std::max(2, opt.oversampling));
  const double A = scene.total_area;

  // 1. Candidates: stratified in the area CDF, uniform within each triangle.
  std::vector<double> cdf(scene.triangles.size());
  double run = 0;
  for (size_t t = 0; t < scene.triangles.size(); ++t) cdf[t] = run += scene.triangle_area(t);
  std::vector<Vec3> cp(M), cn(M);
  std::vector<uint32_t> cprim(M);
  std::vector<Vec2> cuv(M);
  tbb::parallel_for(size_t(0), M, [&](size_t i) {
    Rng rng(mix64(opt.seed ^ 0x6a7e), i);
    double u = (i + rng.uniform()) / M * run;
    size_t t = std::min(scene.triangles.size() - 1,
                        size_t(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin()));
    float a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Triangle& tri = scene.triangles[t];
    float w = 1 - a - b;
    cp[i] = scene.positions[tri.v[0]] * w + scene.positions[tri.v[1]] * a + scene.positions[tri.v[2]] * b;
    Vec3 n = normalize(scene.normals[tri.v[0]] * w + scene.normals[tri.v[1]] * a + scene.normals[tri.v[2]] * b);
    Vec3 fn = scene.face_normal(t);
    if (!(length2(n) > 0.5f)) n = fn;
    cn[i] = n;
    cprim[i] = static_cast<uint32_t>(t);
    const auto& T = scene.uvs;
    cuv[i] = {T[tri.v[0]].x * w + T[tri.v[1]].x * a + T[tri.v[2]].x * b,
              T[tri.v[0]].y * w + T[tri.v[1]].y * a + T[tri.v[2]].y * b};
  });

  // 2. Weighted sample elimination down to N (Yuksel 2015, alpha = 8, with its r_min
  //    adjustment beta = 0.65, gamma = 1.5), r_max for a 2D surface of area A.
  const double r_max = std::sqrt(A / (2 * std::sqrt(3.0) * N));
  const double r_min = r_max * (1 - std::pow(double(N) / M, 1.5)) * 0.65;
  const double r2 = 2 * r_max;
  Grid grid(cp, scene.bounds_min, static_cast<float>(r2));
  auto weight = [&](uint32_t i, uint32_t j) -> double {
    if (dot(cn[i], cn[j]) < kMinNormalDot) return 0;
    double d = length(cp[i] - cp[j]);
    if (d >= r2) return 0;
    d = std::max(d, r_min);
    return std::pow(1 - d / r2, 8);
  };
  std::vector<double> w(M, 0);
  tbb::parallel_for(size_t(0), M, [&](size_t i) {
    double s = 0;
    grid.for_near(cp[i], 1, [&](uint32_t j) {
      if (j != i) s += weight(uint32_t(i), j);
    });
    w[i] = s;
  });
  std::vector<char> alive(M, 1);
  {
    MaxHeap heap(w);
    while (heap.size() > N) {
      uint32_t i = heap.pop();
      alive[i] = 0;
      grid.for_near(cp[i], 1, [&](uint32_t j) {
        if (!alive[j]) return;
        double wij = weight(i, j);
        if (wij > 0) {
          w[j] -= wij;
          heap.decreased(j);
        }
      });
    }
  }
  std::vector<uint32_t> kept_ids;
  for (uint32_t i = 0; i < M; ++i)
    if (alive[i]) kept_ids.push_back(i);

  // 3. Areas: a separate, denser set of stratified probe points, each standing for A / P of
  //    surface, goes to the nearest kept sample on a compatible surface. The areas then sum to
  //    A exactly (up to rounding), with a relative noise of about sqrt(N / P) per sample.
  std::vector<Vec3> kp(kept_ids.size());
  for (size_t k = 0; k < kept_ids.size(); ++k) kp[k] = cp[kept_ids[k]];
  Grid kept_grid(kp, scene.bounds_min, static_cast<float>(r2));
  const size_t P = N * static_cast<size_t>(std::max(1, opt.area_probes));
  std::vector<int32_t> owner(P, -1);
  tbb::parallel_for(size_t(0), P, [&](size_t i) {
    Rng rng(mix64(opt.seed ^ 0xa4ea), i);
    double u = (i + rng.uniform()) / P * run;
    size_t t = std::min(scene.triangles.size() - 1,
                        size_t(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin()));
    float a = rng.uniform(), b = rng.uniform();
    if (a + b > 1) a = 1 - a, b = 1 - b;
    const Triangle& tri = scene.triangles[t];
    const float w0 = 1 - a - b;
    Vec3 p = scene.positions[tri.v[0]] * w0 + scene.positions[tri.v[1]] * a + scene.positions[tri.v[2]] * b;
    Vec3 n = normalize(scene.normals[tri.v[0]] * w0 + scene.normals[tri.v[1]] * a + scene.normals[tri.v[2]] * b);
    if (!(length2(n) > 0.5f)) n = scene.face_normal(t);
    double best = INFINITY;
    for (int ring = 1; ring <= 4 && owner[i] < 0; ring *= 2)
      kept_grid.for_near(p, ring, [&](uint32_t k) {
        if (dot(n, cn[kept_ids[k]]) < kMinNormalDot) return;
        double d = length2(p - kp[k]);
        if (d < best) best = d, owner[i] = int32_t(k);
      });
    if (owner[i] < 0) {
      // No kept sample nearby faces the same way (a sliver of surface): nearest by position.
      for (size_t k = 0; k < kp.size(); ++k) {
        double d = length2(p - kp[k]);
        if (d < best) best = d, owner[i] = int32_t(k);
      }
    }
  });
  std::vector<double> area(kept_ids.size(), 0);
  const double per = A / P;
  for (size_t i = 0; i < P; ++i) area[owner[i]] += per;

  GatherSamples gs;
  gs.spacing = static_cast<float>(r_max);
  gs.samples.resize(kept_ids.size());
  for (size_t k = 0; k < kept_ids.size(); ++k) {
    uint32_t i = kept_ids[k];
    GatherSample& g = gs.samples[k];
    g.p = cp[i];
    g.n = cn[i];
    g.prim = cprim[i];
    g.brdf = make_brdf(scene, scene.triangles[cprim[i]].material, cuv[i]);
    g.area = static_cast<float>(area[k]);
  }
  // 4. The hierarchy (reorders samples into leaf order).
  gs.nodes.reserve(2 * gs.samples.size());
  build_tree(gs.samples, gs.nodes, 0, static_cast<uint32_t>(gs.samples.size()),
             1.0f / std::max(1e-30f, scene.extent()));
  return gs;
}

void save_gather_samples(const std::filesystem::path& path, const GatherSamples& gs) {
  ByteWriter w;
  w.put<float>(gs.spacing);
  w.put_vector(gs.samples);
  w.put_vector(gs.nodes);
  write_container(path, kMagic, kVersion, w.bytes());
}

GatherSamples load_gather_samples(const std::filesystem::path& path) {
  std::vector<uint8_t> payload = read_container(path, kMagic, kVersion);
  ByteReader r(payload.data(), payload.size(), path.string());
  GatherSamples gs;
  gs.spacing = r.get<float>();
  gs.samples = r.get_vector<GatherSample>();
  gs.nodes = r.get_vector<GatherNode>();
  if (!r.at_end()) fail(path.string(), "", "trailing data after gather samples");
  for (const auto& n : gs.nodes)
    if (n.first + uint64_t(n.count) > gs.samples.size() || n.left >= int32_t(gs.nodes.size()) ||
        n.right >= int32_t(gs.nodes.size()))
      fail(path.string(), "", "gather hierarchy is inconsistent");
  return gs;
}

void write_gather_ply(const std::filesystem::path& path, const GatherSamples& gs) {
  atomic_write(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp);
    out << "ply\nformat ascii 1.0\ncomment relight gather samples (hierarchy order)\n"
        << "element vertex " << gs.samples.size() << "\n"
        << "property float x\nproperty float y\nproperty float z\n"
        << "property float nx\nproperty float ny\nproperty float nz\n"
        << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        << "property float area\nend_header\n";
    for (const auto& g : gs.samples) {
      auto c = [](float v) { return int(clamp01(v) * 255 + 0.5f); };
      const Vec3 albedo = hemispherical_albedo(g.brdf);
      out << g.p.x << ' ' << g.p.y << ' ' << g.p.z << ' ' << g.n.x << ' ' << g.n.y << ' ' << g.n.z
          << ' ' << c(albedo.x) << ' ' << c(albedo.y) << ' ' << c(albedo.z) << ' ' << g.area
          << '\n';
    }
    out.close();
    if (!out) fail(path.string(), "", "write failed");
  });
}

}  // namespace relight
