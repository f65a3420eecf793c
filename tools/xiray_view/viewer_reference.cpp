#include "tools/xiray_view/viewer_reference.h"

#include <vector>

#include "core/integral.h"
#include "core/parallel.h"
#include "core/segments.h"

namespace xiray {

BackgroundReference::BackgroundReference(const Model& model) : model_(model) {}

BackgroundReference::~BackgroundReference() {
  cancel();
}

void BackgroundReference::cancel() {
  cancel_ = true;
  if (worker_.joinable()) worker_.join();
  cancel_ = false;
  running_ = false;
}

void BackgroundReference::start(const ReferenceJob& job, long id) {
  cancel();
  {
    std::lock_guard lock(mutex_);
    result_.reset();
  }
  jobId_ = id;
  rowsDone_ = 0;
  rows_ = std::max(job.height, 1);
  running_ = true;
  worker_ = std::thread([this, job] { run(job); });
}

double BackgroundReference::progress() const {
  return static_cast<double>(rowsDone_.load()) / rows_.load();
}

std::optional<Result<Image>> BackgroundReference::take() {
  if (running_) return std::nullopt;
  std::lock_guard lock(mutex_);
  std::optional<Result<Image>> out = std::move(result_);
  result_.reset();
  return out;
}

void BackgroundReference::run(ReferenceJob job) {
  auto finish = [this](Result<Image> r) {
    {
      std::lock_guard lock(mutex_);
      result_ = std::move(r);
    }
    running_ = false;
  };
  if (!renderer_) renderer_ = std::make_unique<ReferenceRenderer>(model_);
  // The set-up of ReferenceRenderer::render (runtime/reference_renderer.cpp).
  if (job.width <= 0 || job.height <= 0 || !job.camera.valid())
    return finish(Error{"reference render: expected a valid camera and a positive size"});
  TransferFunction tf = job.transferFunction;
  if (auto v = tf.validate(); !v) return finish(Error{v.error()});
  if (tf.rescale) {
    auto range = scalarFieldRange(model_, job.field);
    if (!range) return finish(Error{range.error()});
    tf = tf.rescaledTo(range->first, range->second);
  }
  ReferenceOptions options;
  options.integral.step = job.step;
  options.integral.method = job.integration;
  options.background = job.background;
  auto steps = resolveSteps(model_.bounds(), options.integral, tf);
  if (!steps) return finish(Error{steps.error()});
  const std::optional<PreintegrationTable> table = preintegrationFor(steps->method, tf);
  const PreintegrationTable* preintegration = table ? &*table : nullptr;

  Image image(job.width, job.height);
  parallelFor(static_cast<size_t>(job.height), job.threads, [&](size_t row) {
    if (cancel_) return;
    SegmentWorkspace workspace;
    std::vector<RaySegment> segments;
    RenderStatistics stats;
    const int y = static_cast<int>(row);
    for (int x = 0; x < job.width; ++x) {
      const Eigen::Vector4d c =
          renderer_->renderRay(job.camera.ray(x, y, job.width, job.height), job.field, tf,
                               preintegration, *steps, options, workspace, segments, stats);
      image.at(x, y) = {static_cast<float>(c[0]), static_cast<float>(c[1]),
                        static_cast<float>(c[2]), static_cast<float>(c[3])};
    }
    ++rowsDone_;
  });
  if (cancel_) return finish(Error{"reference render cancelled"});
  finish(std::move(image));
}

}  // namespace xiray
