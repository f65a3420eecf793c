#include "runtime/vulkan_context.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace xiray {

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string versionString(uint32_t v) {
  std::ostringstream s;
  s << VK_API_VERSION_MAJOR(v) << '.' << VK_API_VERSION_MINOR(v) << '.' << VK_API_VERSION_PATCH(v);
  return s.str();
}

// Preference of the automatic choice (docs/design.md §9): higher is better.
int typeRank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

bool layerAvailable(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  for (const VkLayerProperties& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

Result<VkInstance> createInstance(const std::string& applicationName, bool validation,
                                  const VkDebugUtilsMessengerCreateInfoEXT* messengerInfo,
                                  const std::vector<std::string>& extraExtensions = {}) {
  uint32_t loaderVersion = VK_API_VERSION_1_0;
  if (vkEnumerateInstanceVersion(&loaderVersion) != VK_SUCCESS ||
      loaderVersion < VK_API_VERSION_1_2)
    return Error{"Vulkan loader: expected instance version >= 1.2, found " +
                 versionString(loaderVersion)};
  auto app = vkStruct<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
  app.pApplicationName = applicationName.c_str();
  app.pEngineName = "xiray";
  app.apiVersion = VK_API_VERSION_1_2;
  auto info = vkStruct<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
  info.pApplicationInfo = &app;
  const char* layers[] = {kValidationLayer};
  const char* extensions[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
  if (validation) {
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = layers;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = extensions;
    info.pNext = messengerInfo;
  }
  // Extra extensions (presentation): checked against the loader's list first.
  std::vector<const char*> allExtensions;
  if (!extraExtensions.empty()) {
    uint32_t count = 0;
    vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> offered(count);
    vkEnumerateInstanceExtensionProperties(nullptr, &count, offered.data());
    for (const std::string& name : extraExtensions) {
      bool found = false;
      for (const VkExtensionProperties& e : offered)
        if (name == e.extensionName) found = true;
      if (!found)
        return Error{"vkCreateInstance: expected instance extension " + name +
                     ", found it missing from the loader's " + std::to_string(count) +
                     " extensions"};
      allExtensions.push_back(name.c_str());
    }
    if (validation) allExtensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    info.enabledExtensionCount = static_cast<uint32_t>(allExtensions.size());
    info.ppEnabledExtensionNames = allExtensions.data();
  }
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult result = vkCreateInstance(&info, nullptr, &instance);
  if (result == VK_ERROR_INCOMPATIBLE_DRIVER)
    return Error{"vkCreateInstance (Vulkan 1.2): expected a Vulkan driver, found none "
                 "(VK_ERROR_INCOMPATIBLE_DRIVER; install mesa-vulkan-drivers for lavapipe, or "
                 "check VK_ICD_FILENAMES)"};
  if (Status s = vkCheck(result, "vkCreateInstance (Vulkan 1.2)"); !s) return Error{s.error()};
  return instance;
}

std::vector<VkPhysicalDevice> physicalDevices(VkInstance instance) {
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(instance, &count, devices.data());
  return devices;
}

VulkanDeviceInfo deviceInfo(VkPhysicalDevice device) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(device, &p);
  VkPhysicalDeviceFeatures f;
  vkGetPhysicalDeviceFeatures(device, &f);
  return {p.deviceName, p.deviceType, p.apiVersion, f.shaderFloat64 == VK_TRUE};
}

// A queue family with graphics and compute (the spec guarantees transfer on it), or -1.
int graphicsComputeFamily(VkPhysicalDevice device) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  for (uint32_t i = 0; i < count; ++i) {
    const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    if ((families[i].queueFlags & need) == need) return static_cast<int>(i);
  }
  return -1;
}

// The first family of graphicsComputeFamily's kind that can also present to `surface`, or -1.
int presentingFamily(VkPhysicalDevice device, VkSurfaceKHR surface) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(device, &count, families.data());
  for (uint32_t i = 0; i < count; ++i) {
    const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    VkBool32 present = VK_FALSE;
    if ((families[i].queueFlags & need) == need &&
        vkGetPhysicalDeviceSurfaceSupportKHR(device, i, surface, &present) == VK_SUCCESS &&
        present == VK_TRUE)
      return static_cast<int>(i);
  }
  return -1;
}

// The first of `names` the device does not offer, or empty.
std::string missingDeviceExtension(VkPhysicalDevice device, const std::vector<std::string>& names) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> offered(count);
  vkEnumerateDeviceExtensionProperties(device, nullptr, &count, offered.data());
  for (const std::string& name : names) {
    bool found = false;
    for (const VkExtensionProperties& e : offered)
      if (name == e.extensionName) found = true;
    if (!found) return name;
  }
  return {};
}

