// Vulkan context, buffers, offscreen read-back and timestamps on whatever device the loader
// offers (lavapipe here). No device = failure, never a skip.
#include <algorithm>
#include <cctype>
#include <cstring>

#include <catch2/catch.hpp>

#include "runtime/gpu_buffers.h"
#include "runtime/gpu_timestamps.h"
#include "runtime/shader_library.h"
#include "tests/runtime/differential_runner.h"
#include "tests/runtime/gpu_test_context.h"

using namespace xiray;

namespace {
int rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}
}  // namespace

TEST_CASE("Vulkan context: a device is chosen, best type first", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  INFO("device: " << ctx.describe() << ", validation " << ctx.validationEnabled());
  REQUIRE(!ctx.deviceName().empty());
  REQUIRE(ctx.device() != VK_NULL_HANDLE);
  REQUIRE(ctx.queue() != VK_NULL_HANDLE);
  REQUIRE(ctx.properties().apiVersion >= VK_API_VERSION_1_2);
  REQUIRE(ctx.timestampPeriodNs() > 0.0);
  Result<std::vector<VulkanDeviceInfo>> devices = listVulkanDevices();
  REQUIRE(devices.ok());
  REQUIRE(!devices->empty());
  int best = 0;
  bool listed = false;
  for (const VulkanDeviceInfo& d : *devices) {
    best = std::max(best, rank(d.type));
    listed = listed || d.name == ctx.deviceName();
  }
  REQUIRE(listed);
  if (std::getenv("XIRAY_VULKAN_DEVICE") == nullptr) REQUIRE(rank(ctx.deviceType()) == best);
}

TEST_CASE("Vulkan context: device-name override", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  SECTION("an unknown name is an error that lists the devices") {
    Result<std::unique_ptr<VulkanContext>> r =
        VulkanContextBuilder().setDeviceName("no-such-device-xyz").build();
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    REQUIRE(r.error().find("no-such-device-xyz") != std::string::npos);
    REQUIRE(r.error().find(ctx.deviceName()) != std::string::npos);
  }
  SECTION("a case-insensitive substring picks the device") {
    std::string part = ctx.deviceName().substr(0, std::min<size_t>(4, ctx.deviceName().size()));
    for (char& c : part) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    Result<std::unique_ptr<VulkanContext>> r = VulkanContextBuilder().setDeviceName(part).build();
    REQUIRE(r.ok());
    REQUIRE((*r)->deviceName() == ctx.deviceName());
  }
}

TEST_CASE("Vulkan context: a required feature is granted or named in the error", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<std::vector<VulkanDeviceInfo>> devices = listVulkanDevices();
  REQUIRE(devices.ok());
  const auto it = std::find_if(devices->begin(), devices->end(),
                               [&](const VulkanDeviceInfo& d) { return d.name == ctx.deviceName(); });
  REQUIRE(it != devices->end());
  Result<std::unique_ptr<VulkanContext>> r =
      VulkanContextBuilder().setDeviceName(ctx.deviceName()).requireShaderFloat64().build();
  if (it->shaderFloat64) {
    REQUIRE(r.ok());
    REQUIRE((*r)->hasShaderFloat64());
  } else {
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    REQUIRE(r.error().find("shaderFloat64") != std::string::npos);
  }
}

TEST_CASE("Vulkan context: unknown embedded shader names the ones there are", "[gpu]") {
  Result<EmbeddedShader> s = findShader("no_such_shader");
  REQUIRE(!s.ok());
  CAPTURE(s.error());
  REQUIRE(s.error().find("differential_f") != std::string::npos);
  REQUIRE(findShader("differential_f").ok());
}

TEST_CASE("Vulkan context: headless clear and read-back of an offscreen image", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const uint32_t w = 37, h = 19;  // odd sizes: no accidental row padding
  Result<GpuImage> image = GpuImage::create2D(
      ctx, w, h, VK_FORMAT_R32G32B32A32_SFLOAT,
      VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
  REQUIRE(image.ok());
  Result<GpuBuffer> readback =
      GpuBuffer::create(ctx, VkDeviceSize(w) * h * 16, VK_BUFFER_USAGE_TRANSFER_DST_BIT);
  REQUIRE(readback.ok());
  REQUIRE(ctx.submitAndWait([&](VkCommandBuffer cmd) {
                image->transition(cmd, VK_IMAGE_LAYOUT_UNDEFINED,
                                  VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
                const VkClearColorValue colour{{0.25f, 0.5f, 0.75f, 1.0f}};
                const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
                vkCmdClearColorImage(cmd, image->handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                     &colour, 1, &range);
                // A second clear of a sub-rectangle is not possible with vkCmdClearColorImage;
                // the uniform value is enough to prove the copy path and the layout.
                image->transition(cmd, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
                image->copyToBuffer(cmd, *readback);
              }).ok());
  const std::vector<float> px = readback->read<float>();
  REQUIRE(px.size() == size_t(w) * h * 4);
  for (size_t i = 0; i < px.size(); i += 4) {
    CAPTURE(i);
    REQUIRE(px[i] == 0.25f);
    REQUIRE(px[i + 1] == 0.5f);
    REQUIRE(px[i + 2] == 0.75f);
    REQUIRE(px[i + 3] == 1.0f);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Vulkan context: timestamp queries time a compute pass", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  REQUIRE(ctx.timestampValidBits() > 0);
  Model model;  // the Bernstein kernel reads no element
  test::DiffRunner runner(ctx, model, false);
  const int count = 1 << 16;
  std::vector<test::DiffItem> items(count);
  for (int i = 0; i < count; ++i) items[i] = {3.0, {double(i) / count, 0, 0}};
  Result<GpuTimestamps> timer = GpuTimestamps::create(ctx, 4);
  REQUIRE(timer.ok());
  const std::vector<double> out = runner.run(gpu::kDiffBernstein, items, {}, &*timer, "bernstein");
  Result<std::vector<PassTiming>> timings = timer->read();
  REQUIRE(timings.ok());
  REQUIRE(timings->size() == 1);
  REQUIRE((*timings)[0].name == "bernstein");
  CAPTURE((*timings)[0].milliseconds);
  REQUIRE((*timings)[0].milliseconds > 0.0);
  REQUIRE((*timings)[0].milliseconds < 10000.0);
  // The pass did run: B_3^3(t) = t³ at the last item.
  const double t = double(float(double(count - 1) / count));
  REQUIRE(out[(count - 1) * gpu::kDiffOutputStride + 3] == Approx(t * t * t).epsilon(1e-6));
  test::requireNoValidationErrors(ctx);
}
