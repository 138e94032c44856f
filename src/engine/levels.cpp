#include "engine/levels.h"

#include <algorithm>
#include <cstdlib>

#include "core/error.h"
#include "transfer/coarse_grid.h"
#include "transfer/probes.h"

namespace relight {

namespace {
size_t most_coefficients(const RowSet& rows) {
  size_t k = 0;
  for (size_t r = 0; r < rows.rows(); ++r) k = std::max(k, rows.coefficients(r));
  return k;
}
}  // namespace

namespace {
// Whether the level's rect cap is a coarser grid than full quality's.
bool rect_cap_cuts(const QualityLevel& l) {
  return l.rect_samples > 0 && rect_side(l.rect_samples) < rect_side(RelightOptions{}.rect_samples);
}
}  // namespace

bool rect_samples_cut(const QualityLevel& l, const std::vector<Light>& lights) {
  bool rect = false;
  for (const Light& x : lights) rect |= x.enabled && x.type == Light::Type::Rect;
  return rect && rect_cap_cuts(l);
}

bool level_cuts(const Transfer& t, const QualityLevel& l, const EngineOptions& o, const std::vector<Light>* lights) {
  const bool rect = lights ? rect_samples_cut(l, *lights) : rect_cap_cuts(l);
  return (l.coeffs > 0 && size_t(l.coeffs) < most_coefficients(t.F)) ||
         (l.coeffs_m > 0 && size_t(l.coeffs_m) < most_coefficients(t.M)) ||
         (l.pixel_rate && o.rate != ShadingRate::Pixel) || (l.map_size > 0 && l.map_size < o.map_size) ||
         l.grid > 1 || rect;
}

std::string QualityLevel::name() const {
  if (coeffs == 0 && coeffs_m == 0 && !pixel_rate && map_size == 0 && grid <= 1 && rect_samples == 0) return "full";
  std::string n;
  if (coeffs || coeffs_m)
    n = "K=" + (coeffs ? std::to_string(coeffs) : std::string("all")) + "/" +
        (coeffs_m ? std::to_string(coeffs_m) : std::string("all"));
  if (pixel_rate) n += std::string(n.empty() ? "" : ", ") + "pixel rate";
  if (map_size) n += std::string(n.empty() ? "" : ", ") + std::to_string(map_size) + " maps";
  if (grid > 1) n += std::string(n.empty() ? "" : ", ") + std::to_string(grid) + "x" + std::to_string(grid) + " indirect";
  if (rect_samples > 0) n += std::string(n.empty() ? "" : ", ") + std::to_string(rect_samples) + " rect samples";
  return n;
}

QualityLevel parse_quality_level(const std::string& spec, const std::string& option) {
  QualityLevel l;
  if (spec == "full") return l;
  auto bad = [&](const std::string& why) -> Error {
    return Error(option + ": '" + spec + "': " + why + " (expected full, or keys f=K, m=K, rate=pixel|sample, maps=N, grid=G, rect=N)");
  };
  if (spec.empty()) throw bad("empty");
  bool seen_f = false, seen_m = false, seen_rate = false, seen_maps = false, seen_grid = false, seen_rect = false;
  size_t at = 0;
  while (at <= spec.size()) {
    const size_t end = std::min(spec.find(',', at), spec.size());
    const std::string item = spec.substr(at, end - at);
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) throw bad("'" + item + "' is not key=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    auto number = [&](long lo, long hi) {
      char* e = nullptr;
      const long v = std::strtol(value.c_str(), &e, 10);
      if (*e != '\0' || v < lo || v > hi)
        throw bad(key + "=" + value + " is not a whole number in " + std::to_string(lo) + "-" + std::to_string(hi));
      return v;
    };
    auto once = [&](bool& seen) {
      if (seen) throw bad("key " + key + " given twice");
      seen = true;
    };
    if (key == "f") {
      once(seen_f), l.coeffs = static_cast<int>(number(1, 1 << 24));
    } else if (key == "m") {
      once(seen_m), l.coeffs_m = static_cast<int>(number(1, 1 << 24));
    } else if (key == "rate") {
      once(seen_rate);
      if (value != "pixel" && value != "sample") throw bad("rate=" + value + " is not pixel or sample");
      l.pixel_rate = value == "pixel";
    } else if (key == "maps") {
      once(seen_maps), l.map_size = static_cast<uint32_t>(number(kMinShadowMapSize, kMaxShadowMapSize));
    } else if (key == "grid") {
      once(seen_grid), l.grid = static_cast<int>(number(1, kMaxCoarseGrid));
    } else if (key == "rect") {
      once(seen_rect), l.rect_samples = static_cast<int>(number(1, kMaxRectSamples));
      if (!rect_samples_square(l.rect_samples))
        throw bad("rect=" + value + " is not a square number (1, 4, 9, 16, ...: a side x side grid)");
    } else {
      throw bad("unknown key '" + key + "'");
    }
    at = end + 1;
  }
  return l;
}

