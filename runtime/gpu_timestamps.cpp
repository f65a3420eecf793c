#include "runtime/gpu_timestamps.h"

#include <utility>

namespace xiray {

Result<GpuTimestamps> GpuTimestamps::create(const VulkanContext& ctx, uint32_t maxPasses) {
  if (ctx.timestampValidBits() == 0)
    return Error{"GPU timings on '" + ctx.deviceName() +
                 "': expected a queue with timestamps, found timestampValidBits = 0"};
  GpuTimestamps t;
  t.device_ = ctx.device();
  t.maxPasses_ = maxPasses;
  t.periodNs_ = ctx.timestampPeriodNs();
  t.validBits_ = ctx.timestampValidBits();
  auto info = vkStruct<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = 2 * maxPasses;
  if (Status s = vkCheck(vkCreateQueryPool(t.device_, &info, nullptr, &t.pool_),
                         "vkCreateQueryPool (timestamps)");
      !s)
    return Error{s.error()};
  return t;
}

GpuTimestamps::~GpuTimestamps() { release(); }

GpuTimestamps::GpuTimestamps(GpuTimestamps&& o) noexcept
    : device_(std::exchange(o.device_, VK_NULL_HANDLE)),
      pool_(std::exchange(o.pool_, VK_NULL_HANDLE)),
      maxPasses_(o.maxPasses_),
      periodNs_(o.periodNs_),
      validBits_(o.validBits_),
      names_(std::move(o.names_)) {}

GpuTimestamps& GpuTimestamps::operator=(GpuTimestamps&& o) noexcept {
  if (this != &o) {
    release();
    device_ = std::exchange(o.device_, VK_NULL_HANDLE);
    pool_ = std::exchange(o.pool_, VK_NULL_HANDLE);
    maxPasses_ = o.maxPasses_;
    periodNs_ = o.periodNs_;
    validBits_ = o.validBits_;
    names_ = std::move(o.names_);
  }
  return *this;
}

void GpuTimestamps::release() {
  if (device_ && pool_) vkDestroyQueryPool(device_, pool_, nullptr);
  device_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
}

void GpuTimestamps::reset(VkCommandBuffer cmd) {
  vkCmdResetQueryPool(cmd, pool_, 0, 2 * maxPasses_);
  names_.clear();
}

void GpuTimestamps::begin(VkCommandBuffer cmd, std::string name) {
  XIRAY_CHECK(names_.size() < maxPasses_);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_,
                      static_cast<uint32_t>(2 * names_.size()));
  names_.push_back(std::move(name));
}

void GpuTimestamps::end(VkCommandBuffer cmd) {
  XIRAY_CHECK(!names_.empty());
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_,
                      static_cast<uint32_t>(2 * names_.size() - 1));
}

Result<std::vector<PassTiming>> GpuTimestamps::read() const {
  std::vector<uint64_t> ticks(2 * names_.size());
  if (ticks.empty()) return std::vector<PassTiming>{};
  if (Status s = vkCheck(vkGetQueryPoolResults(device_, pool_, 0, static_cast<uint32_t>(ticks.size()),
                                               ticks.size() * sizeof(uint64_t), ticks.data(),
                                               sizeof(uint64_t),
                                               VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                         "vkGetQueryPoolResults (timestamps)");
      !s)
    return Error{s.error()};
  const uint64_t mask = validBits_ >= 64 ? ~uint64_t(0) : (uint64_t(1) << validBits_) - 1;
  std::vector<PassTiming> out;
  for (size_t i = 0; i < names_.size(); ++i) {
    const uint64_t dt = (ticks[2 * i + 1] - ticks[2 * i]) & mask;
    out.push_back({names_[i], static_cast<double>(dt) * periodNs_ * 1e-6});
  }
  return out;
}

}  // namespace xiray
