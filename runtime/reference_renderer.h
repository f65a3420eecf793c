#pragma once
/// The reference renderer (docs/design.md §9 `reference`): the gold standard every other mode is
/// measured against. CPU, double precision, multi-threaded over image tiles.
///
/// Per pixel: the camera ray (core/camera.h), its exact element segments (core/segments.h),
/// then at every sample s_k = k·Δ inside a segment (core/integral.h) the inverse map by Newton
/// in double (core/newton.h) started from the previous sample's ξ plus the predictor
/// J⁺·Δx (InitialGuess::Given; the first sample of a segment starts from the segment's entry
/// ξ), the scalar field (core/field.h evaluateScalar), the transfer function, and
/// front-to-back compositing with early termination; rays that hit nothing get the
/// background. Where Newton from the predictor does not report Inside (rare: a sample next to
/// a strongly curved face), it is retried from the best of a 3³ seed grid; a sample that still
/// fails is skipped and counted (RenderStatistics::newtonFailures). Samples where the field is
/// undefined on the element are skipped (transparent).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/newton.h"
#include "core/preintegration.h"
#include "core/result.h"
#include "core/segments.h"
#include "core/transfer_function.h"

namespace xiray {

struct ReferenceOptions {
  IntegralOptions integral;
  /// Composited behind the volume (linear RGB in [0, 1]).
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  /// Worker threads; 0 = hardware concurrency.
  int threads = 0;
  /// Tiles of tileSize × tileSize pixels are the unit of work.
  int tileSize = 16;
  /// Draw a progress bar on stderr (when it is a terminal).
  bool progress = false;
  /// Newton per sample; initialGuess is ignored (Given with the predictor, see above). No
  /// polishing steps by default: the tolerance (1e-10 × element diameter) already puts field
  /// values far below image precision, and polishing would double the iterations per sample.
  NewtonOptions newton = noPolish();

  static NewtonOptions noPolish() {
    NewtonOptions o;
    o.polishIterations = 0;
    return o;
  }
};

/// Counters of one render.
struct RenderStatistics {
  int64_t rays = 0;
  int64_t raysHit = 0;           ///< rays with at least one segment
  int64_t segments = 0;
  int64_t samples = 0;           ///< samples composited (Newton Inside, field defined)
  int64_t newtonIterations = 0;  ///< over all samples, retries included
  int64_t newtonRetries = 0;     ///< samples that needed the seed-grid retry
  int64_t newtonFailures = 0;    ///< samples skipped because no retry reported Inside
  int64_t terminatedEarly = 0;   ///< rays stopped at A ≥ 0.995
  double seconds = 0.0;          ///< wall time of the render
  double step = 0.0, referenceStep = 0.0;

