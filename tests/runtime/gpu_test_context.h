#pragma once
// The Vulkan context shared by the [gpu] tests of one executable. Without a Vulkan device the
// test FAILS with the builder's reason (docs/design.md §1: GPU tests never skip). Validation is
// requested (used when VK_LAYER_KHRONOS_validation is installed); tests check that it
// reported no error.
#include <memory>

#include <catch2/catch.hpp>

#include "runtime/vulkan_context.h"

namespace xiray::test {

inline const Result<std::unique_ptr<VulkanContext>>& gpuTestContextResult() {
  static const Result<std::unique_ptr<VulkanContext>> ctx = VulkanContextBuilder()
                                                                .setApplicationName("xiray_tests_gpu")
                                                                .requestValidation()
                                                                .fromEnvironment()
                                                                .build();
  return ctx;
}

inline VulkanContext& gpuTestContext() {
  const auto& ctx = gpuTestContextResult();
  if (!ctx) FAIL("no usable Vulkan device: " << ctx.error());
  return *ctx.value();
}

// Checks the validation layer reported no error so far.
inline void requireNoValidationErrors(const VulkanContext& ctx) {
  CAPTURE(ctx.lastValidationError());
  REQUIRE(ctx.validationErrorCount() == 0);
}

}  // namespace xiray::test
