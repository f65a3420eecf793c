#pragma once
/// Pipeline plumbing shared by the compute kernels and the raster passes: one descriptor set
/// (set 0) with a fixed list of bindings, push constants, and a compute pipeline on top.
/// Move-only owners; destroy before the VulkanContext.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/result.h"
#include "runtime/gpu_buffers.h"
#include "runtime/vulkan_context.h"

namespace xiray {

/// One binding of set 0.
struct ResourceBinding {
  uint32_t binding = 0;
  VkDescriptorType type = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
};

/// Descriptor set layout + pool + one set + pipeline layout.
class PipelineResources {
 public:
  PipelineResources() = default;
  static Result<PipelineResources> create(const VulkanContext& ctx,
                                          std::span<const ResourceBinding> bindings,
                                          uint32_t pushConstantBytes, VkShaderStageFlags stages);
  ~PipelineResources();
  PipelineResources(PipelineResources&& o) noexcept;
  PipelineResources& operator=(PipelineResources&& o) noexcept;
  PipelineResources(const PipelineResources&) = delete;
  PipelineResources& operator=(const PipelineResources&) = delete;

  /// Points `binding` (a storage buffer) at `buffer`. Not while a submitted command uses it.
  void setBuffer(uint32_t binding, const GpuBuffer& buffer) const;
  /// Points `binding` (a uniform texel buffer) at the view of `buffer`
  /// (GpuBuffer::texelsFromSpan). Not while a submitted command uses it.
  void setTexelBuffer(uint32_t binding, const GpuBuffer& buffer) const;
  /// Points `binding` (a storage image) at `image`, which will be in VK_IMAGE_LAYOUT_GENERAL.
  void setStorageImage(uint32_t binding, const GpuImage& image) const;

  VkPipelineLayout layout() const { return pipelineLayout_; }
  VkDescriptorSet set() const { return set_; }
  VkShaderStageFlags stages() const { return stages_; }
  uint32_t pushConstantBytes() const { return pushBytes_; }
  /// Records vkCmdBindDescriptorSets (and push constants when `push` is not null).
  void bind(VkCommandBuffer cmd, VkPipelineBindPoint point, const void* push) const;

 private:
  void release();
  /// One descriptor of set 0: `type` with the one of buffer, image or texels it needs.
  void writeDescriptor(uint32_t binding, VkDescriptorType type,
                       const VkDescriptorBufferInfo* buffer, const VkDescriptorImageInfo* image,
                       const VkBufferView* texels) const;
  VkDevice device_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  VkPipelineLayout pipelineLayout_ = VK_NULL_HANDLE;
  VkShaderStageFlags stages_ = 0;
  uint32_t pushBytes_ = 0;
};

/// One specialisation constant of a kernel: the 32-bit `value` of `layout(constant_id = id)`
/// (shaders/shared/specialization.h). Constants a shader does not declare are ignored.
struct Specialisation {
  uint32_t id = 0;
  uint32_t value = 0;
};

/// A compute pipeline from an embedded shader with its resources.
class ComputeKernel {
 public:
  ComputeKernel() = default;
  /// The pipeline of `shaderName` with `specialisations` fixed at creation (VkSpecializationInfo;
  /// the shader's defaults for the constants not listed).
  static Result<ComputeKernel> create(const VulkanContext& ctx, const std::string& shaderName,
                                      std::span<const ResourceBinding> bindings,
                                      uint32_t pushConstantBytes,
                                      std::span<const Specialisation> specialisations = {});
  ~ComputeKernel();
  ComputeKernel(ComputeKernel&& o) noexcept;
  ComputeKernel& operator=(ComputeKernel&& o) noexcept;
  ComputeKernel(const ComputeKernel&) = delete;
  ComputeKernel& operator=(const ComputeKernel&) = delete;

  const PipelineResources& resources() const { return resources_; }
  /// Records bind + push constants (pushConstantBytes from `push`) + dispatch.
  void record(VkCommandBuffer cmd, const void* push, uint32_t groupsX, uint32_t groupsY = 1,
              uint32_t groupsZ = 1) const;
  /// Records bind + push constants + vkCmdDispatchIndirect of the VkDispatchIndirectCommand at
  /// `offset` in `arguments` (a buffer with VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT).
  void recordIndirect(VkCommandBuffer cmd, const void* push, const GpuBuffer& arguments,
                      VkDeviceSize offset) const;

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  PipelineResources resources_;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

}  // namespace xiray
