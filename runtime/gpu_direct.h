#pragma once
/// The `direct` mode (DESIGN.md §9): depth peeling (runtime/depth_peeling.h) + Newton per
/// sample in a shader, float. Samples are the world points s_k = k·Δ of core/integral.h, the
/// same as the CPU reference's (runtime/reference_renderer.h), so difference images measure
/// the float mapping error only: the peeling's exterior surface is inflated so that rays that
/// graze it still get their segments (runtime/depth_peeling.h), and samples that the segment's
/// conservative ends include outside the element are skipped by point location
/// (DirectStatistics::samplesOutside).
///
/// Fields: a component or the magnitude of a grid or Bernstein field, ξ1..3 or det J
/// (packModel, shaders/grid_field.glsl fieldValue).

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"

namespace xiray {

struct DirectOptions {
  IntegralOptions integral;
  /// Composited behind the volume (linear RGB in [0, 1]).
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  /// Newton per sample in float (DESIGN.md §4 float defaults).
  int maxIterations = 8;
  double residualTolerance = 1e-5;
  double xiSlack = 1e-6;
  /// Double-precision shaders (element buffers, face refinement, sample positions, Newton and
  /// the field in double); needs shaderFloat64. Newton then runs to DESIGN.md §4's double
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
};

/// The transfer function's points in the GPU layout (shaders/shared/direct.h GpuTransferPoint)
/// as a uniform texel buffer (two RGBA32F texels a point), read by
/// shaders/transfer_function.glsl; shared by the direct, proxy and resample modes.
Result<GpuBuffer> uploadTransferFunction(const VulkanContext& ctx, const TransferFunction& tf);

/// What the peeled modes (direct, proxy) set up per frame, the same for both: the transfer
/// function (validated, and stretched onto the field's range when it asks for rescale), the
/// resolved steps, and the per-pixel state, counter and transfer-function buffers, bound to the
/// kernel's kBindingDirectState, kBindingDirectCounters and kBindingTransferFunction.
struct PeeledFrame {
  TransferFunction transferFunction;
  ResolvedSteps steps;
  GpuBuffer transferPoints, pixelState, counters;

  /// The accumulated pixel states composited over `background` (core/integral.h finishRay).
  Image readImage(int width, int height, const Eigen::Vector3d& background) const;
};

/// Builds a PeeledFrame for width × height pixels with `counterCount` uint32 counters; errors
/// are prefixed with `mode` ("direct mode", "proxy mode").
Result<PeeledFrame> preparePeeledFrame(const VulkanContext& ctx, const Model& model,
                                       const ScalarFieldRef& field,
                                       const TransferFunction& transferFunction,
                                       const IntegralOptions& integral, int width, int height,
                                       size_t counterCount, const ComputeKernel& kernel,
                                       const std::string& mode);

/// The layer consumer of the peeled modes (direct, proxy): records `kernel` over width ×
/// height pixels for each peeled layer, sums its `counterCount` uint32 counters (zeroed
/// between layers) and stops the peeling once no pixel is active (counter kCounterActive).
/// `push` must outlive the consumer.
class PeeledLayerConsumer : public LayerConsumer {
 public:
  PeeledLayerConsumer(const ComputeKernel& kernel, const void* push, int width, int height,
                      GpuBuffer& counters, size_t counterCount);
  void record(VkCommandBuffer cmd, const PeelLayerImages& images, int layer) override;
  bool wantsMore() override;
  /// Counter `index` summed over the layers consumed so far.
  int64_t total(uint32_t index) const { return totals_[index]; }

 private:
  const ComputeKernel& kernel_;
  const void* push_;
  int width_, height_;
  GpuBuffer& counters_;
  std::vector<int64_t> totals_;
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
  ScalarFieldRef field_;
  std::unique_ptr<DepthPeeler> peeler_;
  ComputeKernel kernel_;
  GpuModelBuffers doubleBuffers_;  ///< the element buffers in double (hasDouble_)
  ComputeKernel kernelDouble_;
  bool hasDouble_ = false;
};

}  // namespace xiray
