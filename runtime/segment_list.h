#pragma once
/// The segment work list of the peeled modes (shaders/shared/segment_list.h; docs/proxy-rays.md
/// "Segment work list"): per layer, a cheap pass over the pixels pairs entries and exits and
/// lists the completed segments; the mode's kernel then runs over the list only, by indirect
/// dispatch, so pixels without a segment in a layer cost nothing there. Same images as the
/// per-pixel consumers (PeeledLayerConsumer): the same refinement, lookup and samples, in the
/// same order along every ray.

#include <cstdint>
#include <span>
#include <vector>

#include "core/result.h"
#include "runtime/depth_peeling.h"
#include "runtime/gpu_buffers.h"
#include "runtime/peeled_frame.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/vulkan_context.h"
#include "shaders/shared/segment_list.h"

namespace xiray {

/// The three list bindings, for the list kernels' PipelineResources.
inline constexpr ResourceBinding kSegmentListBindings[] = {
    {gpu::kBindingSegmentLists, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingSegmentItems, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingSegmentFallbacks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};

/// Which list a list kernel runs over.
enum class SegmentListKind { Segments, Fallbacks };

/// A list kernel of a mode (created with kSegmentListBindings among its bindings) and its push
/// constants, which must stay alive while the frame is peeled.
struct SegmentListPass {
  const ComputeKernel* kernel = nullptr;
  const void* push = nullptr;
  SegmentListKind list = SegmentListKind::Segments;
};

/// The collect kernel and the list buffers of one renderer.
class SegmentWorkList {
 public:
  SegmentWorkList() = default;
  static Result<SegmentWorkList> create(const VulkanContext& ctx);

  /// Sizes the lists for width × height pixels (one item per pixel: a pixel completes at most
  /// one segment per layer) and points the collect kernel and every pass's kernel at the
  /// lists, and the collect kernel at the frame's pixel state and counters.
  Status prepare(const VulkanContext& ctx, int width, int height, const PeeledFrame& frame,
                 std::span<const SegmentListPass> passes);

  /// Records one layer: reset the lists, collect, then each pass by indirect dispatch.
  void record(VkCommandBuffer cmd, const PeelLayerImages& images, const gpu::GpuCamera& camera,
              std::span<const SegmentListPass> passes) const;

 private:
  ComputeKernel collect_;
  GpuBuffer lists_, items_, fallbacks_;
  size_t capacity_ = 0;
};

/// The layer consumer of a peeled mode on the work list: counters and the stop test as
/// PeeledLayerConsumer's.
class SegmentListConsumer : public PeeledLayerConsumer {
 public:
  SegmentListConsumer(const SegmentWorkList& list, std::vector<SegmentListPass> passes,
                      const gpu::GpuCamera& camera, GpuBuffer& counters, size_t counterCount);
  void record(VkCommandBuffer cmd, const PeelLayerImages& images, int layer) override;

 private:
  const SegmentWorkList& list_;
  std::vector<SegmentListPass> passes_;
  gpu::GpuCamera camera_;
};

}  // namespace xiray
