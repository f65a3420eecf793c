#ifndef XIRAY_SHADERS_SHARED_COMMON_H
#define XIRAY_SHADERS_SHARED_COMMON_H
/// The GLSL∩C++ subset used by every header in shaders/shared/ (docs/conventions.md "C++ and
/// GLSL"). C++ sees the types below in namespace xiray::gpu with std430 sizes and alignments;
/// GLSL sees its own built-in types. Constants are written XIRAY_CONST(type, name, value) so
/// both languages get a compile-time constant from one line. XIRAY_CONST_REAL(name, value) is
/// a real constant of the double C++ code and the float GLSL code: double in C++ and float in
/// GLSL (where a double kernel compares with it, the float converts), so neither side rounds
/// the other's value.

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>

namespace xiray::gpu {
using uint = std::uint32_t;
struct alignas(16) vec4 {
  float x = 0, y = 0, z = 0, w = 0;
};
struct alignas(16) uvec4 {
  uint x = 0, y = 0, z = 0, w = 0;
};
static_assert(sizeof(vec4) == 16 && alignof(vec4) == 16);
static_assert(sizeof(uvec4) == 16 && alignof(uvec4) == 16);
}  // namespace xiray::gpu

#define XIRAY_GPU_BEGIN namespace xiray::gpu {
#define XIRAY_GPU_END }
#define XIRAY_CONST(type, name, value) inline constexpr type name = value
#define XIRAY_CONST_REAL(name, value) inline constexpr double name = value
#else
#define XIRAY_GPU_BEGIN
#define XIRAY_GPU_END
#define XIRAY_CONST(type, name, value) const type name = value
#define XIRAY_CONST_REAL(name, value) const float name = value
#endif

#endif
