#pragma once
/// The surface colour map in the viewer (runtime/surface_renderer.h): its values computed on CPU
/// threads in the background for the still frame shown, so the window stays responsive, then
/// painted over the frame (with the isolines) until the frame or the map's settings change.

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "core/camera.h"
#include "core/field.h"
#include "core/model.h"
#include "runtime/surface_renderer.h"

namespace xiray {

struct SurfaceJob {
  Camera camera;
  int width = 0, height = 0;
  ScalarFieldRef field;
  SurfaceOptions options;
};

class BackgroundSurface {
 public:
  /// `model` must outlive this object.
  explicit BackgroundSurface(const Model& model) : model_(model) {}
  ~BackgroundSurface() { cancel(); }
  BackgroundSurface(const BackgroundSurface&) = delete;
  BackgroundSurface& operator=(const BackgroundSurface&) = delete;

  /// Starts computing `job`'s values, cancelling a job in progress; `id` identifies it.
  void start(const SurfaceJob& job, long id);
  /// Stops a job in progress and waits for the worker.
  void cancel();
  bool running() const { return running_; }
  /// The id of the job started last (-1 before any).
  long jobId() const { return jobId_; }
  /// The finished values of job jobId() (taken once); nullopt while running or when taken.
  std::optional<std::vector<double>> take();

 private:
  const Model& model_;
  std::unique_ptr<RaySegmenter> segmenter_;  ///< built by the first job, kept for the next
  std::thread worker_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> running_{false};
  long jobId_ = -1;
  std::mutex mutex_;
  std::optional<std::vector<double>> result_;
};

}  // namespace xiray
