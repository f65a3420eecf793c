#pragma once
/// The reference mode in the viewer: a still frame rendered on CPU threads in the background
/// while the window stays responsive, with progress and cancellation. It drives the
/// reference renderer's per-ray function (ReferenceRenderer::renderRay) row by row with the
/// same set-up as ReferenceRenderer::render, so a finished frame equals what xiray-render
/// --mode reference writes (the progress bar and the cancel flag are what render() lacks).

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/result.h"
#include "core/transfer_function.h"
#include "runtime/reference_renderer.h"

namespace xiray {

struct ReferenceJob {
  Camera camera;
  int width = 0, height = 0;
  ScalarFieldRef field;
  TransferFunction transferFunction;
  double step = 0.0;  ///< 0 = default
  IntegrationMethod integration = IntegrationMethod::Preintegrated;
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  int threads = 0;  ///< 0 = all cores
};

class BackgroundReference {
 public:
  /// `model` must outlive this object; the renderer (BVH) is built on the first start().
  explicit BackgroundReference(const Model& model);
  ~BackgroundReference();
  BackgroundReference(const BackgroundReference&) = delete;
  BackgroundReference& operator=(const BackgroundReference&) = delete;

  /// Starts rendering `job`, cancelling a frame in progress. `id` identifies the job to the
  /// caller (the viewer's state version).
  void start(const ReferenceJob& job, long id);
  /// Stops a frame in progress and waits for the worker.
  void cancel();
  bool running() const { return running_; }
  /// Fraction of rows done, in [0, 1].
  double progress() const;
  /// The id of the job started last (-1 before any).
  long jobId() const { return jobId_; }
  /// The finished frame of job jobId() (taken once), or an error; nullopt while running.
  std::optional<Result<Image>> take();

 private:
  void run(ReferenceJob job);

  const Model& model_;
  std::unique_ptr<ReferenceRenderer> renderer_;
  std::thread worker_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> running_{false};
  std::atomic<int> rowsDone_{0};
  std::atomic<int> rows_{1};
  long jobId_ = -1;
  std::mutex mutex_;
  std::optional<Result<Image>> result_;
};

}  // namespace xiray
