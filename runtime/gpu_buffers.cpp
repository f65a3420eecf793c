#include "runtime/gpu_buffers.h"

#include <algorithm>
#include <utility>

namespace xiray {

namespace {

Result<VkDeviceMemory> allocate(const VulkanContext& ctx, const VkMemoryRequirements& req,
                                VkMemoryPropertyFlags properties, const std::string& what) {
  Result<uint32_t> type = ctx.findMemoryType(req.memoryTypeBits, properties);
  if (!type) return Error{what + ": " + type.error()};
  auto info = vkStruct<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
  info.allocationSize = req.size;
  info.memoryTypeIndex = *type;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  if (Status s = vkCheck(vkAllocateMemory(ctx.device(), &info, nullptr, &memory),
                         what + ": vkAllocateMemory of " + std::to_string(req.size) + " bytes");
      !s)
    return Error{s.error()};
  return memory;
}

uint32_t texelBytes(VkFormat format) {
  switch (format) {
    case VK_FORMAT_R8G8B8A8_UNORM:
    case VK_FORMAT_R32_SFLOAT:
    case VK_FORMAT_R32_UINT:
    case VK_FORMAT_D32_SFLOAT: return 4;
    case VK_FORMAT_R32G32_UINT:
    case VK_FORMAT_R32G32_SFLOAT: return 8;
    case VK_FORMAT_R32G32B32A32_SFLOAT:
    case VK_FORMAT_R32G32B32A32_UINT: return 16;
    default: return 0;
  }
}

}  // namespace

Result<GpuBuffer> GpuBuffer::create(const VulkanContext& ctx, VkDeviceSize bytes,
                                    VkBufferUsageFlags usage) {
  GpuBuffer b;
  b.device_ = ctx.device();
  b.size_ = std::max<VkDeviceSize>(bytes, 4);
  auto info = vkStruct<VkBufferCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO);
  info.size = b.size_;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  const std::string what = "GPU buffer of " + std::to_string(b.size_) + " bytes";
  if (Status s = vkCheck(vkCreateBuffer(b.device_, &info, nullptr, &b.buffer_), what); !s)
    return Error{s.error()};
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(b.device_, b.buffer_, &req);
  Result<VkDeviceMemory> memory = allocate(
      ctx, req, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, what);
  if (!memory) return Error{memory.error()};
  b.memory_ = *memory;
  vkBindBufferMemory(b.device_, b.buffer_, b.memory_, 0);
  if (Status s = vkCheck(vkMapMemory(b.device_, b.memory_, 0, VK_WHOLE_SIZE, 0, &b.mapped_),
                         what + ": vkMapMemory");
      !s)
    return Error{s.error()};
  std::memset(b.mapped_, 0, b.size_);
  return b;
}

Result<GpuBuffer> GpuBuffer::createTexels(const VulkanContext& ctx, const void* data,
                                          size_t bytes, VkFormat format) {
  const uint32_t texel = texelBytes(format);
  XIRAY_CHECK(texel > 0);
  const size_t texels = std::max<size_t>(bytes / texel, 1);
  const uint32_t limit = ctx.properties().limits.maxTexelBufferElements;
  if (texels > limit)
    return Error{"texel buffer of " + std::to_string(texels) + " texels: the device '" +
                 ctx.deviceName() + "' takes at most " + std::to_string(limit) +
                 " (maxTexelBufferElements)"};
  Result<GpuBuffer> b = create(ctx, std::max<size_t>(bytes, texel),
                               VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  if (!b) return b;
  if (bytes > 0) std::memcpy(b->mapped_, data, bytes);
  auto info = vkStruct<VkBufferViewCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO);
  info.buffer = b->buffer_;
  info.format = format;
  info.offset = 0;
  info.range = VK_WHOLE_SIZE;
  if (Status s = vkCheck(vkCreateBufferView(b->device_, &info, nullptr, &b->view_),
                         "vkCreateBufferView of " + std::to_string(texels) + " texels");
      !s)
    return Error{s.error()};
  return b;
}

GpuBuffer::~GpuBuffer() { release(); }

GpuBuffer::GpuBuffer(GpuBuffer&& o) noexcept
    : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
      buffer_(std::exchange(o.buffer_, VK_NULL_HANDLE)),
      memory_(std::exchange(o.memory_, VK_NULL_HANDLE)),
      view_(std::exchange(o.view_, VK_NULL_HANDLE)),
      size_(std::exchange(o.size_, 0)),
      mapped_(std::exchange(o.mapped_, nullptr)) {}

