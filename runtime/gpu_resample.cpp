#include "runtime/gpu_resample.h"

#include <cmath>
#include <cstring>

#include "runtime/depth_peeling.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_direct.h"
#include "runtime/peeled_frame.h"
#include "shaders/shared/direct.h"
#include "shaders/shared/resample.h"

namespace xiray {

namespace {

/// IEEE binary16 of a finite float, rounded to nearest (values beyond the half range saturate
/// to ±65504; subnormals flush to zero — grid values are field values, far from both).
uint16_t toHalf(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, 4);
  const uint16_t sign = uint16_t((bits >> 16) & 0x8000u);
  const float magnitude = std::fabs(value);
  if (!(magnitude >= 6.103515625e-05f)) return sign;  // below the smallest normal half, or NaN
  if (magnitude >= 65504.0f) return uint16_t(sign | 0x7bffu);
  int exponent;
  const float mantissa = std::frexp(magnitude, &exponent);  // magnitude = mantissa·2^exponent
  uint32_t m = uint32_t(std::lround((mantissa * 2.0f - 1.0f) * 1024.0f));
  int e = exponent - 1 + 15;
  if (m == 1024u) {
    m = 0;
    ++e;
  }
  if (e >= 31) return uint16_t(sign | 0x7bffu);
  return uint16_t(sign | (uint32_t(e) << 10) | m);
}

}  // namespace

Result<std::unique_ptr<ResampleRenderer>> ResampleRenderer::create(const VulkanContext& ctx,
                                                                   const ResampleGrid& grid,
                                                                   const Box3& modelBounds) {
  if (!grid.consistent())
    return Error{"resample mode: the grid is inconsistent (sizes, spacing or arrays)"};
  std::unique_ptr<ResampleRenderer> r(new ResampleRenderer(ctx));
  r->gridBox_ = grid.box();
  r->modelBounds_ = modelBounds;
  r->valueMin_ = grid.valueMin;
  r->valueMax_ = grid.valueMax;
  const VkDevice device = ctx.device();
  const auto limit = ctx.properties().limits.maxImageDimension3D;
  for (int a = 0; a < 3; ++a)
    if (uint32_t(grid.size[a]) > limit)
      return Error{"resample mode: grid size " + std::to_string(grid.size[a]) + " on axis " +
                   std::to_string(a) + " exceeds the device's maxImageDimension3D " +
                   std::to_string(limit)};

  VkFormatProperties props;
  vkGetPhysicalDeviceFormatProperties(ctx.physicalDevice(), VK_FORMAT_R32G32_SFLOAT, &props);
  const bool float32 =
      (props.optimalTilingFeatures & VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT) != 0;
  r->format_ = float32 ? VK_FORMAT_R32G32_SFLOAT : VK_FORMAT_R16G16_SFLOAT;
  const size_t texel = float32 ? 8 : 4;
  const size_t voxels = grid.voxelCount();

  Result<GpuBuffer> staging = GpuBuffer::create(ctx, voxels * texel,
                                                VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  if (!staging) return Error{"resample mode: staging buffer: " + staging.error()};
  if (float32) {
    auto* p = static_cast<float*>(staging->mapped());
    for (size_t v = 0; v < voxels; ++v) {
      p[2 * v] = float(grid.values[v]);
      p[2 * v + 1] = grid.inside[v] ? 1.0f : 0.0f;
    }
  } else {
    auto* p = static_cast<uint16_t*>(staging->mapped());
    for (size_t v = 0; v < voxels; ++v) {
      p[2 * v] = toHalf(float(grid.values[v]));
      p[2 * v + 1] = grid.inside[v] ? uint16_t(0x3c00u) : uint16_t(0);
    }
  }

  const std::string what = "resample mode: 3-D texture " + std::to_string(grid.size[0]) + "x" +
                           std::to_string(grid.size[1]) + "x" + std::to_string(grid.size[2]);
  auto info = vkStruct<VkImageCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO);
  info.imageType = VK_IMAGE_TYPE_3D;
  info.format = r->format_;
  info.extent = {uint32_t(grid.size[0]), uint32_t(grid.size[1]), uint32_t(grid.size[2])};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  if (Status s = vkCheck(vkCreateImage(device, &info, nullptr, &r->image_), what); !s)
    return Error{s.error()};
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device, r->image_, &req);
  Result<uint32_t> type = ctx.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (!type) return Error{what + ": " + type.error()};
  auto alloc = vkStruct<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = *type;
  if (Status s = vkCheck(vkAllocateMemory(device, &alloc, nullptr, &r->memory_),
                         what + ": vkAllocateMemory");
      !s)
    return Error{s.error()};
  vkBindImageMemory(device, r->image_, r->memory_, 0);
  auto viewInfo = vkStruct<VkImageViewCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO);
  viewInfo.image = r->image_;
  viewInfo.viewType = VK_IMAGE_VIEW_TYPE_3D;
  viewInfo.format = r->format_;
  viewInfo.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  if (Status s = vkCheck(vkCreateImageView(device, &viewInfo, nullptr, &r->view_),
                         what + ": vkCreateImageView");
      !s)
    return Error{s.error()};
  auto samplerInfo = vkStruct<VkSamplerCreateInfo>(VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO);
  samplerInfo.magFilter = VK_FILTER_LINEAR;
  samplerInfo.minFilter = VK_FILTER_LINEAR;
  samplerInfo.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  samplerInfo.addressModeU = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  samplerInfo.addressModeV = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  samplerInfo.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  samplerInfo.maxLod = 0.0f;
  if (Status s = vkCheck(vkCreateSampler(device, &samplerInfo, nullptr, &r->sampler_),
                         "resample mode: vkCreateSampler");
      !s)
    return Error{s.error()};

  const VkImage image = r->image_;
  Status upload = ctx.submitAndWait([&](VkCommandBuffer cmd) {
    auto b = vkStruct<VkImageMemoryBarrier>(VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER);
    b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    b.srcAccessMask = 0;
    b.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         0, 0, nullptr, 0, nullptr, 1, &b);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = info.extent;
    vkCmdCopyBufferToImage(cmd, staging->handle(), image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                           1, &region);
    b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    b.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    b.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    b.newLayout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 0, nullptr, 0, nullptr, 1, &b);
  });
  if (!upload) return Error{"resample mode: texture upload: " + upload.error()};

  // The default classification's kernel now, the other's on first use (kernelFor).
  if (Result<const ComputeKernel*> k = r->kernelFor(IntegralOptions{}.method); !k)
    return Error{k.error()};
  if (ctx.timestampValidBits() > 0) {
    Result<GpuTimestamps> t = GpuTimestamps::create(ctx, 1);
    if (!t) return Error{"resample mode: " + t.error()};
    r->timestamps_ = std::move(*t);
  }
  return r;
}

