#include "tools/xiray_view/viewer_surface.h"

#include <utility>

namespace xiray {

void BackgroundSurface::cancel() {
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
  cancel_ = false;
  running_ = false;
}

void BackgroundSurface::start(const SurfaceJob& job, long id) {
  cancel();
  {
    std::lock_guard lock(mutex_);
    result_.reset();
  }
  jobId_ = id;
  running_ = true;
  worker_ = std::thread([this, job] {
    if (!segmenter_) segmenter_ = std::make_unique<RaySegmenter>(model_);
    std::vector<double> values = surfaceValues(*segmenter_, job.field, job.camera, job.width,
                                               job.height, job.options, &cancel_);
    if (!cancel_) {
      std::lock_guard lock(mutex_);
      result_ = std::move(values);
    }
    running_ = false;
  });
}

std::optional<std::vector<double>> BackgroundSurface::take() {
  if (running_) return std::nullopt;
  std::lock_guard lock(mutex_);
  std::optional<std::vector<double>> out = std::move(result_);
  result_.reset();
  return out;
}

}  // namespace xiray