std::string listNames(const std::vector<VkPhysicalDevice>& devices) {
  std::string s;
  for (VkPhysicalDevice d : devices) {
    const VulkanDeviceInfo info = deviceInfo(d);
    if (!s.empty()) s += ", ";
    s += "'" + info.name + "' (" + describeDeviceType(info.type) + ")";
  }
  return s;
}

}  // namespace

std::string describeVkResult(VkResult result) {
  const char* name = "VkResult";
  switch (result) {
#define XIRAY_VK_CASE(r) \
  case r: name = #r; break;
    XIRAY_VK_CASE(VK_SUCCESS)
    XIRAY_VK_CASE(VK_NOT_READY)
    XIRAY_VK_CASE(VK_TIMEOUT)
    XIRAY_VK_CASE(VK_INCOMPLETE)
    XIRAY_VK_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    XIRAY_VK_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    XIRAY_VK_CASE(VK_ERROR_INITIALIZATION_FAILED)
    XIRAY_VK_CASE(VK_ERROR_DEVICE_LOST)
    XIRAY_VK_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    XIRAY_VK_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    XIRAY_VK_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    XIRAY_VK_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    XIRAY_VK_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    XIRAY_VK_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    XIRAY_VK_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    XIRAY_VK_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef XIRAY_VK_CASE
    default: break;
  }
  return std::string(name) + " (" + std::to_string(static_cast<int>(result)) + ")";
}

