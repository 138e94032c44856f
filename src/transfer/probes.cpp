#include "transfer/probes.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace relight {

int probe_spacing(int W, int H) {
  return std::clamp(std::min(W, H) / (2 * kProbeCells), kMinProbeSpacing, kProbeSpacing);
}

std::vector<uint32_t> probe_pixels(const std::vector<uint8_t>& has_rows, int W, int H) {
  std::vector<uint32_t> out;
  const int S = probe_spacing(W, H);
  for (int by = 0; by * S < H; ++by)
    for (int bx = 0; bx * S < W; ++bx) {
      const int x0 = bx * S, y0 = by * S;
      const int x1 = std::min(W, x0 + S), y1 = std::min(H, y0 + S);
      const float cx = 0.5f * float(x0 + x1) - 0.5f, cy = 0.5f * float(y0 + y1) - 0.5f;
      int best = -1;
      float best_d = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const size_t q = size_t(y) * W + x;
          if (!has_rows[q]) continue;
          const float d = (float(x) - cx) * (float(x) - cx) + (float(y) - cy) * (float(y) - cy);
          if (best < 0 || d < best_d) best = int(q), best_d = d;
        }
      if (best >= 0) out.push_back(uint32_t(best));
    }
  return out;
}

TruncationProbes make_truncation_probes(const RowSet& full, const RowSet& cut, const std::vector<float>& fold,
                                        int W, int H) {
  TruncationProbes p;
  p.width = W, p.height = H;
  const size_t pixels = size_t(W) * H;
  if (full.rows() != cut.rows()) throw Error("truncation probes: the cut F has another row count than the full one");
  const std::vector<uint32_t> first = full.target_first(pixels, "truncation probes");
  // A probe only where truncation cut a row.
  struct Probe {
    uint32_t cell, pixel;
  };
  std::vector<Probe> found;
  std::vector<uint8_t> has_rows(pixels, 0);
  for (size_t q = 0; q < pixels; ++q) has_rows[q] = first[q + 1] > first[q];
  for (const uint32_t best : probe_pixels(has_rows, W, H)) {
    bool shorter = false;
    for (uint32_t r = first[best]; r < first[best + 1]; ++r)
      shorter |= cut.coefficients(r) < std::min(full.coefficients(r), kProbeCoefficients);
    if (!shorter) continue;
    const int x = int(best) % W, y = int(best) / W;
    const uint32_t cell = uint32_t(std::min(kProbeCells - 1, y * kProbeCells / H) * kProbeCells +
                                   std::min(kProbeCells - 1, x * kProbeCells / W));
    found.push_back({cell, best});
  }
  if (found.empty()) return p;
  std::stable_sort(found.begin(), found.end(), [](const Probe& a, const Probe& b) { return a.cell < b.cell; });
  p.cell_first.assign(kProbeCells * kProbeCells + 1, 0);
  RowSet longer;
  for (const Probe& f : found) {
    p.cell_first[f.cell + 1]++;
    const uint32_t i = uint32_t(p.pixel.size());
    p.pixel.push_back(f.pixel);
    for (uint32_t r = first[f.pixel]; r < first[f.pixel + 1]; ++r) {
      longer.append(full, r);
      longer.info.back().target = i;
    }
  }
  for (int c = 0; c < kProbeCells * kProbeCells; ++c) p.cell_first[c + 1] += p.cell_first[c];
  const RowSet folded = longer.truncated(kProbeCoefficients, fold);
  // The chunks: each row's coefficients kProbeChunk at a time, the row's multiplier on each.
  p.chunk_first.assign(p.probes() + 1, 0);
  std::vector<uint32_t> words;
  for (size_t r = 0; r < folded.rows(); ++r) {
    const RowInfo& ri = folded.info[r];
    const uint64_t step = ri.channels == 1 ? 1 : 2, n = folded.coefficients(r);
    for (uint64_t k = 0; k < std::max<uint64_t>(n, 1); k += kProbeChunk) {
      const uint64_t end = std::min<uint64_t>(n, k + kProbeChunk);
      words.assign(folded.words.begin() + folded.wbegin[r] + k * step, folded.words.begin() + folded.wbegin[r] + end * step);
      RowInfo chunk = ri;
      chunk.target = uint32_t(p.rows.rows());
      p.rows.append(chunk, words);
      p.chunk_first[ri.target + 1]++;
    }
  }
  for (size_t i = 0; i < p.probes(); ++i) p.chunk_first[i + 1] += p.chunk_first[i];
  return p;
}

