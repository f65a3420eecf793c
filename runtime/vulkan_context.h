#pragma once
/// The Vulkan context (docs/design.md §9), modelled on vk-bootstrap: a builder with set_/request_/
/// require_ verbs, then one object that owns the instance, the chosen physical device, a logical
/// device with one queue that does graphics and compute, and a command pool. Headless: nothing
/// here needs a window; rendering goes to offscreen images that are read back
/// (runtime/gpu_buffers.h).
///
/// Device choice: a discrete GPU, else an integrated one, else a virtual one, else a CPU device
/// (Mesa lavapipe). A device-name override (substring, case-insensitive) picks one by name.
/// The environment can set both: XIRAY_VULKAN_DEVICE=<name>, XIRAY_VULKAN_VALIDATION=1.
/// Every failure (no loader, no device, a missing feature or layer) is a Result error that says
/// what was asked for and what was found.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/result.h"
#include "runtime/pipeline_cache.h"

namespace xiray {

/// A zeroed Vulkan info struct with its sType set: `auto info = vkStruct<VkBufferCreateInfo>(
/// VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO);`.
template <typename T>
T vkStruct(VkStructureType type) {
  T value{};
  value.sType = type;
  return value;
}

/// "VK_ERROR_OUT_OF_DEVICE_MEMORY (-2)".
std::string describeVkResult(VkResult result);
/// "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other".
const char* describeDeviceType(VkPhysicalDeviceType type);
/// Status of a Vulkan call: ok, or an error "<what>: <describeVkResult>".
Status vkCheck(VkResult result, const std::string& what);

/// One physical device as the loader reports it.
struct VulkanDeviceInfo {
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t apiVersion = 0;
  bool shaderFloat64 = false;
};

/// The physical devices of a Vulkan 1.2 instance (no validation), or why there is none.
Result<std::vector<VulkanDeviceInfo>> listVulkanDevices();

class VulkanContext;

class VulkanContextBuilder {
 public:
  VulkanContextBuilder& setApplicationName(std::string name);
  /// Use the device whose name contains `name` (case-insensitive); empty = automatic choice.
  VulkanContextBuilder& setDeviceName(std::string name);
  /// Enable VK_LAYER_KHRONOS_validation when it is installed (VulkanContext::validationEnabled
  /// tells whether it was).
  VulkanContextBuilder& requestValidation(bool request = true);
  /// Enable validation or fail when the layer is missing.
  VulkanContextBuilder& requireValidation(bool require = true);
  /// Fail unless the device has shaderFloat64 (double-precision shaders); it is enabled
  /// whenever the device has it, required or not.
  VulkanContextBuilder& requireShaderFloat64(bool require = true);
  /// The pipeline cache file (runtime/pipeline_cache.h); empty = in memory only. Default: the
  /// device's file in the user's cache folder (defaultPipelineCachePath).
  VulkanContextBuilder& setPipelineCachePath(std::filesystem::path path);
  /// Reads XIRAY_VULKAN_DEVICE (device name), XIRAY_VULKAN_VALIDATION (1 = request) and
  /// XIRAY_PIPELINE_CACHE (a file, or "off" for none).
  VulkanContextBuilder& fromEnvironment();
  /// Enables these instance extensions too (e.g. glfwGetRequiredInstanceExtensions for a
  /// window); build() fails naming an extension the loader does not offer.
  VulkanContextBuilder& addInstanceExtensions(std::vector<std::string> names);
  /// Enables this device extension; devices without it are rejected (with the reason).
  VulkanContextBuilder& addDeviceExtension(std::string name);
  /// Makes a surface for a window once the instance exists; the context owns it.
  using SurfaceFactory = std::function<Result<VkSurfaceKHR>(VkInstance)>;
  /// Presentation (the viewer): build() calls `createSurface` after creating the instance,
  /// requires the queue to present to that surface as well and enables VK_KHR_swapchain.
  /// The surface's instance extensions must be added with addInstanceExtensions.
  VulkanContextBuilder& requirePresentation(SurfaceFactory createSurface);

  Result<std::unique_ptr<VulkanContext>> build() const;

 private:
  std::string applicationName_ = "xiray";
  std::string deviceName_;
  bool requestValidation_ = false;
  bool requireValidation_ = false;
  bool requireFloat64_ = false;
  std::vector<std::string> instanceExtensions_;
  std::vector<std::string> deviceExtensions_;
  SurfaceFactory surfaceFactory_;
  std::optional<std::filesystem::path> pipelineCachePath_;
};

/// Owns every Vulkan object it creates; not copyable or movable (hold it by unique_ptr).
class VulkanContext {
 public:
  ~VulkanContext();
  VulkanContext(const VulkanContext&) = delete;
  VulkanContext& operator=(const VulkanContext&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physicalDevice() const { return physicalDevice_; }
  VkDevice device() const { return device_; }
  /// The queue that runs graphics, compute and transfers.
  VkQueue queue() const { return queue_; }
  uint32_t queueFamily() const { return queueFamily_; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const std::string& deviceName() const { return deviceName_; }
  VkPhysicalDeviceType deviceType() const { return properties_.deviceType; }
  /// Nanoseconds per timestamp tick (VkPhysicalDeviceLimits::timestampPeriod).
  double timestampPeriodNs() const { return properties_.limits.timestampPeriod; }
  /// Valid bits of the queue's timestamps; 0 = no timestamp support.
  uint32_t timestampValidBits() const { return timestampValidBits_; }
  /// shaderFloat64 is enabled: the double shader variants may be used.
  bool hasShaderFloat64() const { return float64_; }
  /// fragmentStoresAndAtomics is enabled (the depth peeling's gather pass needs it).
  bool hasFragmentStores() const { return fragmentStores_; }
  bool validationEnabled() const { return validation_; }
  /// Validation messages of severity error seen so far (0 without validation).
  int validationErrorCount() const { return validationErrors_; }
  /// The last validation error message, for test failure reports.
  const std::string& lastValidationError() const { return lastValidationError_; }
  /// The presentation surface (requirePresentation), or VK_NULL_HANDLE when headless.
  VkSurfaceKHR surface() const { return surface_; }
  /// "llvmpipe (LLVM 15.0.6, 256 bits) (CPU, Vulkan 1.3.230)".
  std::string describe() const;
  /// The pipeline cache every pipeline is created with; saved to its file when the context
  /// is destroyed (runtime/pipeline_cache.h).
  VkPipelineCache pipelineCache() const { return pipelineCache_->handle(); }
  const PipelineCache& pipelineCacheFile() const { return *pipelineCache_; }

  /// Memory type index with the bits of `typeBits` and all of `properties`.
  Result<uint32_t> findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags properties) const;

  /// Records commands with `record` into a fresh primary command buffer, submits it and waits.
  Status submitAndWait(const std::function<void(VkCommandBuffer)>& record) const;

 private:
  friend class VulkanContextBuilder;
  VulkanContext() = default;
  static VkBool32 VKAPI_PTR debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                          VkDebugUtilsMessageTypeFlagsEXT types,
                                          const VkDebugUtilsMessengerCallbackDataEXT* data,
                                          void* user);

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physicalDevice_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queueFamily_ = 0;
  VkCommandPool commandPool_ = VK_NULL_HANDLE;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  std::unique_ptr<PipelineCache> pipelineCache_;
  VkPhysicalDeviceProperties properties_{};
  std::string deviceName_;
  uint32_t timestampValidBits_ = 0;
  bool float64_ = false;
  bool fragmentStores_ = false;
  bool validation_ = false;
  int validationErrors_ = 0;
  std::string lastValidationError_;
};

}  // namespace xiray
