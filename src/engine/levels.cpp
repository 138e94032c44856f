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

bool level_cuts(const Transfer& t, const QualityLevel& l) {
  return (l.coeffs > 0 && size_t(l.coeffs) < most_coefficients(t.F)) ||
         (l.coeffs_m > 0 && size_t(l.coeffs_m) < most_coefficients(t.M));
}

std::string QualityLevel::name() const {
  if (coeffs == 0 && coeffs_m == 0) return "full";
  return "K=" + (coeffs ? std::to_string(coeffs) : std::string("all")) + "/" +
         (coeffs_m ? std::to_string(coeffs_m) : std::string("all"));
}

LeveledEngine::LeveledEngine(const Scene& scene, const Transfer& t, bool use_gpu, const EngineOptions& options,
                             gpu::Context* shared, const std::vector<QualityLevel>& cheaper) {
  levels_.push_back({});
  engines_.push_back(std::make_unique<FrameEngine>(scene, t, use_gpu, options, shared));
  const size_t kf = most_coefficients(t.F), km = most_coefficients(t.M);
  for (const QualityLevel& l : cheaper) {
    if (l.coeffs < 0 || l.coeffs_m < 0) throw Error("quality level " + l.name() + ": coefficient counts must be >= 0");
    const bool cuts_f = l.coeffs > 0 && size_t(l.coeffs) < kf, cuts_m = l.coeffs_m > 0 && size_t(l.coeffs_m) < km;
    if (!level_cuts(t, l))
      throw Error("quality level " + l.name() + " keeps every coefficient of the transfer (F rows hold up to " +
                  std::to_string(kf) + ", M rows " + std::to_string(km) + "): it would cost as much as full quality");
    auto cut = std::make_unique<Transfer>(t);
    if (cuts_f) cut->F = t.F.truncated(size_t(l.coeffs));
    if (cuts_m) cut->M = t.M.truncated(size_t(l.coeffs_m));
    engines_.push_back(std::make_unique<FrameEngine>(scene, *cut, use_gpu, options, shared));
    cut_.push_back(std::move(cut));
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