std::vector<Vec3> probe_ratios(const TruncationProbes& p, const std::vector<Vec3>& chunk_values,
                               const std::vector<Vec3>& indirect) {
  std::vector<Vec3> ratios(kProbeCells * kProbeCells, Vec3(1));
  if (p.probes() == 0) return ratios;
  for (int c = 0; c < kProbeCells * kProbeCells; ++c) {
    Vec3 num(0), den(0);
    // (the same order as shaders/probes.comp: a cell's probes, or every probe)
    const bool empty = p.cell_first[c + 1] == p.cell_first[c];
    const uint32_t begin = empty ? 0 : p.cell_first[c], end = empty ? uint32_t(p.probes()) : p.cell_first[c + 1];
    for (uint32_t i = begin; i < end; ++i) {
      Vec3 v(0);
      for (uint32_t k = p.chunk_first[i]; k < p.chunk_first[i + 1]; ++k) v += chunk_values[k];
      num += vmax(v, Vec3(0));
      den += vmax(indirect[p.pixel[i]], Vec3(0));
    }
    for (int k = 0; k < 3; ++k)
      ratios[c][k] = den[k] > 0 ? std::clamp(num[k] / den[k], kProbeRatioMin, kProbeRatioMax) : 1.0f;
  }
  return ratios;
}

namespace {
// Along one axis of a film `size` pixels long: pixel i's lower cell and its weight towards the next.
struct ProbeAxis {
  int c0;
  float f;
};
ProbeAxis probe_axis(int i, int size) {
  const float g = (float(i) + 0.5f) * kProbeCells / float(size) - 0.5f;
  const int c0 = int(std::floor(g));
  return {c0, g - float(c0)};
}
// The step from a towards b by f, as both the per-pixel ratio and the film's scaling take it.
Vec3 between(const Vec3& a, const Vec3& b, float f) { return a * (1 - f) + b * f; }
// The axis' two cells, held at the film's edges.
int lower_cell(const ProbeAxis& a) { return std::clamp(a.c0, 0, kProbeCells - 1); }
int upper_cell(const ProbeAxis& a) { return std::clamp(a.c0 + 1, 0, kProbeCells - 1); }
Vec3 probe_ratio(const std::vector<Vec3>& ratios, const ProbeAxis& ax, const ProbeAxis& ay) {
  auto at = [&](int cx, int cy) { return ratios[size_t(cy) * kProbeCells + cx]; };
  const int x0 = lower_cell(ax), x1 = upper_cell(ax), y0 = lower_cell(ay), y1 = upper_cell(ay);
  return between(between(at(x0, y0), at(x1, y0), ax.f), between(at(x0, y1), at(x1, y1), ax.f), ay.f);
}
}  // namespace

Vec3 probe_ratio_at(const std::vector<Vec3>& ratios, int x, int y, int W, int H) {
  return probe_ratio(ratios, probe_axis(x, W), probe_axis(y, H));
}

void scale_by_probe_ratios(const std::vector<Vec3>& ratios, int W, int H, Vec3* pixel) {
  // probe_ratio's x step for each column and each row of cells, found once: a pixel is then its
  // column's two cell rows' values weighted by its row's weights, in probe_ratio's order (the
  // same bits), instead of four clamped cells and twelve products a pixel.
  std::vector<Vec3> across(static_cast<size_t>(W) * kProbeCells);  // [x * kProbeCells + cy]
  for (int x = 0; x < W; ++x) {
    const ProbeAxis ax = probe_axis(x, W);
    const int x0 = lower_cell(ax), x1 = upper_cell(ax);
    for (int cy = 0; cy < kProbeCells; ++cy) {
      const Vec3* cells = &ratios[size_t(cy) * kProbeCells];
      across[size_t(x) * kProbeCells + cy] = between(cells[x0], cells[x1], ax.f);
    }
  }
  tbb::parallel_for(0, H, [&](int y) {
    const ProbeAxis ay = probe_axis(y, H);
    const int y0 = lower_cell(ay), y1 = upper_cell(ay);
    Vec3* row = pixel + size_t(y) * W;
    for (int x = 0; x < W; ++x) {
      const Vec3* a = &across[size_t(x) * kProbeCells];
      row[x] *= between(a[y0], a[y1], ay.f);
    }
  });
}

void attach_truncation_probes(Transfer& cut, const RowSet& full_F) {
  auto p = std::make_shared<TruncationProbes>(
      make_truncation_probes(full_F, cut.F, cut.prior_mean, cut.view.width, cut.view.height));
  cut.f_probes = p->probes() ? std::move(p) : nullptr;
}

void cut_with_probes(Transfer& t, size_t K) {
  if (K == 0) return;
  bool longer = false;  // (no row to cut, e.g. a file from before the probes: F stays, uncopied)
  for (size_t r = 0; r < t.F.rows() && !longer; ++r) longer = t.F.coefficients(r) > K;
  if (!longer) return;
  const RowSet stored = std::move(t.F);
  t.F = stored.truncated(K, t.prior_mean);
  attach_truncation_probes(t, stored);
}

}  // namespace relight
