#pragma once
/// The viewer's window (xiray-view): GLFW window, Vulkan swapchain and Dear ImGui on the
/// context the renderers share (VulkanContextBuilder::requirePresentation).
///
/// Each frame shows an Image (a render, any size: scaled to the window by nearest-pixel
/// lookup) under the ImGui panel: the image is converted to 8-bit, copied from a staging
/// buffer into the swapchain image, and ImGui draws over it. One frame in flight (the
/// renderers wait for their own work anyway). The swapchain format is UNORM, so the pixels
/// are shown as rendered, without a gamma curve, like the PNGs of xiray-render.

#include <memory>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/image.h"
#include "core/result.h"
#include "runtime/gpu_buffers.h"
#include "runtime/vulkan_context.h"

struct GLFWwindow;

namespace xiray {

struct WindowOptions {
  int width = 1024, height = 768;
  std::string title = "xiray-view";
  std::string deviceName;  ///< Vulkan device (substring); empty = automatic
};

class ViewerWindow {
 public:
  /// Opens the window and creates the context, swapchain and ImGui. Errors say what failed
  /// (no display, no Vulkan, no presentation support).
  static Result<std::unique_ptr<ViewerWindow>> create(const WindowOptions& options);
  ~ViewerWindow();
  ViewerWindow(const ViewerWindow&) = delete;
  ViewerWindow& operator=(const ViewerWindow&) = delete;

  const VulkanContext& context() const { return *context_; }
  GLFWwindow* handle() const { return window_; }
  bool shouldClose() const;
  /// Framebuffer size in pixels.
  int width() const { return extent_.width; }
  int height() const { return extent_.height; }

  /// Polls events and starts an ImGui frame.
  void beginFrame();
  /// Ends the ImGui frame and presents `image` (null: the background colour) under it. With
  /// `capture` set, the presented window (panel included) is read back into it.
  Status present(const Image* image, Image* capture = nullptr);

 private:
  ViewerWindow() = default;
  Status createSwapchain();
  void destroySwapchain();
  Status recreateSwapchain();

  GLFWwindow* window_ = nullptr;
  std::unique_ptr<VulkanContext> context_;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkSurfaceFormatKHR format_{};
  VkExtent2D extent_{0, 0};
  bool canCapture_ = false;
  uint32_t minImageCount_ = 2;
  std::vector<VkImage> images_;
  std::vector<VkImageView> views_;
  std::vector<VkFramebuffer> framebuffers_;
  VkRenderPass renderPass_ = VK_NULL_HANDLE;
  VkDescriptorPool descriptorPool_ = VK_NULL_HANDLE;
  VkCommandPool commandPool_ = VK_NULL_HANDLE;
  VkCommandBuffer commandBuffer_ = VK_NULL_HANDLE;
  VkSemaphore imageAvailable_ = VK_NULL_HANDLE;
  VkSemaphore renderFinished_ = VK_NULL_HANDLE;
  VkFence frameFence_ = VK_NULL_HANDLE;
  GpuBuffer staging_;
  GpuBuffer captureBuffer_;
  bool imguiGlfw_ = false, imguiVulkan_ = false;
  bool swizzle_ = false;  ///< swapchain is BGRA
};

}  // namespace xiray
