// Transfer-function lookup: line-parallel twin of TransferFunction::lookup
// (core/transfer_function.cpp) on the points of `transferPoints` (shaders/shared/direct.h),
// declared by the including shader with their count.
#ifndef XIRAY_TRANSFER_FUNCTION_GLSL
#define XIRAY_TRANSFER_FUNCTION_GLSL

vec4 transferLookup(float v, uint count) {
  if (isnan(v)) return vec4(0.0);
  if (v < transferPoints[0].x.x) return transferPoints[0].rgba;
  if (v >= transferPoints[count - 1u].x.x) return transferPoints[count - 1u].rgba;
  // First point with x > v; v lies in [x_{i-1}, x_i) with x_{i-1} < x_i.
  uint i = 1u;
  while (i < count - 1u && !(v < transferPoints[i].x.x)) ++i;
  float x0 = transferPoints[i - 1u].x.x, x1 = transferPoints[i].x.x;
  float t = (v - x0) / (x1 - x0);
  return (1.0 - t) * transferPoints[i - 1u].rgba + t * transferPoints[i].rgba;
}

#endif
