#pragma once
/// What the peeled modes (direct, proxy; runtime/gpu_direct.h, runtime/gpu_proxy.h) share per
/// frame: the transfer function on the device, the pixel states and counters, and the per-pixel
/// layer consumer. The segment work list (runtime/segment_list.h) builds on these.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/result.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/vulkan_context.h"

namespace xiray {

/// The transfer function's points in the GPU layout (shaders/shared/direct.h GpuTransferPoint)
/// as a uniform texel buffer (two RGBA32F texels a point), read by
/// shaders/transfer_function.glsl, followed by its pre-integration table
/// (core/preintegration.h, in the layout of shaders/preintegration.glsl); shared by the
/// direct, proxy and resample modes.
Result<GpuBuffer> uploadTransferFunction(const VulkanContext& ctx, const TransferFunction& tf);

/// A rescaled field range narrower than this fraction of its values' magnitude is finer than
/// the GPU modes' float field values resolve: a Bernstein sum in float is good to ~1e-6 of the
/// magnitude, so the colour map, stretched over the range, would move by more than 1/255.
inline constexpr double kFloatResolvableWidth = 3e-4;

/// Says once per field and range, on stderr, when a transfer function is rescaled onto a range
/// narrower than kFloatResolvableWidth of its magnitude (the magnitude of a unit vector field,
/// say): the GPU modes' images show rounding noise there; the reference's do not.
void warnIfFinerThanFloat(const std::string& mode, const std::string& field, double lo,
                          double hi);

/// The error of a frame in which `count` Newton walks were cut short by the driver's loop
/// limit (shaders/shared/direct.h kCounterWalksCutShort; docs/design.md "Limits of the GPU
/// runtime"): the peeled modes fail such a frame rather than return an incomplete picture.
std::string walksCutShortMessage(const std::string& mode, int64_t count);

/// What the peeled modes (direct, proxy) set up per frame, the same for both: the transfer
/// function (validated, and stretched onto the field's range when it asks for rescale), the
/// resolved steps, and the per-pixel state, counter and transfer-function buffers, bound to the
/// kernel's kBindingDirectState, kBindingDirectCounters and kBindingTransferFunction
/// (bindTo, for further kernels).
/// The per-pixel state and counter buffers of a peeled-mode renderer, kept between its frames
/// (grown on demand, zeroed per frame by preparePeeledFrame): allocating and faulting in the
/// 80 bytes a pixel anew took 44 ms of a 0.3 s proxy frame of the 512² heart on lavapipe.
struct PeeledFrameBuffers {
  GpuBuffer pixelState, counters;
};

struct PeeledFrame {
  TransferFunction transferFunction;
  ResolvedSteps steps;
  GpuBuffer transferPoints;
  /// The renderer's PeeledFrameBuffers, which must outlive the frame.
  GpuBuffer& pixelState;
  GpuBuffer& counters;

  /// Points `kernel`'s kBindingDirectState, kBindingDirectCounters and (when
  /// `withTransferFunction`) kBindingTransferFunction here.
  void bindTo(const ComputeKernel& kernel, bool withTransferFunction = true) const;
  /// The accumulated pixel states composited over `background` (core/integral.h finishRay).
  Image readImage(int width, int height, const Eigen::Vector3d& background) const;
};

/// Builds a PeeledFrame for width × height pixels with `counterCount` uint32 counters in
/// `buffers` (grown where too small, then zeroed); errors are prefixed with `mode` ("direct
/// mode", "proxy mode").
Result<PeeledFrame> preparePeeledFrame(const VulkanContext& ctx, const Model& model,
                                       const ScalarFieldRef& field,
                                       const TransferFunction& transferFunction,
                                       const IntegralOptions& integral, int width, int height,
                                       size_t counterCount, const ComputeKernel& kernel,
                                       PeeledFrameBuffers& buffers, const std::string& mode);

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

}  // namespace xiray