Result<const ComputeKernel*> ResampleRenderer::kernelFor(IntegrationMethod method) {
  std::optional<ComputeKernel>& slot = kernels_[static_cast<int>(method)];
  if (slot) return &*slot;
  const ResourceBinding bindings[] = {
      {gpu::kBindingResampleVolume, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER},
      {gpu::kBindingResampleOutput, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
      {gpu::kBindingResampleTransfer, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
      {gpu::kBindingResampleCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};
  const Specialisation integration{gpu::kSpecIntegration, static_cast<uint32_t>(method)};
  Result<ComputeKernel> k = ComputeKernel::create(ctx_, "resample", bindings,
                                                  sizeof(gpu::ResamplePush), {&integration, 1});
  if (!k) return Error{"resample mode: " + k.error()};
  VkDescriptorImageInfo imageInfo{sampler_, view_, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
  auto w = vkStruct<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
  w.dstSet = k->resources().set();
  w.dstBinding = gpu::kBindingResampleVolume;
  w.descriptorCount = 1;
  w.descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
  w.pImageInfo = &imageInfo;
  vkUpdateDescriptorSets(ctx_.device(), 1, &w, 0, nullptr);
  slot = std::move(*k);
  return &*slot;
}

ResampleRenderer::~ResampleRenderer() {
  const VkDevice device = ctx_.device();
  if (sampler_) vkDestroySampler(device, sampler_, nullptr);
  if (view_) vkDestroyImageView(device, view_, nullptr);
  if (image_) vkDestroyImage(device, image_, nullptr);
  if (memory_) vkFreeMemory(device, memory_, nullptr);
}

Result<Image> ResampleRenderer::render(const Camera& camera, int width, int height,
                                       const TransferFunction& transferFunction,
                                       const ResampleRenderOptions& options,
                                       ResampleStatistics* statistics) {
  if (width < 1 || height < 1)
    return Error{"resample mode: expected an image size >= 1x1, found " + std::to_string(width) +
                 "x" + std::to_string(height)};
  if (Status v = transferFunction.validate(); !v) return Error{"resample mode: " + v.error()};
  TransferFunction tf = transferFunction;
  if (tf.rescale) {
    warnIfFinerThanFloat("resample mode", "grid values", valueMin_, valueMax_);
    tf = tf.rescaledTo(valueMin_, valueMax_);
  }
  Result<ResolvedSteps> steps = resolveSteps(modelBounds_, options.integral, tf);
  if (!steps) return Error{"resample mode: " + steps.error()};

  const size_t pixels = size_t(width) * height;
  Result<GpuBuffer> tfBuffer = uploadTransferFunction(ctx_, tf);
  Result<GpuBuffer> output = GpuBuffer::create(ctx_, pixels * sizeof(gpu::vec4),
                                               VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  Result<GpuBuffer> counters = GpuBuffer::create(
      ctx_, gpu::kResampleCounterCount * sizeof(uint32_t), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  for (const Result<GpuBuffer>* b : {&tfBuffer, &output, &counters})
    if (!*b) return Error{"resample mode: " + b->error()};
  Result<const ComputeKernel*> made = kernelFor(steps->method);
  if (!made) return Error{made.error()};
  const ComputeKernel& kernel = **made;
  kernel.resources().setTexelBuffer(gpu::kBindingResampleTransfer, *tfBuffer);
  kernel.resources().setBuffer(gpu::kBindingResampleOutput, *output);
  kernel.resources().setBuffer(gpu::kBindingResampleCounters, *counters);

  gpu::ResamplePush push{};
  push.camera = toGpuCamera(camera, width, height);
  push.boxLo = {float(gridBox_.lo[0]), float(gridBox_.lo[1]), float(gridBox_.lo[2]), 0.0f};
  push.boxHi = {float(gridBox_.hi[0]), float(gridBox_.hi[1]), float(gridBox_.hi[2]), 0.0f};
  push.step = float(steps->step);
  push.stepRatio = float(steps->stepRatio);
  push.transferPointCount = gpu::uint(tf.points.size());

  const bool timed = ctx_.timestampValidBits() > 0;
  const uint32_t g = gpu::kResampleWorkgroupSize;
  Status run = ctx_.submitAndWait([&](VkCommandBuffer cmd) {
    if (timed) {
      timestamps_.reset(cmd);
      timestamps_.begin(cmd, "integrate");
    }
    kernel.record(cmd, &push, (uint32_t(width) + g - 1) / g, (uint32_t(height) + g - 1) / g);
    if (timed) timestamps_.end(cmd);
    memoryBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                  VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  });
  if (!run) return Error{"resample mode: " + run.error()};

  const auto* acc = static_cast<const gpu::vec4*>(output->mapped());
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const gpu::vec4& a = acc[size_t(y) * width + x];
      const Eigen::Vector4d c = finishRay({a.x, a.y, a.z, a.w}, options.background);
      image.at(x, y) = {float(c[0]), float(c[1]), float(c[2]), float(c[3])};
    }
  if (statistics) {
    const auto* c = static_cast<const uint32_t*>(counters->mapped());
    statistics->samples = c[gpu::kResampleCounterSamples];
    statistics->tested = c[gpu::kResampleCounterTested];
    statistics->raysHit = c[gpu::kResampleCounterRaysHit];
    statistics->passes.clear();
    if (timed) {
      Result<std::vector<PassTiming>> t = timestamps_.read();
      if (!t) return Error{"resample mode: " + t.error()};
      statistics->passes = *t;
    }
  }
  return image;
}

}  // namespace xiray
