// Transfer-function lookup: line-parallel twin of TransferFunction::lookup
// (core/transfer_function.cpp) on the points of `transferTexels`, declared by the including
// shader as a uniform samplerBuffer (RGBA32F, runtime/gpu_direct.cpp uploadTransferFunction):
// point i is texel 2i (r, g, b, a) and texel 2i + 1 (x, 0, 0, 0), shaders/shared/direct.h
// GpuTransferPoint; a texel buffer, not a storage buffer, as lavapipe reads it faster at a
// per-lane index.
#ifndef XIRAY_TRANSFER_FUNCTION_GLSL
#define XIRAY_TRANSFER_FUNCTION_GLSL

vec4 transferRgba(uint i) { return texelFetch(transferTexels, int(2u * i)); }
float transferX(uint i) { return texelFetch(transferTexels, int(2u * i + 1u)).x; }

vec4 transferLookup(float v, uint count) {
  if (isnan(v)) return vec4(0.0);
  if (v < transferX(0u)) return transferRgba(0u);
  if (v >= transferX(count - 1u)) return transferRgba(count - 1u);
  // First point with x > v; v lies in [x_{i-1}, x_i) with x_{i-1} < x_i.
  uint i = 1u;
  while (i < count - 1u && !(v < transferX(i))) ++i;
  float x0 = transferX(i - 1u), x1 = transferX(i);
  float t = (v - x0) / (x1 - x0);
  return (1.0 - t) * transferRgba(i - 1u) + t * transferRgba(i);
}

#endif
