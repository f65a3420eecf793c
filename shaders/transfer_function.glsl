// Transfer-function lookup: twin of TransferFunction::lookup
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
  // First point with x > v (std::upper_bound, as the C++): a binary search in [1, count − 1],
  // log2(count) steps in every lane (a linear scan costs a row of lanes its largest index);
  // v lies in [x_{i-1}, x_i) with x_{i-1} < x_i.
  uint lo = 1u, hi = count - 1u;
  while (lo < hi) {
    uint mid = (lo + hi) / 2u;
    if (v < transferX(mid))
      hi = mid;
    else
      lo = mid + 1u;
  }
  uint i = lo;
  float x0 = transferX(i - 1u), x1 = transferX(i);
  float t = (v - x0) / (x1 - x0);
  return (1.0 - t) * transferRgba(i - 1u) + t * transferRgba(i);
}

#endif
