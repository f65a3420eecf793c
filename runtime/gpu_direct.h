#pragma once
/// The `direct` mode (docs/design.md §9): depth peeling (runtime/depth_peeling.h) + Newton per
/// sample in a shader, float. Samples are the world points s_k = k·Δ of core/integral.h, the
/// same as the CPU reference's (runtime/reference_renderer.h), so difference images measure
/// the float mapping error only: the peeling's exterior surface is inflated so that rays that
/// graze it still get their segments (runtime/depth_peeling.h), and samples that the segment's
/// conservative ends include outside the element are skipped by point location
/// (DirectStatistics::samplesOutside). Segments are integrated over the segment work list
/// (runtime/segment_list.h), one dispatch per layer over its completed segments, and a second
/// over the segments where a sample's Newton from the predicted guess failed: the retry from
/// the best of the seed grid, and the rest of the segment, run in their own kernel
/// (shaders/direct.comp XIRAY_DIRECT_RETRY), so the list kernel's lanes do not carry it.
///
/// Fields: a component or the magnitude of a grid or Bernstein field, ξ1..3 or det J
/// (packModel, shaders/grid_field.glsl fieldValue).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/peeled_frame.h"
#include "runtime/segment_list.h"

namespace xiray {

struct DirectOptions {
  IntegralOptions integral;
  /// Composited behind the volume (linear RGB in [0, 1]).
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  /// Newton per sample in float (docs/design.md §4 float defaults).
  int maxIterations = 8;
  double residualTolerance = 1e-6;
  double xiSlack = 1e-6;
  /// Integrate over the segment work list (runtime/segment_list.h), the default, or per pixel
  /// in every layer (the same image; kept for comparison).
  bool workList = true;
  /// Double-precision shaders (element buffers, face refinement, sample positions, Newton and
  /// the field in double); needs shaderFloat64. Newton then runs to docs/design.md §4's double
  /// defaults below instead of the float ones above.
  bool doublePrecision = false;
  int doubleMaxIterations = 16;
  double doubleResidualTolerance = 1e-10;
};

struct DirectStatistics {
  PeelStatistics peel;
  int64_t samples = 0;         ///< samples composited
  /// Samples skipped: Newton not Inside after the seeded retry, and not Outside either (not
  /// converged, or J singular).
  int64_t newtonFailures = 0;
  int64_t newtonIterations = 0;  ///< Newton iterations, every attempt of every sample
  /// Samples skipped because Newton placed them outside the element (Outside after the retry):
  /// mostly between the inflated exterior surface and the element (runtime/depth_peeling.h).
  int64_t samplesOutside = 0;
  /// Segments the work list sent to the retry pass (DirectOptions::workList; the per-pixel
  /// consumer retries inline).
  int64_t retrySegments = 0;
};

class DirectRenderer {
 public:
  /// Uploads the model with the field `field` and builds the peeling and the integrator. The
  /// direct mode peels the inflated exterior surface (runtime/depth_peeling.h) by default.
  static Result<std::unique_ptr<DirectRenderer>> create(
      const VulkanContext& ctx, const Model& model, const ScalarFieldRef& field,
      const DepthPeelingOptions& peeling = DepthPeelingOptions{.inflateBoundary = true});

  /// Renders width × height; a transfer function with rescale = true is stretched onto the
  /// field's range first (as the reference renderer does). DirectOptions::doublePrecision
  /// fails with a message on a device without shaderFloat64.
  Result<Image> render(const Camera& camera, int width, int height,
                       const TransferFunction& transferFunction, const DirectOptions& options,
                       DirectStatistics* statistics = nullptr);

  /// Whether double precision is available (the device has shaderFloat64).
  bool hasDoublePrecision() const { return hasDouble_; }

 private:
  DirectRenderer(const VulkanContext& ctx, const Model& model) : ctx_(ctx), model_(model) {}
  const VulkanContext& ctx_;
  const Model& model_;
  /// The per-pixel kernel (shaders/direct.comp), the list kernel (XIRAY_SEGMENT_LIST) and its
  /// retry pass (XIRAY_DIRECT_RETRY) of one precision and classification.
  struct Kernels {
    ComputeKernel pixel, list, retry;
  };
  /// The kernels of `doublePrecision` and `method`, created on first use (create() makes the
  /// default method's, so that its compilation is part of the setup).
  Result<Kernels*> kernels(bool doublePrecision, IntegrationMethod method);

  ScalarFieldRef field_;
  std::unique_ptr<DepthPeeler> peeler_;
  GpuModelBuffers doubleBuffers_;  ///< the element buffers in double (hasDouble_)
  /// [double][IntegrationMethod]
  std::optional<Kernels> kernels_[2][2];
  SegmentWorkList workList_;
  PeeledFrameBuffers frameBuffers_;  ///< kept between frames
  bool hasDouble_ = false;
};

}  // namespace xiray