  double newtonIterationsPerSample() const {
    return samples > 0 ? static_cast<double>(newtonIterations) / samples : 0.0;
  }
  void add(const RenderStatistics& o);
};

/// How much host memory a frame may take.
struct MemoryBudget {
  uint64_t bytes = 0;  ///< 0: unknown (nothing could be read; the check is then skipped)
  std::string source;  ///< where the figure comes from, for messages
};

/// Host memory this process may still allocate: nine tenths of MemAvailable (/proc/meminfo;
/// else sysconf(_SC_AVPHYS_PAGES) pages), the tenth left to the rest of the system, capped by
/// the cgroup's limit less its usage where one is set, and by XIRAY_MEMORY_LIMIT (bytes, or a
/// number with a K, M or G suffix: binary units) where that is set (a value that is not one is
/// ignored, and `source` says so).
MemoryBudget hostMemoryBudget();

/// "16.0 GiB", "512 KiB", "12 B".
std::string formatByteCount(uint64_t bytes);

/// Fails, before anything is allocated, where `bytes` exceed hostMemoryBudget(): "WHAT needs
/// N of memory, but only M can be used (source)".
Status checkHostMemory(uint64_t bytes, const std::string& what);

/// Range of a scalar over the model, for rescaling transfer functions: the field's own range
/// (exact for grid fields, the control-value bound for Bernstein components), [0, 1] for ξ,
/// and for magnitudes and det J the extremes over a 5³ lattice per element.
Result<std::pair<double, double>> scalarFieldRange(const Model& model, const ScalarFieldRef& ref);

/// One segment of a ray (the per-segment loop of ReferenceRenderer::renderRay): every sample
/// s_k = k·Δ in [sIn, sOut) by Newton from the previous sample's ξ plus the predictor
/// (`newton` with InitialGuess::Given; the first from the entry ξ), retried from the seed
/// grid where that does not report Inside, composited front to back into `acc`: with
/// `preintegration` (IntegrationMethod::Preintegrated) every interval between consecutive
/// points placed, from the entry ξ at sIn to the exit ξ at sOut (compositeInterval, along
/// the chain of core/preintegration.h IntervalChain: a skipped sample breaks it), else each
/// sample's transfer function (compositeSample). Returns true
/// when the ray terminated (rayTerminated). Counts samples, iterations, retries and failures
/// in `stats`. Its float twin is shaders/newton_segment.glsl (integrateSegmentNewton,
/// walkSegmentNewton), which the direct mode and the proxy mode's fallback run; the two are
/// compared in tests/runtime/test_gpu_differential_segment.cpp.
bool integrateSegmentReference(const Model& model, const ScalarFieldRef& field,
                               const TransferFunction& tf,
                               const PreintegrationTable* preintegration, const Ray& ray,
                               const RaySegment& seg, const ResolvedSteps& steps,
                               const NewtonOptions& newton, Eigen::Vector4d& acc,
                               RenderStatistics& stats);

class ReferenceRenderer {
 public:
  /// Builds the ray segmenter (BVH, adjacency, seeds) once; `model` must outlive the renderer.
  explicit ReferenceRenderer(const Model& model, const SegmentOptions& segmentOptions = {});

  /// Renders a width × height image. A transfer function with rescale = true is stretched onto
  /// scalarFieldRange first. Fails on a bad camera, size, transfer function or step, and on an
  /// image larger than the memory that can be used (checkHostMemory, 16 bytes per pixel).
  Result<Image> render(const Camera& camera, int width, int height, const ScalarFieldRef& field,
                       const TransferFunction& transferFunction, const ReferenceOptions& options,
                       RenderStatistics* statistics = nullptr) const;

  /// One ray through the volume (the per-pixel work of render()): the final RGBA (colour over
  /// the background, alpha A). `tf` must be ready to use (rescale = false, validated),
  /// `preintegration` its table where steps.method is Preintegrated (else null) and `steps`
  /// resolved; `segments` and `workspace` are caller scratch. Each segment is
  /// integrateSegmentReference.
  Eigen::Vector4d renderRay(const Ray& ray, const ScalarFieldRef& field,
                            const TransferFunction& tf,
                            const PreintegrationTable* preintegration, const ResolvedSteps& steps,
                            const ReferenceOptions& options, SegmentWorkspace& workspace,
                            std::vector<RaySegment>& segments, RenderStatistics& stats) const;

  /// The converged reference (issue #16): renders at the options' step Δ, then at Δ/2, Δ/4, …
  /// until two successive images differ by an RMSE below `tolerance`, and returns the last
  /// (the finest). Fails where that takes more than `maxHalvings` halvings, saying how far it
  /// got. `converged` (optional) receives the steps and differences.
  struct Convergence {
    double step = 0.0;        ///< the step of the image returned
    double change = 0.0;      ///< RMSE between it and the image at twice its step
    int halvings = 0;
    double seconds = 0.0;     ///< all the renders together
    std::vector<std::pair<double, double>> history;  ///< (step, RMSE to the previous image)
  };
  Result<Image> renderConverged(const Camera& camera, int width, int height,
                                const ScalarFieldRef& field,
                                const TransferFunction& transferFunction,
                                const ReferenceOptions& options, double tolerance = 1e-4,
                                int maxHalvings = 6, Convergence* converged = nullptr,
                                RenderStatistics* statistics = nullptr) const;

  const Model& model() const { return model_; }
  const RaySegmenter& segmenter() const { return segmenter_; }

 private:
  const Model& model_;
  RaySegmenter segmenter_;
};

}  // namespace xiray
