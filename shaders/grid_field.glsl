// The rendered scalar field (shaders/shared/element_layout.h, kField*): fieldValue is the twin of
// xiray::evaluateScalar (core/field.cpp) for every kind the packer (runtime/gpu_model.cpp)
// writes; gridFieldWithGradient is the line-parallel twin of xiray::evaluateGrid for one stored
// component. The including shader declares `elements`, `controlPoints` and `fieldValues`
// (element_buffers.glsl) and includes element.glsl before this file. The kind of an element's
// field comes from elementFieldKind (element.glsl): with a model specialised to one kind
// (kModelFieldKind) only that kind's code remains.
#ifndef XIRAY_GRID_FIELD_GLSL
#define XIRAY_GRID_FIELD_GLSL

#include "real.glsl"
#include "element.glsl"

// Value at ξ, ∂v/∂ξ into gradient; false where the element has no field.
bool gridFieldWithGradient(uint e, VEC3 xi, out REAL value, out VEC3 gradient) {
  value = REAL(0);
  gradient = VEC3(0);
  GpuElement el = elements[e];
  if (el.offsets.y == kNoField || elementFieldKind(el) != kFieldGrid) return false;
  ivec3 n = ivec3(el.fieldSize.xyz);
  ivec3 i0;
  VEC3 f, scale;
  for (int a = 0; a < 3; ++a) {
    int cells = n[a] - 1;
    REAL t = clamp(xi[a], REAL(0), REAL(1)) * REAL(cells);
    i0[a] = min(int(t), cells - 1);
    f[a] = t - REAL(i0[a]);
    scale[a] = REAL(cells);
  }
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) {
        REAL wi = di == 1 ? f.x : 1 - f.x, wj = dj == 1 ? f.y : 1 - f.y,
             wk = dk == 1 ? f.z : 1 - f.z;
        uint index = el.offsets.y + uint(((i0.z + dk) * n.y + (i0.y + dj)) * n.x + (i0.x + di));
        REAL v = REAL(fieldValues[index]);
        value += wi * wj * wk * v;
        gradient += VEC3((di == 1 ? 1 : -1) * scale.x * wj * wk,
                         (dj == 1 ? 1 : -1) * scale.y * wi * wk,
                         (dk == 1 ? 1 : -1) * scale.z * wi * wj) * v;
      }
  return true;
}

// The rendered scalar at (e, ξ); false where the field is not defined on the element.
// Magnitudes are interpolated per component first (as core does), then normed.
bool fieldValue(uint e, VEC3 xi, out REAL value) {
  value = REAL(0);
  GpuElement el = elements[e];
  if (el.offsets.y == kNoField) return false;
  uint kind = elementFieldKind(el);
  if (kind == kFieldXi) {
    value = xi[el.offsets.w];
    return true;
  }
  if (kind == kFieldDetJ) {
    VEC3 x;
    MAT3 jacobian;
    worldAndJacobian(e, xi, x, jacobian);
    value = determinant(jacobian);
    return true;
  }
  uint w = el.offsets.w;
  ivec3 n = ivec3(el.fieldSize.xyz);
  REAL acc[9];
  for (uint c = 0u; c < w; ++c) acc[c] = REAL(0);
  if (kind == kFieldGrid) {
    ivec3 i0;
    VEC3 f;
    for (int a = 0; a < 3; ++a) {
      int cells = n[a] - 1;
      REAL t = clamp(xi[a], REAL(0), REAL(1)) * REAL(cells);
      i0[a] = min(int(t), cells - 1);
      f[a] = t - REAL(i0[a]);
    }
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
          REAL weight = (di == 1 ? f.x : 1 - f.x) * (dj == 1 ? f.y : 1 - f.y) *
                        (dk == 1 ? f.z : 1 - f.z);
          uint point = uint(((i0.z + dk) * n.y + (i0.y + dj)) * n.x + (i0.x + di));
          for (uint c = 0u; c < w; ++c)
            acc[c] += weight * REAL(fieldValues[el.offsets.y + point * w + c]);
        }
  } else {
    REAL b0[4], b1[4], b2[4];
    bernstein(n.x - 1, xi.x, b0);
    bernstein(n.y - 1, xi.y, b1);
    bernstein(n.z - 1, xi.z, b2);
    uint point = 0u;
    for (int k = 0; k < n.z; ++k)
      for (int j = 0; j < n.y; ++j)
        for (int i = 0; i < n.x; ++i, ++point) {
          REAL weight = b0[i] * b1[j] * b2[k];
          for (uint c = 0u; c < w; ++c)
            acc[c] += weight * REAL(fieldValues[el.offsets.y + point * w + c]);
        }
  }
  if (w == 1u) {
    value = acc[0];
  } else {
    for (uint c = 0u; c < w; ++c) value += acc[c] * acc[c];
    value = sqrt(value);
  }
  return true;
}

#endif