LeveledEngine::LeveledEngine(const Scene& scene, const Transfer& t, bool use_gpu, const EngineOptions& options,
                             gpu::Context* shared, const std::vector<QualityLevel>& cheaper) {
  levels_.push_back({});
  engines_.push_back(std::make_unique<FrameEngine>(scene, t, use_gpu, options, shared));
  const size_t kf = most_coefficients(t.F), km = most_coefficients(t.M);
  for (const QualityLevel& l : cheaper) {
    if (l.coeffs < 0 || l.coeffs_m < 0) throw Error("quality level " + l.name() + ": coefficient counts must be >= 0");
    const bool cuts_f = l.coeffs > 0 && size_t(l.coeffs) < kf, cuts_m = l.coeffs_m > 0 && size_t(l.coeffs_m) < km;
    if (!level_cuts(t, l, options, nullptr))
      throw Error("quality level " + l.name() + " is full quality here (F rows hold up to " + std::to_string(kf) +
                  " coefficients, M rows " + std::to_string(km) + ")");
    EngineOptions lo = options;
    if (l.pixel_rate) lo.rate = ShadingRate::Pixel;
    if (l.map_size > 0) lo.map_size = std::min(l.map_size, options.map_size);
    if (l.rect_samples < 0 || l.rect_samples > kMaxRectSamples)
      throw Error("quality level " + l.name() + ": rect samples must be 0-" + std::to_string(kMaxRectSamples));
    if (l.rect_samples > 0) lo.max_rect_samples = l.rect_samples;
    if (l.grid < 1 || l.grid > kMaxCoarseGrid)
      throw Error("quality level " + l.name() + ": grid must be 1-" + std::to_string(kMaxCoarseGrid));
    if (cuts_f || cuts_m || l.grid > 1) {
      auto cut = std::make_unique<Transfer>(t);
      if (cuts_f) cut->F = t.F.truncated(size_t(l.coeffs), t.prior_mean);
      // The cut's bias divided out by probes: the transfer's own, which the copy keeps (their
      // long rows, against which level 0 is corrected too), else made from its rows.
      if (cuts_f && l.grid <= 1 && !t.f_probes) attach_truncation_probes(*cut, t.F);
      if (cuts_m) cut->M = t.M.truncated(size_t(l.coeffs_m), t.prior_mean);
      if (l.grid > 1) {
        // (No truncation probes on a coarse grid: its rows are the cells' corners, and the probes'
        // long rows would cost the level more than its F multiply saves.)
        cut->f_probes = nullptr;
        auto grid = std::make_shared<CoarseGrid>(make_coarse_grid(t.view, cut->F, l.grid));
        cut->F = coarse_rows(cut->F, *grid);
        cut->f_grid = std::move(grid);
      }
      engines_.push_back(std::make_unique<FrameEngine>(scene, *cut, use_gpu, lo, shared));
      cut_.push_back(std::move(cut));
    } else {
      engines_.push_back(std::make_unique<FrameEngine>(scene, t, use_gpu, lo, shared));
    }
    levels_.push_back(l);
  }
}

LeveledEngine::~LeveledEngine() {
  engines_.clear();  // (before the transfers they were built over)
}

const Image& LeveledEngine::render(size_t i, const std::vector<Light>& lights, const FrameSettings& settings,
                                   std::string* stats) {
  const size_t level = std::min(i, engines_.size() - 1);
  return engines_[level]->render(lights, level_settings(level, settings), stats);
}

FrameSettings LeveledEngine::level_settings(size_t level, const FrameSettings& settings) {
  FrameSettings s = settings;
  if (level > 0) s.relight.rect_pass_samples = 0;  // (a progressive refine is full quality's)
  return s;
}

}  // namespace relight
