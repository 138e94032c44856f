#include "engine/levels.h"

#include <algorithm>

#include "core/error.h"

namespace relight {

namespace {
size_t most_coefficients(const RowSet& rows) {
  size_t k = 0;
  for (size_t r = 0; r < rows.rows(); ++r) k = std::max(k, rows.coefficients(r));
  return k;
}
}  // namespace

bool level_cuts(const Transfer& t, const QualityLevel& l, const EngineOptions& o) {
  return (l.coeffs > 0 && size_t(l.coeffs) < most_coefficients(t.F)) ||
         (l.coeffs_m > 0 && size_t(l.coeffs_m) < most_coefficients(t.M)) ||
         (l.pixel_rate && o.rate != ShadingRate::Pixel) || (l.map_size > 0 && l.map_size < o.map_size);
}

std::string QualityLevel::name() const {
  if (coeffs == 0 && coeffs_m == 0 && !pixel_rate && map_size == 0) return "full";
  std::string n;
  if (coeffs || coeffs_m)
    n = "K=" + (coeffs ? std::to_string(coeffs) : std::string("all")) + "/" +
        (coeffs_m ? std::to_string(coeffs_m) : std::string("all"));
  if (pixel_rate) n += std::string(n.empty() ? "" : ", ") + "pixel rate";
  if (map_size) n += std::string(n.empty() ? "" : ", ") + std::to_string(map_size) + " maps";
  return n;
}

LeveledEngine::LeveledEngine(const Scene& scene, const Transfer& t, bool use_gpu, const EngineOptions& options,
                             gpu::Context* shared, const std::vector<QualityLevel>& cheaper) {
  levels_.push_back({});
  engines_.push_back(std::make_unique<FrameEngine>(scene, t, use_gpu, options, shared));
  const size_t kf = most_coefficients(t.F), km = most_coefficients(t.M);
  for (const QualityLevel& l : cheaper) {
    if (l.coeffs < 0 || l.coeffs_m < 0) throw Error("quality level " + l.name() + ": coefficient counts must be >= 0");
    const bool cuts_f = l.coeffs > 0 && size_t(l.coeffs) < kf, cuts_m = l.coeffs_m > 0 && size_t(l.coeffs_m) < km;
    if (!level_cuts(t, l, options))
      throw Error("quality level " + l.name() + " is full quality here (F rows hold up to " + std::to_string(kf) +
                  " coefficients, M rows " + std::to_string(km) + ")");
    EngineOptions lo = options;
    if (l.pixel_rate) lo.rate = ShadingRate::Pixel;
    if (l.map_size > 0) lo.map_size = std::min(l.map_size, options.map_size);
    if (cuts_f || cuts_m) {
      auto cut = std::make_unique<Transfer>(t);
      if (cuts_f) cut->F = t.F.truncated(size_t(l.coeffs));
      if (cuts_m) cut->M = t.M.truncated(size_t(l.coeffs_m));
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
  return engines_[std::min(i, engines_.size() - 1)]->render(lights, settings, stats);
}

}  // namespace relight
