#include "runtime/gpu_pipeline.h"

#include <utility>

#include "runtime/shader_library.h"

namespace xiray {

Result<PipelineResources> PipelineResources::create(const VulkanContext& ctx,
                                                    std::span<const ResourceBinding> bindings,
                                                    uint32_t pushConstantBytes,
                                                    VkShaderStageFlags stages) {
  PipelineResources r;
  r.device_ = ctx.device();
  r.stages_ = stages;
  r.pushBytes_ = pushConstantBytes;
  std::vector<VkDescriptorSetLayoutBinding> layoutBindings;
  std::vector<VkDescriptorPoolSize> sizes;
  for (const ResourceBinding& b : bindings) {
    layoutBindings.push_back({b.binding, b.type, 1, stages, nullptr});
    sizes.push_back({b.type, 1});
  }
  auto setInfo = vkStruct<VkDescriptorSetLayoutCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO);
  setInfo.bindingCount = static_cast<uint32_t>(layoutBindings.size());
  setInfo.pBindings = layoutBindings.data();
  if (Status s = vkCheck(vkCreateDescriptorSetLayout(r.device_, &setInfo, nullptr, &r.setLayout_),
                         "vkCreateDescriptorSetLayout");
      !s)
    return Error{s.error()};
  if (!sizes.empty()) {
    auto poolInfo = vkStruct<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
    poolInfo.maxSets = 1;
    poolInfo.poolSizeCount = static_cast<uint32_t>(sizes.size());
    poolInfo.pPoolSizes = sizes.data();
    if (Status s = vkCheck(vkCreateDescriptorPool(r.device_, &poolInfo, nullptr, &r.pool_),
                           "vkCreateDescriptorPool");
        !s)
      return Error{s.error()};
    auto alloc = vkStruct<VkDescriptorSetAllocateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO);
    alloc.descriptorPool = r.pool_;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &r.setLayout_;
    if (Status s = vkCheck(vkAllocateDescriptorSets(r.device_, &alloc, &r.set_),
                           "vkAllocateDescriptorSets");
        !s)
      return Error{s.error()};
  }
  VkPushConstantRange range{stages, 0, pushConstantBytes};
  auto layoutInfo = vkStruct<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
  layoutInfo.setLayoutCount = 1;
  layoutInfo.pSetLayouts = &r.setLayout_;
  layoutInfo.pushConstantRangeCount = pushConstantBytes > 0 ? 1 : 0;
  layoutInfo.pPushConstantRanges = &range;
  if (Status s = vkCheck(vkCreatePipelineLayout(r.device_, &layoutInfo, nullptr, &r.pipelineLayout_),
                         "vkCreatePipelineLayout");
      !s)
    return Error{s.error()};
  return r;
}

PipelineResources::~PipelineResources() { release(); }

PipelineResources::PipelineResources(PipelineResources&& o) noexcept
    : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
      setLayout_(std::exchange(o.setLayout_, VK_NULL_HANDLE)),
      pool_(std::exchange(o.pool_, VK_NULL_HANDLE)),
      set_(std::exchange(o.set_, VK_NULL_HANDLE)),
      pipelineLayout_(std::exchange(o.pipelineLayout_, VK_NULL_HANDLE)),
      stages_(o.stages_),
      pushBytes_(o.pushBytes_) {}

PipelineResources& PipelineResources::operator=(PipelineResources&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    setLayout_ = std::exchange(o.setLayout_, VK_NULL_HANDLE);
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    set_ = std::exchange(o.set_, VK_NULL_HANDLE);
    pipelineLayout_ = std::exchange(o.pipelineLayout_, VK_NULL_HANDLE);
    stages_ = o.stages_;
    pushBytes_ = o.pushBytes_;
  }
  return *this;
}

void PipelineResources::release() {
  if (!device_) return;
  if (pipelineLayout_) vkDestroyPipelineLayout(device_, pipelineLayout_, nullptr);
  if (pool_) vkDestroyDescriptorPool(device_, pool_, nullptr);  // frees the set
  if (setLayout_) vkDestroyDescriptorSetLayout(device_, setLayout_, nullptr);
  device_ = VK_NULL_HANDLE;
}

