#include "runtime/segment_list.h"

#include <array>

#include "shaders/shared/direct.h"

namespace xiray {

namespace {

void computeBarrier(VkCommandBuffer cmd) {
  memoryBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT,
                VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT |
                    VK_ACCESS_INDIRECT_COMMAND_READ_BIT);
}

}  // namespace

Result<SegmentWorkList> SegmentWorkList::create(const VulkanContext& ctx) {
  const ResourceBinding bindings[] = {
      {gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE},
      {gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE},
      {gpu::kBindingDirectState, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingDirectCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingSegmentLists, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingSegmentItems, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};
  Result<ComputeKernel> collect =
      ComputeKernel::create(ctx, "segment_collect", bindings, sizeof(gpu::ConsumePush));
  if (!collect) return Error{"segment list: " + collect.error()};
  Result<GpuBuffer> lists = GpuBuffer::create(
      ctx, sizeof(gpu::SegmentLists),
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
          VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  if (!lists) return Error{"segment list: " + lists.error()};
  SegmentWorkList w;
  w.collect_ = std::move(*collect);
  w.lists_ = std::move(*lists);
  w.collect_.resources().setBuffer(gpu::kBindingSegmentLists, w.lists_);
  return w;
}

Status SegmentWorkList::prepare(const VulkanContext& ctx, int width, int height,
                                const PeeledFrame& frame, std::span<const SegmentListPass> passes) {
  const size_t pixels = size_t(width) * size_t(height);
  if (pixels > capacity_) {
    Result<GpuBuffer> items = GpuBuffer::create(ctx, pixels * sizeof(gpu::SegmentItem),
                                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    Result<GpuBuffer> fallbacks =
        GpuBuffer::create(ctx, pixels * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    if (!items) return Error{"segment list: " + items.error()};
    if (!fallbacks) return Error{"segment list: " + fallbacks.error()};
    items_ = std::move(*items);
    fallbacks_ = std::move(*fallbacks);
    capacity_ = pixels;
  }
  collect_.resources().setBuffer(gpu::kBindingSegmentItems, items_);
  collect_.resources().setBuffer(gpu::kBindingDirectState, frame.pixelState);
  collect_.resources().setBuffer(gpu::kBindingDirectCounters, frame.counters);
  for (const SegmentListPass& pass : passes) {
    pass.kernel->resources().setBuffer(gpu::kBindingSegmentLists, lists_);
    pass.kernel->resources().setBuffer(gpu::kBindingSegmentItems, items_);
    pass.kernel->resources().setBuffer(gpu::kBindingSegmentFallbacks, fallbacks_);
  }
  return Ok{};
}

void SegmentWorkList::record(VkCommandBuffer cmd, const PeelLayerImages& images,
                             const gpu::GpuCamera& camera,
                             std::span<const SegmentListPass> passes) const {
  gpu::SegmentLists empty{};
  empty.segmentDispatch = {0, 1, 1, 0};
  empty.fallbackDispatch = {0, 1, 1, 0};
  vkCmdUpdateBuffer(cmd, lists_.handle(), 0, sizeof(empty), &empty);
  computeBarrier(cmd);
  collect_.resources().setStorageImage(gpu::kBindingLayerIds, images.ids);
  collect_.resources().setStorageImage(gpu::kBindingLayerXiS, images.xiS);
  gpu::ConsumePush push{};
  push.camera = camera;
  const uint32_t g = gpu::kPeelWorkgroupSize;
  collect_.record(cmd, &push, (camera.size.x + g - 1) / g, (camera.size.y + g - 1) / g);
  for (const SegmentListPass& pass : passes) {
    computeBarrier(cmd);
    pass.kernel->resources().setStorageImage(gpu::kBindingLayerIds, images.ids);
    pass.kernel->resources().setStorageImage(gpu::kBindingLayerXiS, images.xiS);
    const VkDeviceSize offset = pass.list == SegmentListKind::Segments
                                    ? offsetof(gpu::SegmentLists, segmentDispatch)
                                    : offsetof(gpu::SegmentLists, fallbackDispatch);
    pass.kernel->recordIndirect(cmd, pass.push, lists_, offset);
  }
}

SegmentListConsumer::SegmentListConsumer(const SegmentWorkList& list,
                                         std::vector<SegmentListPass> passes,
                                         const gpu::GpuCamera& camera, GpuBuffer& counters,
                                         size_t counterCount)
    : PeeledLayerConsumer(*passes.front().kernel, passes.front().push, int(camera.size.x),
                          int(camera.size.y), counters, counterCount),
      list_(list),
      passes_(std::move(passes)),
      camera_(camera) {}

void SegmentListConsumer::record(VkCommandBuffer cmd, const PeelLayerImages& images, int) {
  list_.record(cmd, images, camera_, passes_);
}

}  // namespace xiray