const char* describeDeviceType(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

Status vkCheck(VkResult result, const std::string& what) {
  if (result == VK_SUCCESS) return Ok{};
  return Error{what + ": " + describeVkResult(result)};
}

Result<std::vector<VulkanDeviceInfo>> listVulkanDevices() {
  Result<VkInstance> instance = createInstance("xiray", false, nullptr);
  if (!instance) return Error{instance.error()};
  std::vector<VulkanDeviceInfo> infos;
  for (VkPhysicalDevice d : physicalDevices(*instance)) infos.push_back(deviceInfo(d));
  vkDestroyInstance(*instance, nullptr);
  return infos;
}

VulkanContextBuilder& VulkanContextBuilder::setApplicationName(std::string name) {
  applicationName_ = std::move(name);
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::setDeviceName(std::string name) {
  deviceName_ = std::move(name);
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::requestValidation(bool request) {
  requestValidation_ = request;
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::requireValidation(bool require) {
  requireValidation_ = require;
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::requireShaderFloat64(bool require) {
  requireFloat64_ = require;
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::addInstanceExtensions(std::vector<std::string> names) {
  for (std::string& n : names) instanceExtensions_.push_back(std::move(n));
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::addDeviceExtension(std::string name) {
  deviceExtensions_.push_back(std::move(name));
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::requirePresentation(SurfaceFactory createSurface) {
  surfaceFactory_ = std::move(createSurface);
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::setPipelineCachePath(std::filesystem::path path) {
  pipelineCachePath_ = std::move(path);
  return *this;
}
VulkanContextBuilder& VulkanContextBuilder::fromEnvironment() {
  if (const char* name = std::getenv("XIRAY_VULKAN_DEVICE"); name && *name) deviceName_ = name;
  if (const char* v = std::getenv("XIRAY_VULKAN_VALIDATION"); v && std::strcmp(v, "1") == 0)
    requestValidation_ = true;
  if (const char* v = std::getenv("XIRAY_PIPELINE_CACHE"); v && *v)
    pipelineCachePath_ = std::strcmp(v, "off") == 0 || std::strcmp(v, "0") == 0
                             ? std::filesystem::path()
                             : std::filesystem::path(v);
  return *this;
}

Result<std::unique_ptr<VulkanContext>> VulkanContextBuilder::build() const {
  std::unique_ptr<VulkanContext> ctx(new VulkanContext());
  const bool haveLayer = layerAvailable(kValidationLayer);
  if (requireValidation_ && !haveLayer)
    return Error{std::string("Vulkan validation: expected layer ") + kValidationLayer +
                 ", found it missing (Debian package vulkan-validationlayers)"};
  ctx->validation_ = (requestValidation_ || requireValidation_) && haveLayer;

  auto messengerInfo = vkStruct<VkDebugUtilsMessengerCreateInfoEXT>(
      VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT);
  messengerInfo.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                                  VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                              VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  messengerInfo.pfnUserCallback = &VulkanContext::debugCallback;
  messengerInfo.pUserData = ctx.get();

  Result<VkInstance> instance =
      createInstance(applicationName_, ctx->validation_, &messengerInfo, instanceExtensions_);
  if (!instance) return Error{instance.error()};
  ctx->instance_ = *instance;
  std::vector<std::string> deviceExtensions = deviceExtensions_;
  if (surfaceFactory_) {
    Result<VkSurfaceKHR> surface = surfaceFactory_(ctx->instance_);
    if (!surface) return Error{surface.error()};
    ctx->surface_ = *surface;
    deviceExtensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  }
  if (ctx->validation_) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(ctx->instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (create) create(ctx->instance_, &messengerInfo, nullptr, &ctx->messenger_);
  }

  // Choose the device.
  const std::vector<VkPhysicalDevice> devices = physicalDevices(ctx->instance_);
  if (devices.empty())
    return Error{"Vulkan: expected at least one physical device, found none "
                 "(install mesa-vulkan-drivers for lavapipe, or check VK_ICD_FILENAMES)"};
  VkPhysicalDevice chosen = VK_NULL_HANDLE;
  int chosenRank = -1;
  std::string rejected;
  for (VkPhysicalDevice d : devices) {
    const VulkanDeviceInfo info = deviceInfo(d);
    if (!deviceName_.empty() && lower(info.name).find(lower(deviceName_)) == std::string::npos)
      continue;
    std::string why;
    if (info.apiVersion < VK_API_VERSION_1_2)
      why = "Vulkan " + versionString(info.apiVersion) + " < 1.2";
    else if (graphicsComputeFamily(d) < 0)
      why = "no queue family with graphics and compute";
    else if (requireFloat64_ && !info.shaderFloat64)
      why = "shaderFloat64 was required and is missing";
    else if (const std::string missing = missingDeviceExtension(d, deviceExtensions);
             !missing.empty())
      why = "device extension " + missing + " is missing";
    else if (ctx->surface_ && presentingFamily(d, ctx->surface_) < 0)
      why = "no queue family with graphics and compute presents to the window surface";
    if (!why.empty()) {
      rejected += (rejected.empty() ? "" : "; ") + ("'" + info.name + "': " + why);
      continue;
    }
    if (typeRank(info.type) > chosenRank) {
      chosen = d;
      chosenRank = typeRank(info.type);
    }
  }
  if (chosen == VK_NULL_HANDLE) {
    if (!deviceName_.empty() && rejected.empty())
      return Error{"Vulkan: expected a device whose name contains '" + deviceName_ +
                   "', found " + listNames(devices)};
    return Error{"Vulkan: no suitable device among " + listNames(devices) + " (" + rejected + ")"};
  }
  ctx->physicalDevice_ = chosen;
  vkGetPhysicalDeviceProperties(chosen, &ctx->properties_);
  ctx->deviceName_ = ctx->properties_.deviceName;
  ctx->queueFamily_ = static_cast<uint32_t>(ctx->surface_ ? presentingFamily(chosen, ctx->surface_)
                                                           : graphicsComputeFamily(chosen));
  {
    uint32_t count = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(chosen, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(chosen, &count, families.data());
    ctx->timestampValidBits_ = families[ctx->queueFamily_].timestampValidBits;
  }

  // Logical device: one queue, the features the shaders use where present.
  VkPhysicalDeviceFeatures available;
  vkGetPhysicalDeviceFeatures(chosen, &available);
  VkPhysicalDeviceFeatures enabled{};
  enabled.shaderFloat64 = available.shaderFloat64;
  enabled.fragmentStoresAndAtomics = available.fragmentStoresAndAtomics;
  // rg32ui / rgba32f storage images of the depth peeling (shaders/peel_select.comp).
  enabled.shaderStorageImageExtendedFormats = available.shaderStorageImageExtendedFormats;
  ctx->float64_ = available.shaderFloat64 == VK_TRUE;
  ctx->fragmentStores_ = available.fragmentStoresAndAtomics == VK_TRUE;
  const float priority = 1.0f;
  auto queueInfo = vkStruct<VkDeviceQueueCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO);
  queueInfo.queueFamilyIndex = ctx->queueFamily_;
  queueInfo.queueCount = 1;
  queueInfo.pQueuePriorities = &priority;
  auto deviceInfoCreate = vkStruct<VkDeviceCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO);
  deviceInfoCreate.queueCreateInfoCount = 1;
  deviceInfoCreate.pQueueCreateInfos = &queueInfo;
  deviceInfoCreate.pEnabledFeatures = &enabled;
  std::vector<const char*> extensionNames;
  for (const std::string& e : deviceExtensions) extensionNames.push_back(e.c_str());
  deviceInfoCreate.enabledExtensionCount = static_cast<uint32_t>(extensionNames.size());
  deviceInfoCreate.ppEnabledExtensionNames = extensionNames.empty() ? nullptr : extensionNames.data();
  if (Status s = vkCheck(vkCreateDevice(chosen, &deviceInfoCreate, nullptr, &ctx->device_),
                         "vkCreateDevice on '" + ctx->deviceName_ + "'");
      !s)
    return Error{s.error()};
  vkGetDeviceQueue(ctx->device_, ctx->queueFamily_, 0, &ctx->queue_);

  auto poolInfo = vkStruct<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
  poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  poolInfo.queueFamilyIndex = ctx->queueFamily_;
  if (Status s = vkCheck(vkCreateCommandPool(ctx->device_, &poolInfo, nullptr, &ctx->commandPool_),
                         "vkCreateCommandPool");
      !s)
    return Error{s.error()};

  Result<PipelineCache> cache = PipelineCache::open(
      ctx->device_, ctx->properties_,
      pipelineCachePath_ ? *pipelineCachePath_ : defaultPipelineCachePath(ctx->properties_));
  if (!cache) return Error{cache.error()};
  if (cache->warning()) std::fprintf(stderr, "xiray: warning: %s\n", cache->note().c_str());
  ctx->pipelineCache_ = std::make_unique<PipelineCache>(std::move(*cache));
  return ctx;
}

VulkanContext::~VulkanContext() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    if (pipelineCache_) {
      // What this run compiled is kept for the next one; failing to keep it is no error.
      if (Status s = pipelineCache_->save(); !s)
        std::fprintf(stderr, "xiray: warning: the pipeline cache was not saved: %s\n",
                     s.error().c_str());
      pipelineCache_.reset();
    }
    if (commandPool_) vkDestroyCommandPool(device_, commandPool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (surface_) vkDestroySurfaceKHR(instance_, surface_, nullptr);
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

VkBool32 VKAPI_PTR VulkanContext::debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                void* user) {
  auto* ctx = static_cast<VulkanContext*>(user);
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    ++ctx->validationErrors_;
    ctx->lastValidationError_ = data && data->pMessage ? data->pMessage : "(no message)";
  }
  return VK_FALSE;
}

std::string VulkanContext::describe() const {
  return deviceName_ + " (" + describeDeviceType(properties_.deviceType) + ", Vulkan " +
         versionString(properties_.apiVersion) + ")";
}

Result<uint32_t> VulkanContext::findMemoryType(uint32_t typeBits,
                                               VkMemoryPropertyFlags properties) const {
  VkPhysicalDeviceMemoryProperties memory;
  vkGetPhysicalDeviceMemoryProperties(physicalDevice_, &memory);
  for (uint32_t i = 0; i < memory.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (memory.memoryTypes[i].propertyFlags & properties) == properties)
      return i;
  return Error{"Vulkan memory on '" + deviceName_ + "': expected a memory type with flags " +
               std::to_string(properties) + " among type bits " + std::to_string(typeBits) +
               ", found none"};
}

Status VulkanContext::submitAndWait(const std::function<void(VkCommandBuffer)>& record) const {
  auto alloc = vkStruct<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = commandPool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  if (Status s = vkCheck(vkAllocateCommandBuffers(device_, &alloc, &cmd), "vkAllocateCommandBuffers");
      !s)
    return s;
  auto begin = vkStruct<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cmd, &begin);
  record(cmd);
  Status status = vkCheck(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
  VkFence fence = VK_NULL_HANDLE;
  if (status) {
    auto fenceInfo = vkStruct<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
    status = vkCheck(vkCreateFence(device_, &fenceInfo, nullptr, &fence), "vkCreateFence");
  }
  if (status) {
    auto submit = vkStruct<VkSubmitInfo>(VK_STRUCTURE_TYPE_SUBMIT_INFO);
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    status = vkCheck(vkQueueSubmit(queue_, 1, &submit, fence), "vkQueueSubmit");
  }
  if (status)
    status = vkCheck(vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  if (fence) vkDestroyFence(device_, fence, nullptr);
  vkFreeCommandBuffers(device_, commandPool_, 1, &cmd);
  return status;
}

}  // namespace xiray
