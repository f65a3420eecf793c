#pragma once
/// Per-pass GPU timings from Vulkan timestamp queries (docs/design.md §9). A pool of 2·maxPasses
/// queries; each pass writes a timestamp at its start and end, and read() converts the ticks
/// with timestampPeriod into milliseconds.

#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/result.h"
#include "runtime/vulkan_context.h"

namespace xiray {

struct PassTiming {
  std::string name;
  double milliseconds = 0.0;
};

class GpuTimestamps {
 public:
  GpuTimestamps() = default;
  /// Fails where the queue has no timestamps (timestampValidBits = 0).
  static Result<GpuTimestamps> create(const VulkanContext& ctx, uint32_t maxPasses);
  ~GpuTimestamps();
  GpuTimestamps(GpuTimestamps&& o) noexcept;
  GpuTimestamps& operator=(GpuTimestamps&& o) noexcept;
  GpuTimestamps(const GpuTimestamps&) = delete;
  GpuTimestamps& operator=(const GpuTimestamps&) = delete;

  /// Records the reset of every query and forgets the passes; call at the start of a command
  /// buffer, outside a render pass.
  void reset(VkCommandBuffer cmd);
  /// Records the start of pass `name` (after all earlier work). Checks maxPasses.
  void begin(VkCommandBuffer cmd, std::string name);
  /// Records the end of the pass begun last.
  void end(VkCommandBuffer cmd);
  /// After the command buffer completed: the passes in order with their durations.
  Result<std::vector<PassTiming>> read() const;

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  uint32_t maxPasses_ = 0;
  double periodNs_ = 1.0;
  uint32_t validBits_ = 64;
  std::vector<std::string> names_;
};

}  // namespace xiray
