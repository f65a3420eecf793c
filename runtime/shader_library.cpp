#include "runtime/shader_library.h"

#include <cstring>

namespace xiray {

Result<EmbeddedShader> findShader(const std::string& name) {
  std::string known;
  for (const EmbeddedShader& s : embeddedShaders()) {
    if (name == s.name) return s;
    known += (known.empty() ? "" : ", ") + std::string(s.name);
  }
  return Error{"embedded shaders: expected one named '" + name + "', found only " + known};
}

Result<VkShaderModule> createShaderModule(const VulkanContext& ctx, const std::string& name) {
  Result<EmbeddedShader> shader = findShader(name);
  if (!shader) return Error{shader.error()};
  auto info = vkStruct<VkShaderModuleCreateInfo>(VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO);
  info.codeSize = shader->words * sizeof(uint32_t);
  info.pCode = shader->code;
  VkShaderModule module = VK_NULL_HANDLE;
  if (Status s = vkCheck(vkCreateShaderModule(ctx.device(), &info, nullptr, &module),
                         "vkCreateShaderModule '" + name + "'");
      !s)
    return Error{s.error()};
  return module;
}

}  // namespace xiray
