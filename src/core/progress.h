#pragma once
// A progress bar on stderr. Thread-safe: workers call advance(); the bar redraws at most
// ten times a second. On a terminal it redraws in place; otherwise it prints a line every 10%.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace relight {

class Progress {
 public:
  Progress(std::string label, uint64_t total, bool enabled = true);
  ~Progress();
  void advance(uint64_t n = 1);
  void finish();
  double elapsed_seconds() const;

 private:
  void draw(uint64_t done, bool final);
  std::string label_;
  uint64_t total_;
  bool enabled_, tty_, finished_ = false;
  std::atomic<uint64_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
  int last_decile_ = -1;
};

}  // namespace relight