GpuBuffer& GpuBuffer::operator=(GpuBuffer&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    view_ = std::exchange(o.view_, VK_NULL_HANDLE);
    size_ = std::exchange(o.size_, 0);
    mapped_ = std::exchange(o.mapped_, nullptr);
  }
  return *this;
}

void GpuBuffer::release() {
  if (!device_) return;
  if (view_) vkDestroyBufferView(device_, view_, nullptr);
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_) vkFreeMemory(device_, memory_, nullptr);  // unmaps implicitly
  device_ = VK_NULL_HANDLE;
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  view_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
}

Result<GpuImage> GpuImage::create2D(const VulkanContext& ctx, uint32_t width, uint32_t height,
                                    VkFormat format, VkImageUsageFlags usage,
                                    VkImageAspectFlags aspect) {
  GpuImage im;
  im.device_ = ctx.device();
  im.format_ = format;
  im.aspect_ = aspect;
  im.width_ = width;
  im.height_ = height;
  const std::string what = "GPU image " + std::to_string(width) + "x" + std::to_string(height) +
                           " format " + std::to_string(format);
  auto info = vkStruct<VkImageCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO);
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  if (Status s = vkCheck(vkCreateImage(im.device_, &info, nullptr, &im.image_), what); !s)
    return Error{s.error()};
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(im.device_, im.image_, &req);
  Result<VkDeviceMemory> memory = allocate(ctx, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, what);
  if (!memory) return Error{memory.error()};
  im.memory_ = *memory;
  vkBindImageMemory(im.device_, im.image_, im.memory_, 0);
  const VkImageUsageFlags viewUsages =
      VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
      VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_INPUT_ATTACHMENT_BIT;
  if ((usage & viewUsages) == 0) return im;  // transfer-only: no view
  auto viewInfo = vkStruct<VkImageViewCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO);
  viewInfo.image = im.image_;
  viewInfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
  viewInfo.format = format;
  viewInfo.subresourceRange = {aspect, 0, 1, 0, 1};
  if (Status s = vkCheck(vkCreateImageView(im.device_, &viewInfo, nullptr, &im.view_),
                         what + ": vkCreateImageView");
      !s)
    return Error{s.error()};
  return im;
}

GpuImage::~GpuImage() { release(); }

GpuImage::GpuImage(GpuImage&& o) noexcept
    : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
      image_(std::exchange(o.image_, VK_NULL_HANDLE)),
      view_(std::exchange(o.view_, VK_NULL_HANDLE)),
      memory_(std::exchange(o.memory_, VK_NULL_HANDLE)),
      format_(o.format_),
      aspect_(o.aspect_),
      width_(o.width_),
      height_(o.height_) {}

GpuImage& GpuImage::operator=(GpuImage&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    image_ = std::exchange(o.image_, VK_NULL_HANDLE);
    view_ = std::exchange(o.view_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    format_ = o.format_;
    aspect_ = o.aspect_;
    width_ = o.width_;
    height_ = o.height_;
  }
  return *this;
}

void GpuImage::release() {
  if (!device_) return;
  if (view_) vkDestroyImageView(device_, view_, nullptr);
  if (image_) vkDestroyImage(device_, image_, nullptr);
  if (memory_) vkFreeMemory(device_, memory_, nullptr);
  device_ = VK_NULL_HANDLE;
  view_ = VK_NULL_HANDLE;
  image_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
}

void GpuImage::transition(VkCommandBuffer cmd, VkImageLayout from, VkImageLayout to) const {
  auto b = vkStruct<VkImageMemoryBarrier>(VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER);
  b.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_MEMORY_READ_BIT | VK_ACCESS_MEMORY_WRITE_BIT;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image_;
  b.subresourceRange = {aspect_, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                       0, 0, nullptr, 0, nullptr, 1, &b);
}

void GpuImage::copyToBuffer(VkCommandBuffer cmd, const GpuBuffer& buffer) const {
  XIRAY_CHECK(buffer.size() >= VkDeviceSize(width_) * height_ * texelBytes(format_));
  VkBufferImageCopy region{};
  region.imageSubresource = {aspect_, 0, 0, 1};
  region.imageExtent = {width_, height_, 1};
  vkCmdCopyImageToBuffer(cmd, image_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, buffer.handle(), 1,
                         &region);
}

void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags srcStage, VkAccessFlags srcAccess,
                   VkPipelineStageFlags dstStage, VkAccessFlags dstAccess) {
  auto b = vkStruct<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
  b.srcAccessMask = srcAccess;
  b.dstAccessMask = dstAccess;
  vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 1, &b, 0, nullptr, 0, nullptr);
}

}  // namespace xiray
