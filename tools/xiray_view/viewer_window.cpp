#include "tools/xiray_view/viewer_window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_vulkan.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace xiray {

namespace {

std::string glfwLastError;

void onGlfwError(int code, const char* description) {
  glfwLastError = "GLFW error " + std::to_string(code) + ": " + (description ? description : "");
}

void checkImguiVk(VkResult result) {
  // ImGui's backend reports its Vulkan results here; a failure there is a bug or a lost device.
  XIRAY_CHECK(result == VK_SUCCESS);
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to,
                  VkPipelineStageFlags srcStage, VkAccessFlags srcAccess,
                  VkPipelineStageFlags dstStage, VkAccessFlags dstAccess) {
  auto b = vkStruct<VkImageMemoryBarrier>(VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER);
  b.oldLayout = from;
  b.newLayout = to;
  b.srcAccessMask = srcAccess;
  b.dstAccessMask = dstAccess;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, srcStage, dstStage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

uint8_t toByte(float v) {
  return static_cast<uint8_t>(std::lround(255.0f * std::clamp(v, 0.0f, 1.0f)));
}

}  // namespace

Result<std::unique_ptr<ViewerWindow>> ViewerWindow::create(const WindowOptions& options) {
  std::unique_ptr<ViewerWindow> w(new ViewerWindow());
  glfwSetErrorCallback(onGlfwError);
  if (!glfwInit())
    return Error{
        "window: GLFW cannot initialise (expected a display: set DISPLAY or run under "
        "xvfb-run); " +
        glfwLastError};
  if (!glfwVulkanSupported())
    return Error{"window: GLFW found no Vulkan loader with surface support; " + glfwLastError};
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  w->window_ =
      glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!w->window_)
    return Error{"window: cannot create a " + std::to_string(options.width) + "x" +
                 std::to_string(options.height) + " window; " + glfwLastError};

  uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  if (!names) return Error{"window: GLFW lists no Vulkan surface extensions; " + glfwLastError};
  std::vector<std::string> extensions(names, names + count);
  GLFWwindow* window = w->window_;
  VulkanContextBuilder builder;
  builder.setApplicationName("xiray-view").fromEnvironment();
  if (!options.deviceName.empty()) builder.setDeviceName(options.deviceName);
  builder.addInstanceExtensions(extensions)
      .requirePresentation([window](VkInstance instance) -> Result<VkSurfaceKHR> {
        VkSurfaceKHR surface = VK_NULL_HANDLE;
        if (Status s = vkCheck(glfwCreateWindowSurface(instance, window, nullptr, &surface),
                               "glfwCreateWindowSurface");
            !s)
          return Error{s.error() + "; " + glfwLastError};
        return surface;
      });
  auto ctx = builder.build();
  if (!ctx) return Error{ctx.error()};
  w->context_ = std::move(*ctx);
  const VulkanContext& c = *w->context_;
  const VkDevice device = c.device();

