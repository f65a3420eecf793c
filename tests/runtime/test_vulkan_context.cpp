// Vulkan context, buffers, offscreen read-back and timestamps on whatever device the loader
// offers (lavapipe here). No device = failure, never a skip.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <vector>

#include <catch2/catch.hpp>

#include "runtime/depth_peeling.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/pipeline_cache.h"
#include "runtime/gpu_timestamps.h"
#include "runtime/shader_library.h"
#include "shaders/shared/peel.h"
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
  runner.run(gpu::kDiffBernstein, items, {});  // the shader JIT runs in the first dispatch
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

namespace {

std::vector<uint8_t> readBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeBytes(const std::filesystem::path& p, const std::vector<uint8_t>& bytes) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                           std::streamsize(bytes.size()));
}

/// A context of its own on the test device, with `path` as its pipeline cache file; one kernel
/// is created so that the cache has something to hold.
std::unique_ptr<VulkanContext> contextWithCache(const std::filesystem::path& path) {
  auto ctx = VulkanContextBuilder()
                 .setApplicationName("xiray_tests_gpu")
                 .fromEnvironment()
                 .setPipelineCachePath(path)
                 .build();
  if (!ctx) FAIL(ctx.error());
  auto kernel =
      ComputeKernel::create(**ctx, "peel_select", kPeelSelectBindings, sizeof(gpu::PeelPush));
  if (!kernel) FAIL(kernel.error());
  return std::move(*ctx);
}

}  // namespace

TEST_CASE("Pipeline cache: written at the end, read back, per device", "[gpu]") {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_pipeline_cache";
  std::filesystem::remove_all(dir);
  const auto path = dir / "sub" / "pipelines.bin";
  VkPhysicalDeviceProperties properties{};
  {
    auto ctx = contextWithCache(path);
    properties = ctx->properties();
    CHECK(ctx->pipelineCache() != VK_NULL_HANDLE);
    CHECK_FALSE(ctx->pipelineCacheFile().warning());
    CHECK(ctx->pipelineCacheFile().note().find("no file yet") != std::string::npos);
  }
  REQUIRE(std::filesystem::exists(path));  // the folder was created, the file written
  const std::vector<uint8_t> file = readBytes(path);
  REQUIRE(file.size() >= 20 + 32);
  CHECK(std::string(file.begin(), file.begin() + 8) == "XIRAYPC1");
  const std::span<const uint8_t> data(file.data() + 20, file.size() - 20);
  CHECK(pipelineCacheMismatch(data, properties).empty());
  CHECK(encodePipelineCacheFile(data) == file);
  {
    auto ctx = contextWithCache(path);
    CHECK_FALSE(ctx->pipelineCacheFile().warning());
    CAPTURE(ctx->pipelineCacheFile().note());
    CHECK(ctx->pipelineCacheFile().note().find("loaded " + std::to_string(data.size()) +
                                               " bytes") != std::string::npos);
  }
  // The default file names the device and the driver.
  const std::string name = defaultPipelineCachePath(properties).filename().string();
  char vendor[16];
  std::snprintf(vendor, sizeof vendor, "%08x", properties.vendorID);
  CHECK(name.find(std::string("pipelines-") + vendor) == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("Pipeline cache: a corrupt or foreign file is ignored with a warning and rebuilt",
          "[gpu]") {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_pipeline_cache_bad";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto path = dir / "pipelines.bin";
  VkPhysicalDeviceProperties properties{};
  { properties = contextWithCache(path)->properties(); }
  const std::vector<uint8_t> good = readBytes(path);
  REQUIRE(good.size() > 20);
  const std::vector<uint8_t> driverData(good.begin() + 20, good.end());

  std::vector<uint8_t> flipped = good;
  flipped.back() ^= 0x5a;
  std::vector<uint8_t> foreign = driverData;
  foreign[16] ^= 0xff;  // another pipelineCacheUUID
  std::vector<uint8_t> otherVendor = driverData;
  otherVendor[8] ^= 0x01;
  struct Case {
    const char* what;
    std::vector<uint8_t> bytes;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"empty", {}, "not an xiray pipeline cache"},
      {"random bytes", std::vector<uint8_t>(300, 0xab), "not an xiray pipeline cache"},
      {"truncated", std::vector<uint8_t>(good.begin(), good.end() - 3), "truncated"},
      {"a flipped byte", flipped, "damaged: stored crc32"},
      {"another driver's UUID", encodePipelineCacheFile(foreign), "another device or driver"},
      {"another vendor", encodePipelineCacheFile(otherVendor), "another device or driver"},
      {"a raw Vulkan blob", driverData, "not an xiray pipeline cache"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    writeBytes(path, c.bytes);
    {
      auto ctx = contextWithCache(path);
      CAPTURE(ctx->pipelineCacheFile().note());
      CHECK(ctx->pipelineCacheFile().warning());
      CHECK(ctx->pipelineCacheFile().note().find("ignored pipeline cache") != std::string::npos);
      CHECK(ctx->pipelineCacheFile().note().find(c.reason) != std::string::npos);
    }
    // Rewritten as a valid file for this device at the end.
    const std::vector<uint8_t> again = readBytes(path);
    REQUIRE(again.size() > 20);
    CHECK(std::string(again.begin(), again.begin() + 8) == "XIRAYPC1");
    CHECK(pipelineCacheMismatch(std::span<const uint8_t>(again.data() + 20, again.size() - 20),
                                properties)
              .empty());
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("Pipeline cache: XIRAY_PIPELINE_CACHE=off keeps it in memory", "[gpu]") {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_pipeline_cache_off";
  std::filesystem::remove_all(dir);
  // The caller's settings come back at the end.
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* chosen = std::getenv("XIRAY_PIPELINE_CACHE");
  const std::string oldXdg = xdg ? xdg : "", oldChosen = chosen ? chosen : "";
  ::setenv("XDG_CACHE_HOME", dir.c_str(), 1);
  ::setenv("XIRAY_PIPELINE_CACHE", "off", 1);
  {
    auto ctx = VulkanContextBuilder().fromEnvironment().build();
    if (!ctx) FAIL(ctx.error());
    CHECK((*ctx)->pipelineCacheFile().note() == "in memory only");
    CHECK((*ctx)->pipelineCache() != VK_NULL_HANDLE);
  }
  ::unsetenv("XIRAY_PIPELINE_CACHE");
  // (The driver may keep its own shader cache there, e.g. Mesa's mesa_shader_cache.)
  CHECK_FALSE(std::filesystem::exists(dir / "xiray"));
  {
    // Without the variable, the default file lands in $XDG_CACHE_HOME/xiray.
    auto ctx = VulkanContextBuilder().fromEnvironment().build();
    if (!ctx) FAIL(ctx.error());
    CHECK((*ctx)->pipelineCacheFile().path().parent_path() == dir / "xiray");
  }
  CHECK(std::filesystem::exists(dir / "xiray"));
  if (xdg) ::setenv("XDG_CACHE_HOME", oldXdg.c_str(), 1);
  else ::unsetenv("XDG_CACHE_HOME");
  if (chosen) ::setenv("XIRAY_PIPELINE_CACHE", oldChosen.c_str(), 1);
  std::filesystem::remove_all(dir);
}
