#include "core/progress.h"

#include <cstdio>
#include <unistd.h>

namespace xiray {

ProgressBar::ProgressBar(std::string label, size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && isatty(fileno(stderr))),
      start_(std::chrono::steady_clock::now()),
      lastDraw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

double ProgressBar::elapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::advance(size_t units) {
  done_ += units;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - lastDraw_ < std::chrono::milliseconds(100)) return;
  lastDraw_ = now;
  draw(false);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_) draw(true);
}

void ProgressBar::draw(bool final) {
  const size_t done = std::min(done_.load(), total_);
  const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
  constexpr int width = 30;
  const int filled = static_cast<int>(fraction * width);
  std::string bar(filled, '#');
  bar.resize(width, '-');
  const double elapsed = elapsedSeconds();
  std::string eta = "";
  if (final)
    eta = "done in " + formatDuration(elapsed);
  else if (done > 0)
    eta = "ETA " + formatDuration(elapsed * (1.0 - fraction) / fraction);
  std::fprintf(stderr, "\r%s [%s] %3d%% %zu/%zu %s\033[K%s", label_.c_str(), bar.c_str(),
               static_cast<int>(100 * fraction), done, total_, eta.c_str(), final ? "\n" : "");
  std::fflush(stderr);
}

std::string formatDuration(double s) {
  char buf[64];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s) / 60,
                  static_cast<int>(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s) / 3600,
                  (static_cast<int>(s) / 60) % 60);
  return buf;
}

}  // namespace xiray