void PipelineResources::writeDescriptor(uint32_t binding, VkDescriptorType type,
                                        const VkDescriptorBufferInfo* buffer,
                                        const VkDescriptorImageInfo* image,
                                        const VkBufferView* texels) const {
  auto w = vkStruct<VkWriteDescriptorSet>(VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET);
  w.dstSet = set_;
  w.dstBinding = binding;
  w.descriptorCount = 1;
  w.descriptorType = type;
  w.pBufferInfo = buffer;
  w.pImageInfo = image;
  w.pTexelBufferView = texels;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void PipelineResources::setBuffer(uint32_t binding, const GpuBuffer& buffer) const {
  const VkDescriptorBufferInfo info{buffer.handle(), 0, VK_WHOLE_SIZE};
  writeDescriptor(binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &info, nullptr, nullptr);
}

void PipelineResources::setTexelBuffer(uint32_t binding, const GpuBuffer& buffer) const {
  const VkBufferView view = buffer.view();
  writeDescriptor(binding, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, nullptr, nullptr, &view);
}

void PipelineResources::setStorageImage(uint32_t binding, const GpuImage& image) const {
  const VkDescriptorImageInfo info{VK_NULL_HANDLE, image.view(), VK_IMAGE_LAYOUT_GENERAL};
  writeDescriptor(binding, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, nullptr, &info, nullptr);
}

void PipelineResources::bind(VkCommandBuffer cmd, VkPipelineBindPoint point,
                             const void* push) const {
  if (set_) vkCmdBindDescriptorSets(cmd, point, pipelineLayout_, 0, 1, &set_, 0, nullptr);
  if (push && pushBytes_ > 0) vkCmdPushConstants(cmd, pipelineLayout_, stages_, 0, pushBytes_, push);
}

Result<ComputeKernel> ComputeKernel::create(const VulkanContext& ctx, const std::string& shaderName,
                                            std::span<const ResourceBinding> bindings,
                                            uint32_t pushConstantBytes,
                                            std::span<const Specialisation> specialisations) {
  ComputeKernel k;
  k.device_ = ctx.device();
  Result<PipelineResources> resources =
      PipelineResources::create(ctx, bindings, pushConstantBytes, VK_SHADER_STAGE_COMPUTE_BIT);
  if (!resources) return Error{resources.error()};
  k.resources_ = std::move(*resources);
  Result<VkShaderModule> module = createShaderModule(ctx, shaderName);
  if (!module) return Error{module.error()};
  auto info = vkStruct<VkComputePipelineCreateInfo>(VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO);
  info.stage = vkStruct<VkPipelineShaderStageCreateInfo>(
      VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO);
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = *module;
  info.stage.pName = "main";
  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> values;
  for (const Specialisation& sp : specialisations) {
    entries.push_back({sp.id, static_cast<uint32_t>(values.size() * sizeof(uint32_t)),
                       sizeof(uint32_t)});
    values.push_back(sp.value);
  }
  VkSpecializationInfo specialisation{static_cast<uint32_t>(entries.size()), entries.data(),
                                      values.size() * sizeof(uint32_t), values.data()};
  if (!entries.empty()) info.stage.pSpecializationInfo = &specialisation;
  info.layout = k.resources_.layout();
  const VkResult result =
      vkCreateComputePipelines(k.device_, ctx.pipelineCache(), 1, &info, nullptr, &k.pipeline_);
  vkDestroyShaderModule(k.device_, *module, nullptr);
  if (Status s = vkCheck(result, "vkCreateComputePipelines '" + shaderName + "'"); !s)
    return Error{s.error()};
  return k;
}

ComputeKernel::~ComputeKernel() { release(); }

ComputeKernel::ComputeKernel(ComputeKernel&& o) noexcept
    : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
      resources_(std::move(o.resources_)),
      pipeline_(std::exchange(o.pipeline_, VK_NULL_HANDLE)) {}

ComputeKernel& ComputeKernel::operator=(ComputeKernel&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    resources_ = std::move(o.resources_);
    pipeline_ = std::exchange(o.pipeline_, VK_NULL_HANDLE);
  }
  return *this;
}

void ComputeKernel::release() {
  if (device_ && pipeline_) vkDestroyPipeline(device_, pipeline_, nullptr);
  device_ = VK_NULL_HANDLE;
  pipeline_ = VK_NULL_HANDLE;
}

void ComputeKernel::record(VkCommandBuffer cmd, const void* push, uint32_t groupsX,
                           uint32_t groupsY, uint32_t groupsZ) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  resources_.bind(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, push);
  vkCmdDispatch(cmd, groupsX, groupsY, groupsZ);
}

void ComputeKernel::recordIndirect(VkCommandBuffer cmd, const void* push,
                                   const GpuBuffer& arguments, VkDeviceSize offset) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  resources_.bind(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, push);
  vkCmdDispatchIndirect(cmd, arguments.handle(), offset);
}

}  // namespace xiray
