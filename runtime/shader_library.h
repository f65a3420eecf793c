#pragma once
/// The SPIR-V embedded in the binary (cmake/EmbedSpirv.cmake compiles shaders/*.comp|vert|frag
/// at build time; the generated embedded_shaders.cpp lists them) and shader modules made from it.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <vulkan/vulkan.h>

#include "core/result.h"
#include "runtime/vulkan_context.h"

namespace xiray {

struct EmbeddedShader {
  const char* name;  ///< as in runtime/CMakeLists.txt, e.g. "differential_f"
  const uint32_t* code;
  size_t words;
};

/// Every embedded shader (defined in the generated embedded_shaders.cpp).
std::span<const EmbeddedShader> embeddedShaders();

/// The embedded shader called `name`; the error lists the names there are.
Result<EmbeddedShader> findShader(const std::string& name);

/// A shader module from the embedded shader `name`; the caller destroys it.
Result<VkShaderModule> createShaderModule(const VulkanContext& ctx, const std::string& name);

}  // namespace xiray
