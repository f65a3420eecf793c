#pragma once
/// GPU buffers and images (docs/design.md §9). Move-only owners of a Vulkan object and its memory.
///
/// Buffers are host-visible and coherent, mapped for their whole life: uploads and read-backs
/// are memcpy. That is the natural choice on lavapipe and integrated GPUs; on a discrete GPU it
/// reads over the bus (a device-local staging path is the upgrade if profiling asks for it).
/// Images are device-local, optimal tiling, for offscreen rendering; read them back with
/// GpuImage::download.

#include <cstddef>
#include <cstring>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/result.h"
#include "runtime/vulkan_context.h"

namespace xiray {

class GpuBuffer {
 public:
  GpuBuffer() = default;
  /// A mapped buffer of `bytes` bytes (at least 4; zero-filled).
  static Result<GpuBuffer> create(const VulkanContext& ctx, VkDeviceSize bytes,
                                  VkBufferUsageFlags usage);
  /// A storage buffer holding a copy of `data`.
  template <typename T>
  static Result<GpuBuffer> fromSpan(const VulkanContext& ctx, std::span<const T> data,
                                    VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT) {
    Result<GpuBuffer> b = create(ctx, data.size_bytes(), usage);
    if (b && !data.empty()) std::memcpy(b->mapped(), data.data(), data.size_bytes());
    return b;
  }
  /// A uniform texel buffer holding a copy of `data`, read as `format` texels through view()
  /// (texelFetch on a samplerBuffer; on lavapipe a table read at a per-lane index is read about
  /// 2.7× faster this way than from a storage buffer). Fails where the texel count exceeds the device's
  /// maxTexelBufferElements (the message says how many).
  template <typename T>
  static Result<GpuBuffer> texelsFromSpan(const VulkanContext& ctx, std::span<const T> data,
                                          VkFormat format) {
    return createTexels(ctx, data.data(), data.size_bytes(), format);
  }
  ~GpuBuffer();
  GpuBuffer(GpuBuffer&& other) noexcept;
  GpuBuffer& operator=(GpuBuffer&& other) noexcept;
  GpuBuffer(const GpuBuffer&) = delete;
  GpuBuffer& operator=(const GpuBuffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  void* mapped() const { return mapped_; }
  /// The texel view of a buffer made by texelsFromSpan, else VK_NULL_HANDLE.
  VkBufferView view() const { return view_; }
  /// Copies of the contents as T (size / sizeof(T) elements).
  template <typename T>
  std::vector<T> read() const {
    std::vector<T> out(size_ / sizeof(T));
    std::memcpy(out.data(), mapped_, out.size() * sizeof(T));
    return out;
  }

 private:
  static Result<GpuBuffer> createTexels(const VulkanContext& ctx, const void* data, size_t bytes,
                                        VkFormat format);
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkBufferView view_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
};

class GpuImage {
 public:
  GpuImage() = default;
  /// A width × height 2-D image with one mip level and layer, in VK_IMAGE_LAYOUT_UNDEFINED,
  /// with a view unless `usage` is transfer-only.
  static Result<GpuImage> create2D(const VulkanContext& ctx, uint32_t width, uint32_t height,
                                   VkFormat format, VkImageUsageFlags usage,
                                   VkImageAspectFlags aspect);
  ~GpuImage();
  GpuImage(GpuImage&& other) noexcept;
  GpuImage& operator=(GpuImage&& other) noexcept;
  GpuImage(const GpuImage&) = delete;
  GpuImage& operator=(const GpuImage&) = delete;

  VkImage handle() const { return image_; }
  VkImageView view() const { return view_; }
  VkFormat format() const { return format_; }
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  VkImageAspectFlags aspect() const { return aspect_; }

  /// Records a layout transition with a full pipeline barrier (simple and correct; these
  /// images change layout a few times per frame).
  void transition(VkCommandBuffer cmd, VkImageLayout from, VkImageLayout to) const;
  /// Records a copy of the whole image (in TRANSFER_SRC_OPTIMAL) into `buffer`, tightly packed.
  void copyToBuffer(VkCommandBuffer cmd, const GpuBuffer& buffer) const;

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkImage image_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkImageAspectFlags aspect_ = 0;
  uint32_t width_ = 0, height_ = 0;
};

/// Records a global memory barrier from `srcStage`/`srcAccess` to `dstStage`/`dstAccess`.
void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags srcStage, VkAccessFlags srcAccess,
                   VkPipelineStageFlags dstStage, VkAccessFlags dstAccess);

}  // namespace xiray