  // Surface format: 8-bit UNORM (values shown as rendered).
  uint32_t formatCount = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(c.physicalDevice(), c.surface(), &formatCount, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(formatCount);
  vkGetPhysicalDeviceSurfaceFormatsKHR(c.physicalDevice(), c.surface(), &formatCount,
                                       formats.data());
  bool found = false;
  for (VkFormat want : {VK_FORMAT_B8G8R8A8_UNORM, VK_FORMAT_R8G8B8A8_UNORM})
    for (const VkSurfaceFormatKHR& f : formats)
      if (!found && f.format == want) {
        w->format_ = f;
        w->swizzle_ = want == VK_FORMAT_B8G8R8A8_UNORM;
        found = true;
      }
  if (!found)
    return Error{"window: expected a B8G8R8A8_UNORM or R8G8B8A8_UNORM surface format, found " +
                 std::to_string(formatCount) + " other format(s)"};

  // Render pass for ImGui over the copied image.
  VkAttachmentDescription attachment{};
  attachment.format = w->format_.format;
  attachment.samples = VK_SAMPLE_COUNT_1_BIT;
  attachment.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  attachment.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  attachment.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachment.initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  attachment.finalLayout = VK_IMAGE_LAYOUT_PRESENT_SRC_KHR;
  VkAttachmentReference colourRef{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &colourRef;
  VkSubpassDependency dependency{};
  dependency.srcSubpass = VK_SUBPASS_EXTERNAL;
  dependency.dstSubpass = 0;
  dependency.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dependency.dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dependency.dstAccessMask =
      VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  auto rp = vkStruct<VkRenderPassCreateInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO);
  rp.attachmentCount = 1;
  rp.pAttachments = &attachment;
  rp.subpassCount = 1;
  rp.pSubpasses = &subpass;
  rp.dependencyCount = 1;
  rp.pDependencies = &dependency;
  if (Status s = vkCheck(vkCreateRenderPass(device, &rp, nullptr, &w->renderPass_),
                         "vkCreateRenderPass (viewer)");
      !s)
    return Error{s.error()};

  auto poolInfo = vkStruct<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
  poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  poolInfo.queueFamilyIndex = c.queueFamily();
  if (Status s = vkCheck(vkCreateCommandPool(device, &poolInfo, nullptr, &w->commandPool_),
                         "vkCreateCommandPool (viewer)");
      !s)
    return Error{s.error()};
  auto alloc =
      vkStruct<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = w->commandPool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  if (Status s = vkCheck(vkAllocateCommandBuffers(device, &alloc, &w->commandBuffer_),
                         "vkAllocateCommandBuffers (viewer)");
      !s)
    return Error{s.error()};
  auto semaphoreInfo = vkStruct<VkSemaphoreCreateInfo>(VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO);
  auto fenceInfo = vkStruct<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
  fenceInfo.flags = VK_FENCE_CREATE_SIGNALED_BIT;
  if (Status s = vkCheck(vkCreateSemaphore(device, &semaphoreInfo, nullptr, &w->imageAvailable_),
                         "vkCreateSemaphore");
      !s)
    return Error{s.error()};
  if (Status s = vkCheck(vkCreateSemaphore(device, &semaphoreInfo, nullptr, &w->renderFinished_),
                         "vkCreateSemaphore");
      !s)
    return Error{s.error()};
  if (Status s =
          vkCheck(vkCreateFence(device, &fenceInfo, nullptr, &w->frameFence_), "vkCreateFence");
      !s)
    return Error{s.error()};
  VkDescriptorPoolSize poolSize{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
  auto dp = vkStruct<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
  dp.flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT;
  dp.maxSets = 16;
  dp.poolSizeCount = 1;
  dp.pPoolSizes = &poolSize;
  if (Status s = vkCheck(vkCreateDescriptorPool(device, &dp, nullptr, &w->descriptorPool_),
                         "vkCreateDescriptorPool (ImGui)");
      !s)
    return Error{s.error()};

  if (Status s = w->createSwapchain(); !s) return Error{s.error()};

  // Dear ImGui.
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the working directory
  ImGui::StyleColorsDark();
  if (!ImGui_ImplGlfw_InitForVulkan(w->window_, true))
    return Error{"window: ImGui GLFW backend failed to initialise"};
  w->imguiGlfw_ = true;
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = c.instance();
  info.PhysicalDevice = c.physicalDevice();
  info.Device = device;
  info.QueueFamily = c.queueFamily();
  info.Queue = c.queue();
  info.DescriptorPool = w->descriptorPool_;
  info.MinImageCount = w->minImageCount_;
  info.ImageCount = static_cast<uint32_t>(w->images_.size());
  info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  info.CheckVkResultFn = checkImguiVk;
  if (!ImGui_ImplVulkan_Init(&info, w->renderPass_))
    return Error{"window: ImGui Vulkan backend failed to initialise"};
  w->imguiVulkan_ = true;
  if (Status s =
          c.submitAndWait([](VkCommandBuffer cmd) { ImGui_ImplVulkan_CreateFontsTexture(cmd); });
      !s)
    return Error{"window: ImGui font upload: " + s.error()};
  ImGui_ImplVulkan_DestroyFontUploadObjects();
  return w;
}

Status ViewerWindow::createSwapchain() {
  const VulkanContext& c = *context_;
  VkSurfaceCapabilitiesKHR caps;
  if (Status s =
          vkCheck(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(c.physicalDevice(), c.surface(), &caps),
                  "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
      !s)
    return s;
  if (caps.currentExtent.width != 0xFFFFFFFFu) {
    extent_ = caps.currentExtent;
  } else {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    extent_.width = std::clamp<uint32_t>(fw, caps.minImageExtent.width, caps.maxImageExtent.width);
    extent_.height =
        std::clamp<uint32_t>(fh, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  if (extent_.width == 0 || extent_.height == 0) return Ok{};  // minimised
  const VkImageUsageFlags need =
      VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  if ((caps.supportedUsageFlags & need) != need)
    return Error{
        "swapchain: expected colour-attachment and transfer-destination usage, found "
        "usage flags " +
        std::to_string(caps.supportedUsageFlags)};
  canCapture_ = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;
  minImageCount_ = std::max(2u, caps.minImageCount);
  uint32_t imageCount = minImageCount_ + 1;
  if (caps.maxImageCount > 0) imageCount = std::min(imageCount, caps.maxImageCount);
  minImageCount_ = std::min(minImageCount_, imageCount);

  // Present mode: no vsync where offered (software rendering is far below the refresh rate).
  uint32_t modeCount = 0;
  vkGetPhysicalDeviceSurfacePresentModesKHR(c.physicalDevice(), c.surface(), &modeCount, nullptr);
  std::vector<VkPresentModeKHR> modes(modeCount);
  vkGetPhysicalDeviceSurfacePresentModesKHR(c.physicalDevice(), c.surface(), &modeCount,
                                            modes.data());
  VkPresentModeKHR mode = VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR want : {VK_PRESENT_MODE_IMMEDIATE_KHR, VK_PRESENT_MODE_MAILBOX_KHR})
    if (mode == VK_PRESENT_MODE_FIFO_KHR &&
        std::find(modes.begin(), modes.end(), want) != modes.end())
      mode = want;

  auto info = vkStruct<VkSwapchainCreateInfoKHR>(VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR);
  info.surface = c.surface();
  info.minImageCount = imageCount;
  info.imageFormat = format_.format;
  info.imageColorSpace = format_.colorSpace;
  info.imageExtent = extent_;
  info.imageArrayLayers = 1;
  info.imageUsage = need | (canCapture_ ? VK_IMAGE_USAGE_TRANSFER_SRC_BIT : 0);
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = caps.currentTransform;
  info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  if (!(caps.supportedCompositeAlpha & VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR))
    info.compositeAlpha = static_cast<VkCompositeAlphaFlagBitsKHR>(
        caps.supportedCompositeAlpha & (~caps.supportedCompositeAlpha + 1));
  info.presentMode = mode;
  info.clipped = VK_TRUE;
  const VkDevice device = c.device();
  if (Status s = vkCheck(vkCreateSwapchainKHR(device, &info, nullptr, &swapchain_),
                         "vkCreateSwapchainKHR");
      !s)
    return s;
  uint32_t n = 0;
  vkGetSwapchainImagesKHR(device, swapchain_, &n, nullptr);
  images_.resize(n);
  vkGetSwapchainImagesKHR(device, swapchain_, &n, images_.data());
  for (VkImage image : images_) {
    auto v = vkStruct<VkImageViewCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO);
    v.image = image;
    v.viewType = VK_IMAGE_VIEW_TYPE_2D;
    v.format = format_.format;
    v.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view = VK_NULL_HANDLE;
    if (Status s = vkCheck(vkCreateImageView(device, &v, nullptr, &view), "vkCreateImageView"); !s)
      return s;
    views_.push_back(view);
    auto fb = vkStruct<VkFramebufferCreateInfo>(VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO);
    fb.renderPass = renderPass_;
    fb.attachmentCount = 1;
    fb.pAttachments = &view;
    fb.width = extent_.width;
    fb.height = extent_.height;
    fb.layers = 1;
    VkFramebuffer framebuffer = VK_NULL_HANDLE;
    if (Status s =
            vkCheck(vkCreateFramebuffer(device, &fb, nullptr, &framebuffer), "vkCreateFramebuffer");
        !s)
      return s;
    framebuffers_.push_back(framebuffer);
  }
  const VkDeviceSize bytes = VkDeviceSize(extent_.width) * extent_.height * 4;
  auto staging = GpuBuffer::create(c, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
  if (!staging) return Error{staging.error()};
  staging_ = std::move(*staging);
  if (canCapture_) {
    auto capture = GpuBuffer::create(c, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    if (!capture) return Error{capture.error()};
    captureBuffer_ = std::move(*capture);
  }
  return Ok{};
}

void ViewerWindow::destroySwapchain() {
  const VkDevice device = context_->device();
  for (VkFramebuffer f : framebuffers_) vkDestroyFramebuffer(device, f, nullptr);
  for (VkImageView v : views_) vkDestroyImageView(device, v, nullptr);
  framebuffers_.clear();
  views_.clear();
  images_.clear();
  if (swapchain_) vkDestroySwapchainKHR(device, swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
  staging_ = GpuBuffer();
  captureBuffer_ = GpuBuffer();
}

Status ViewerWindow::recreateSwapchain() {
  vkDeviceWaitIdle(context_->device());
  destroySwapchain();
  if (Status s = createSwapchain(); !s) return s;
  if (imguiVulkan_) ImGui_ImplVulkan_SetMinImageCount(minImageCount_);
  return Ok{};
}

ViewerWindow::~ViewerWindow() {
  if (context_) {
    vkDeviceWaitIdle(context_->device());
    if (imguiVulkan_) ImGui_ImplVulkan_Shutdown();
    if (imguiGlfw_) ImGui_ImplGlfw_Shutdown();
    if (imguiVulkan_ || imguiGlfw_) ImGui::DestroyContext();
    const VkDevice device = context_->device();
    destroySwapchain();
    if (renderPass_) vkDestroyRenderPass(device, renderPass_, nullptr);
    if (descriptorPool_) vkDestroyDescriptorPool(device, descriptorPool_, nullptr);
    if (frameFence_) vkDestroyFence(device, frameFence_, nullptr);
    if (renderFinished_) vkDestroySemaphore(device, renderFinished_, nullptr);
    if (imageAvailable_) vkDestroySemaphore(device, imageAvailable_, nullptr);
    if (commandPool_) vkDestroyCommandPool(device, commandPool_, nullptr);
    context_.reset();
  }
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

bool ViewerWindow::shouldClose() const {
  return glfwWindowShouldClose(window_);
}

void ViewerWindow::beginFrame() {
  glfwPollEvents();
  ImGui_ImplVulkan_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
}

Status ViewerWindow::present(const Image* image, Image* capture) {
  ImGui::Render();
  ImDrawData* drawData = ImGui::GetDrawData();
  const VkDevice device = context_->device();
  int fw = 0, fh = 0;
  glfwGetFramebufferSize(window_, &fw, &fh);
  if (fw == 0 || fh == 0) return Ok{};  // minimised: nothing to show
  if (static_cast<uint32_t>(fw) != extent_.width || static_cast<uint32_t>(fh) != extent_.height ||
      !swapchain_)
    if (Status s = recreateSwapchain(); !s) return s;
  if (!swapchain_) return Ok{};
  if (capture && !canCapture_)
    return Error{"window capture: the swapchain does not offer transfer-source usage"};

  vkWaitForFences(device, 1, &frameFence_, VK_TRUE, UINT64_MAX);
  uint32_t index = 0;
  VkResult acquired = vkAcquireNextImageKHR(device, swapchain_, UINT64_MAX, imageAvailable_,
                                            VK_NULL_HANDLE, &index);
  if (acquired == VK_ERROR_OUT_OF_DATE_KHR) return recreateSwapchain();
  if (acquired != VK_SUBOPTIMAL_KHR)
    if (Status s = vkCheck(acquired, "vkAcquireNextImageKHR"); !s) return s;

  // The image, scaled to the window by nearest pixel, as 8-bit BGRA or RGBA.
  const int W = static_cast<int>(extent_.width), H = static_cast<int>(extent_.height);
  auto* out = static_cast<uint8_t*>(staging_.mapped());
  if (image && !image->empty()) {
    std::vector<int> column(W);
    for (int x = 0; x < W; ++x)
      column[x] = std::min(image->width() - 1, static_cast<int>((x + 0.5) * image->width() / W));
    for (int y = 0; y < H; ++y) {
      const int sy =
          std::min(image->height() - 1, static_cast<int>((y + 0.5) * image->height() / H));
      uint8_t* row = out + static_cast<size_t>(y) * W * 4;
      for (int x = 0; x < W; ++x) {
        const Rgba& p = image->at(column[x], sy);
        row[4 * x + 0] = toByte(swizzle_ ? p.b : p.r);
        row[4 * x + 1] = toByte(p.g);
        row[4 * x + 2] = toByte(swizzle_ ? p.r : p.b);
        row[4 * x + 3] = 255;
      }
    }
  } else {
    std::memset(out, 0, static_cast<size_t>(W) * H * 4);
  }

  VkCommandBuffer cmd = commandBuffer_;
  vkResetCommandBuffer(cmd, 0);
  auto begin = vkStruct<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cmd, &begin);
  const VkImage target = images_[index];
  imageBarrier(cmd, target, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
               VK_PIPELINE_STAGE_TRANSFER_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
               VK_ACCESS_TRANSFER_WRITE_BIT);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {extent_.width, extent_.height, 1};
  vkCmdCopyBufferToImage(cmd, staging_.handle(), target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                         &region);
  imageBarrier(cmd, target, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
               VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_TRANSFER_BIT,
               VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
               VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT);
  auto rpBegin = vkStruct<VkRenderPassBeginInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO);
  rpBegin.renderPass = renderPass_;
  rpBegin.framebuffer = framebuffers_[index];
  rpBegin.renderArea.extent = extent_;
  vkCmdBeginRenderPass(cmd, &rpBegin, VK_SUBPASS_CONTENTS_INLINE);
  ImGui_ImplVulkan_RenderDrawData(drawData, cmd);
  vkCmdEndRenderPass(cmd);
  if (capture) {
    imageBarrier(cmd, target, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                 VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT,
                 VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_ACCESS_TRANSFER_READ_BIT);
    vkCmdCopyImageToBuffer(cmd, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                           captureBuffer_.handle(), 1, &region);
    imageBarrier(cmd, target, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
                 VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT,
                 VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0);
    auto toHost = vkStruct<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
    toHost.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1,
                         &toHost, 0, nullptr, 0, nullptr);
  }
  vkEndCommandBuffer(cmd);

  const VkPipelineStageFlags waitStage = VK_PIPELINE_STAGE_TRANSFER_BIT;
  auto submit = vkStruct<VkSubmitInfo>(VK_STRUCTURE_TYPE_SUBMIT_INFO);
  submit.waitSemaphoreCount = 1;
  submit.pWaitSemaphores = &imageAvailable_;
  submit.pWaitDstStageMask = &waitStage;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd;
  submit.signalSemaphoreCount = 1;
  submit.pSignalSemaphores = &renderFinished_;
  vkResetFences(device, 1, &frameFence_);
  if (Status s = vkCheck(vkQueueSubmit(context_->queue(), 1, &submit, frameFence_),
                         "vkQueueSubmit (viewer frame)");
      !s)
    return s;
  if (capture) {
    vkWaitForFences(device, 1, &frameFence_, VK_TRUE, UINT64_MAX);
    *capture = Image(W, H);
    const auto* in = static_cast<const uint8_t*>(captureBuffer_.mapped());
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const uint8_t* p = in + (static_cast<size_t>(y) * W + x) * 4;
        const float r = (swizzle_ ? p[2] : p[0]) / 255.0f, b = (swizzle_ ? p[0] : p[2]) / 255.0f;
        capture->at(x, y) = {r, p[1] / 255.0f, b, 1.0f};
      }
  }
  auto presentInfo = vkStruct<VkPresentInfoKHR>(VK_STRUCTURE_TYPE_PRESENT_INFO_KHR);
  presentInfo.waitSemaphoreCount = 1;
  presentInfo.pWaitSemaphores = &renderFinished_;
  presentInfo.swapchainCount = 1;
  presentInfo.pSwapchains = &swapchain_;
  presentInfo.pImageIndices = &index;
  const VkResult presented = vkQueuePresentKHR(context_->queue(), &presentInfo);
  if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR)
    return recreateSwapchain();
  return vkCheck(presented, "vkQueuePresentKHR");
}

}  // namespace xiray
