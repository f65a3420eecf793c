#include "runtime/reference_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>

#include "core/parallel.h"
#include "core/progress.h"

namespace xiray {

void RenderStatistics::add(const RenderStatistics& o) {
  rays += o.rays;
  raysHit += o.raysHit;
  segments += o.segments;
  samples += o.samples;
  newtonIterations += o.newtonIterations;
  newtonRetries += o.newtonRetries;
  newtonFailures += o.newtonFailures;
  terminatedEarly += o.terminatedEarly;
}

Result<std::pair<double, double>> scalarFieldRange(const Model& model, const ScalarFieldRef& ref) {
  switch (ref.kind) {
    case ScalarFieldRef::Kind::Xi:
      return std::pair{0.0, 1.0};
    case ScalarFieldRef::Kind::FieldComponent: {
      if (ref.field < 0 || ref.field >= static_cast<int>(model.fields.size()))
        return Error{"field '" + ref.label + "': index out of range"};
      std::vector<double> lo, hi;
      model.fields[ref.field].range(lo, hi);
      if (ref.component >= static_cast<int>(lo.size()) || lo[ref.component] > hi[ref.component])
        return Error{"field '" + ref.label + "' is defined on no element"};
      return std::pair{lo[ref.component], hi[ref.component]};
    }
    case ScalarFieldRef::Kind::FieldMagnitude:
    case ScalarFieldRef::Kind::JacobianDeterminant: {
      double lo = 1e300, hi = -1e300;
      constexpr int n = 5;
      for (int e = 0; e < static_cast<int>(model.elements.size()); ++e)
        for (int k = 0; k < n; ++k)
          for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
              double v;
              const Eigen::Vector3d xi(i / (n - 1.0), j / (n - 1.0), k / (n - 1.0));
              if (!evaluateScalar(model, ref, e, xi, v) || !std::isfinite(v)) continue;
              lo = std::min(lo, v);
              hi = std::max(hi, v);
            }
      if (lo > hi) return Error{"field '" + ref.label + "' is defined on no element"};
      return std::pair{lo, hi};
    }
  }
  return Error{"field '" + ref.label + "': unknown kind"};
}

ReferenceRenderer::ReferenceRenderer(const Model& model, const SegmentOptions& segmentOptions)
    : model_(model), segmenter_(model, segmentOptions) {}

Eigen::Vector4d ReferenceRenderer::renderRay(const Ray& ray, const ScalarFieldRef& field,
                                             const TransferFunction& tf,
                                             const ResolvedSteps& steps,
                                             const ReferenceOptions& options,
                                             SegmentWorkspace& workspace,
                                             std::vector<RaySegment>& segments,
                                             RenderStatistics& stats) const {
  ++stats.rays;
  segmenter_.trace(ray.origin, ray.direction, workspace, segments, 0.0);
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  if (!segments.empty()) ++stats.raysHit;
  stats.segments += static_cast<int64_t>(segments.size());
  NewtonOptions given = options.newton;
  given.initialGuess = InitialGuess::Given;
  NewtonOptions grid = options.newton;
  grid.initialGuess = InitialGuess::BestOfGrid;
  bool done = false;
  for (const RaySegment& seg : segments) {
    if (done) break;
    const Element& element = model_.elements[seg.element];
    Eigen::Vector3d xiPrev = seg.xiIn;
    double sPrev = seg.sIn;
    for (int64_t k = firstSampleIndex(seg.sIn, steps.step);; ++k) {
      const double s = samplePosition(k, steps.step);
      if (s >= seg.sOut) break;
      const Eigen::Vector3d x = ray.at(s);
      const Eigen::Vector3d guess = predictXi(element, xiPrev, (s - sPrev) * ray.direction);
      InverseResult r = inverseMap(element, x, given, guess);
      stats.newtonIterations += r.iterations;
      if (r.status != InverseStatus::Inside) {
        ++stats.newtonRetries;
        r = inverseMap(element, x, grid);
        stats.newtonIterations += r.iterations;
        if (r.status != InverseStatus::Inside) {
          ++stats.newtonFailures;
          continue;
        }
      }
      xiPrev = r.xi;
      sPrev = s;
      double v;
      if (!evaluateScalar(model_, field, seg.element, r.xi, v)) continue;
      ++stats.samples;
      compositeSample(acc, tf.lookup(v), steps.stepRatio);
      if (rayTerminated(acc)) {
        ++stats.terminatedEarly;
        done = true;
        break;
      }
    }
  }
  return finishRay(acc, options.background);
}

Result<Image> ReferenceRenderer::render(const Camera& camera, int width, int height,
                                        const ScalarFieldRef& field,
                                        const TransferFunction& transferFunction,
                                        const ReferenceOptions& options,
                                        RenderStatistics* statistics) const {
  const auto start = std::chrono::steady_clock::now();
  if (width <= 0 || height <= 0 || width > 32768 || height > 32768) {
    std::ostringstream m;
    m << "reference render: expected an image size in 1..32768, found " << width << "x" << height;
    return Error{m.str()};
  }
  if (!camera.valid())
    return Error{"reference render: the camera is invalid (eye = centre, up parallel to the "
                 "view direction, or a bad field of view / view height)"};
  if (options.tileSize <= 0) return Error{"reference render: expected tileSize > 0"};
  TransferFunction tf = transferFunction;
  if (auto v = tf.validate(); !v) return Error{v.error()};
  if (tf.rescale) {
    auto range = scalarFieldRange(model_, field);
    if (!range) return Error{range.error()};
    tf = tf.rescaledTo(range->first, range->second);
  }
  auto steps = resolveSteps(model_.bounds(), options.integral, tf);
  if (!steps) return Error{steps.error()};

  Image image(width, height);
  const int tilesX = (width + options.tileSize - 1) / options.tileSize;
  const int tilesY = (height + options.tileSize - 1) / options.tileSize;
  const size_t tiles = static_cast<size_t>(tilesX) * tilesY;
  RenderStatistics total;
  std::mutex totalMutex;
  ProgressBar progress("reference", tiles, options.progress);
  parallelFor(tiles, options.threads, [&](size_t t) {
    // Per-tile scratch: allocated once per tile, reused by every ray of the tile.
    SegmentWorkspace workspace;
    std::vector<RaySegment> segments;
    RenderStatistics local;
    const int x0 = static_cast<int>(t % tilesX) * options.tileSize;
    const int y0 = static_cast<int>(t / tilesX) * options.tileSize;
    const int x1 = std::min(width, x0 + options.tileSize);
    const int y1 = std::min(height, y0 + options.tileSize);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const Eigen::Vector4d c = renderRay(camera.ray(x, y, width, height), field, tf, *steps,
                                            options, workspace, segments, local);
        image.at(x, y) = {static_cast<float>(c[0]), static_cast<float>(c[1]),
                          static_cast<float>(c[2]), static_cast<float>(c[3])};
      }
    {
      std::lock_guard lock(totalMutex);
      total.add(local);
    }
    progress.advance();
  });
  progress.finish();
  total.step = steps->step;
  total.referenceStep = steps->referenceStep;
  total.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (statistics) *statistics = total;
  return image;
}

}  // namespace xiray
