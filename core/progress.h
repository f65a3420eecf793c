#pragma once
/// A progress bar with ETA for long work (precompute, reference renders). Thread-safe: workers
/// call advance(); the bar redraws at most every 100 ms on stderr, only when stderr is a
/// terminal or `force` is set, and prints a final line from finish().

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace xiray {

class ProgressBar {
 public:
  /// `label` is shown before the bar; `total` is the number of work units.
  ProgressBar(std::string label, size_t total, bool enabled = true);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Adds `units` finished work units (any thread).
  void advance(size_t units = 1);
  /// Draws the final state and a newline (idempotent).
  void finish();
  /// Seconds since construction.
  double elapsedSeconds() const;

 private:
  void draw(bool final);

  std::string label_;
  size_t total_;
  bool enabled_;
  bool finished_ = false;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_, lastDraw_;
  std::mutex mutex_;
};

/// Formats seconds as "3.2 s", "4 min 05 s" or "1 h 02 min".
std::string formatDuration(double seconds);

}  // namespace xiray
