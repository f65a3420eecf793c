#include "runtime/peeled_frame.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>

#include "core/preintegration.h"
#include "runtime/reference_renderer.h"
#include "shaders/shared/direct.h"

namespace xiray {

std::string walksCutShortMessage(const std::string& mode, int64_t count) {
  return mode + " mode: " + std::to_string(count) +
         " Newton walks along ray segments were cut short by the Vulkan driver's loop limit "
         "(lavapipe ends every loop of a kernel after 65,535 iterations per row of lanes), so "
         "the image would miss samples; expected every walk to reach its segment's end. Use a "
         "coarser --step, or a GPU device (--device)";
}

PeeledLayerConsumer::PeeledLayerConsumer(const ComputeKernel& kernel, const void* push,
                                         int width, int height, GpuBuffer& counters,
                                         size_t counterCount)
    : kernel_(kernel),
      push_(push),
      width_(width),
      height_(height),
      counters_(counters),
      totals_(counterCount, 0) {}

void PeeledLayerConsumer::record(VkCommandBuffer cmd, const PeelLayerImages& images, int) {
  kernel_.resources().setStorageImage(gpu::kBindingLayerIds, images.ids);
  kernel_.resources().setStorageImage(gpu::kBindingLayerXiS, images.xiS);
  const uint32_t g = gpu::kPeelWorkgroupSize;
  kernel_.record(cmd, push_, (uint32_t(width_) + g - 1) / g, (uint32_t(height_) + g - 1) / g);
}

bool PeeledLayerConsumer::wantsMore() {
  auto* c = static_cast<uint32_t*>(counters_.mapped());
  for (size_t i = 0; i < totals_.size(); ++i) totals_[i] += c[i];
  const bool active = c[gpu::kCounterActive] > 0;
  std::fill(c, c + totals_.size(), 0u);  // the GPU is idle between layers
  return active;
}

void warnIfFinerThanFloat(const std::string& mode, const std::string& field, double lo,
                          double hi) {
  const double scale = std::max(std::abs(lo), std::abs(hi));
  if (!(hi > lo) || hi - lo >= kFloatResolvableWidth * scale) return;
  static std::set<std::string> warned;
  char text[320];
  std::snprintf(text, sizeof text,
                "xiray: warning: %s: the field '%s' spans [%.9g, %.9g], %.2g of its magnitude: "
                "finer than the GPU's float field values resolve, so its colours show rounding "
                "noise; --mode reference renders it in double\n",
                mode.c_str(), field.c_str(), lo, hi, (hi - lo) / scale);
  if (warned.insert(text).second) std::fputs(text, stderr);
}

Result<PeeledFrame> preparePeeledFrame(const VulkanContext& ctx, const Model& model,
                                       const ScalarFieldRef& field,
                                       const TransferFunction& transferFunction,
                                       const IntegralOptions& integral, int width, int height,
                                       size_t counterCount, const ComputeKernel& kernel,
                                       PeeledFrameBuffers& buffers, const std::string& mode) {
  if (Status v = transferFunction.validate(); !v) return Error{mode + ": " + v.error()};
  TransferFunction tf = transferFunction;
  if (tf.rescale) {
    Result<std::pair<double, double>> range = scalarFieldRange(model, field);
    if (!range) return Error{mode + ": " + range.error()};
    warnIfFinerThanFloat(mode, field.label, range->first, range->second);
    tf = tf.rescaledTo(range->first, range->second);
  }
  Result<ResolvedSteps> steps = resolveSteps(model.bounds(), integral, tf);
  if (!steps) return Error{mode + ": " + steps.error()};

  const size_t pixels = size_t(width) * height;
  Result<GpuBuffer> tfBuffer = uploadTransferFunction(ctx, tf);
  if (!tfBuffer) return Error{mode + ": " + tfBuffer.error()};
  // The buffers of earlier frames where large enough, zeroed: the kernels start from empty
  // pixel states and counters.
  const auto zeroed = [&](GpuBuffer& buffer, VkDeviceSize bytes) -> Status {
    if (buffer.size() < bytes) {
      Result<GpuBuffer> grown = GpuBuffer::create(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
      if (!grown) return Error{mode + ": " + grown.error()};
      buffer = std::move(*grown);  // zero-filled
      return Ok{};
    }
    std::memset(buffer.mapped(), 0, bytes);
    return Ok{};
  };
  if (Status s = zeroed(buffers.pixelState, pixels * sizeof(gpu::DirectPixelState)); !s)
    return Error{s.error()};
  if (Status s = zeroed(buffers.counters, counterCount * sizeof(uint32_t)); !s)
    return Error{s.error()};
  PeeledFrame frame{std::move(tf), *steps, std::move(*tfBuffer), buffers.pixelState,
                    buffers.counters};
  frame.bindTo(kernel);
  return frame;
}

void PeeledFrame::bindTo(const ComputeKernel& kernel, bool withTransferFunction) const {
  if (withTransferFunction)
    kernel.resources().setTexelBuffer(gpu::kBindingTransferFunction, transferPoints);
  kernel.resources().setBuffer(gpu::kBindingDirectState, pixelState);
  kernel.resources().setBuffer(gpu::kBindingDirectCounters, counters);
}

Image PeeledFrame::readImage(int width, int height, const Eigen::Vector3d& background) const {
  const auto* states = static_cast<const gpu::DirectPixelState*>(pixelState.mapped());
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const gpu::vec4& a = states[size_t(y) * width + x].accumulated;
      const Eigen::Vector4d c = finishRay({a.x, a.y, a.z, a.w}, background);
      image.at(x, y) = {float(c[0]), float(c[1]), float(c[2]), float(c[3])};
    }
  return image;
}

Result<GpuBuffer> uploadTransferFunction(const VulkanContext& ctx, const TransferFunction& tf) {
  const PreintegrationTable table = buildPreintegrationTable(tf);
  std::vector<gpu::vec4> texels;
  texels.reserve(2 * tf.points.size() + 2 + table.cellMean.size() + table.prefix.size());
  const auto texel = [](const Eigen::Vector4d& v) {
    return gpu::vec4{float(v[0]), float(v[1]), float(v[2]), float(v[3])};
  };
  for (const TransferFunctionPoint& p : tf.points) {
    texels.push_back({float(p.r), float(p.g), float(p.b), float(p.a)});
    texels.push_back({float(p.x), 0, 0, 0});
  }
  texels.push_back({float(table.lo), float(table.cellsPerUnit), 0, 0});
  for (const Eigen::Vector4d& m : table.cellMean) texels.push_back(texel(m));
  for (const Eigen::Vector4d& p : table.prefix) texels.push_back(texel(p));
  return GpuBuffer::texelsFromSpan(ctx, std::span<const gpu::vec4>(texels),
                                   VK_FORMAT_R32G32B32A32_SFLOAT);
}

}  // namespace xiray
