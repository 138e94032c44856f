#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace relight {

Progress::Progress(std::string label, uint64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total ? total : 1),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() { finish(); }

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::advance(uint64_t n) {
  uint64_t done = done_.fetch_add(n) + n;
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  if (tty_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(done, false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  std::lock_guard lock(mutex_);
  draw(total_, true);
}

void Progress::draw(uint64_t done, bool final) {
  double frac = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
  double t = elapsed_seconds();
  double eta = frac > 0 ? t * (1 - frac) / frac : 0;
  if (tty_) {
    constexpr int kWidth = 30;
    int filled = static_cast<int>(frac * kWidth);
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = 0;
    std::fprintf(stderr, "\r%s [%s] %5.1f%%  %.1fs  eta %.1fs  ", label_.c_str(), bar, frac * 100,
                 t, eta);
    if (final) std::fprintf(stderr, "\n");
  } else {
    int decile = static_cast<int>(frac * 10);
    if (decile == last_decile_ && !final) return;
    if (final && last_decile_ == 10) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s %3d%%  %.1fs\n", label_.c_str(), decile * 10, t);
  }
  std::fflush(stderr);
}

}  // namespace relight
