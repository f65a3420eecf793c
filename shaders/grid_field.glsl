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

// The cell of ξ in a grid of n points per axis: its first corner i0 and the fractions f in it.
void gridCell(ivec3 n, VEC3 xi, out ivec3 i0, out VEC3 f) {
  for (int a = 0; a < 3; ++a) {
    int cells = n[a] - 1;
    REAL t = clamp(xi[a], REAL(0), REAL(1)) * REAL(cells);
    i0[a] = min(int(t), cells - 1);
    f[a] = t - REAL(i0[a]);
  }
}

// The field size of element `el` (GpuElement::fieldSize.xyz): the model's when specialised.
ivec3 fieldSizeOf(GpuElement el) {
  if (kModelFieldSize != kSpecGeneric)
    return ivec3(int(kModelFieldSize & 255u), int((kModelFieldSize >> kSpecFieldSizeBits) & 255u),
                 int((kModelFieldSize >> (2u * kSpecFieldSizeBits)) & 255u));
  return ivec3(el.fieldSize.xyz);
}

// Value at ξ, ∂v/∂ξ into gradient; false where the element has no field.
bool gridFieldWithGradient(uint e, VEC3 xi, out REAL value, out VEC3 gradient) {
  value = REAL(0);
  gradient = VEC3(0);
  GpuElement el = elements[e];
  if (el.offsets.y == kNoField || elementFieldKind(el) != kFieldGrid) return false;
  ivec3 n = fieldSizeOf(el);
  ivec3 i0;
  VEC3 f;
  gridCell(n, xi, i0, f);
  VEC3 scale = VEC3(n - ivec3(1));
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) {
        REAL wi = di == 1 ? f.x : 1 - f.x, wj = dj == 1 ? f.y : 1 - f.y,
             wk = dk == 1 ? f.z : 1 - f.z;
        uint index = el.offsets.y + uint(((i0.z + dk) * n.y + (i0.y + dj)) * n.x + (i0.x + di));
        REAL v = REAL(fieldValueAt(index));
        value += wi * wj * wk * v;
        gradient += VEC3((di == 1 ? 1 : -1) * scale.x * wj * wk,
                         (dj == 1 ? 1 : -1) * scale.y * wi * wk,
                         (dk == 1 ? 1 : -1) * scale.z * wi * wj) * v;
      }
  return true;
}

// A one-component grid field at ξ (fieldValueOf's path for kModelFieldComponents == 1).
REAL gridScalarValue(GpuElement el, VEC3 xi) {
  ivec3 n = fieldSizeOf(el);
  ivec3 i0;
  VEC3 f;
  gridCell(n, xi, i0, f);
  uint base = el.offsets.y + uint((i0.z * n.y + i0.y) * n.x + i0.x);
  uint sy = uint(n.x), sz = uint(n.x * n.y);
  REAL v000 = REAL(fieldValueAt(base)), v100 = REAL(fieldValueAt(base + 1u));
  REAL v010 = REAL(fieldValueAt(base + sy)), v110 = REAL(fieldValueAt(base + sy + 1u));
  REAL v001 = REAL(fieldValueAt(base + sz)), v101 = REAL(fieldValueAt(base + sz + 1u));
  REAL v011 = REAL(fieldValueAt(base + sz + sy)), v111 = REAL(fieldValueAt(base + sz + sy + 1u));
  // The weights of the general path below, (1 − f) or f per axis, in the same products.
  REAL x0 = 1 - f.x, y0 = 1 - f.y, z0 = 1 - f.z;
  return x0 * y0 * z0 * v000 + f.x * y0 * z0 * v100 + x0 * f.y * z0 * v010 +
         f.x * f.y * z0 * v110 + x0 * y0 * f.z * v001 + f.x * y0 * f.z * v101 +
         x0 * f.y * f.z * v011 + f.x * f.y * f.z * v111;
}

// The rendered scalar at (e, ξ) of element e with header `el` (elements[e], which a caller
// that samples one element many times loads once); false where the field is not defined on
// the element. Magnitudes are interpolated per component first (as core does), then normed.
bool fieldValueOf(uint e, GpuElement el, VEC3 xi, out REAL value) {
  value = REAL(0);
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
  if (kModelFieldComponents == 1u && kind == kFieldGrid) {
    value = gridScalarValue(el, xi);
    return true;
  }
  // Specialised, the loops below run to constants (kSpecFieldComponents, kSpecFieldSize).
  uint w = kModelFieldComponents != kSpecGeneric ? kModelFieldComponents : el.offsets.w;
  ivec3 n = fieldSizeOf(el);
  REAL acc[9];
  for (uint c = 0u; c < w; ++c) acc[c] = REAL(0);
  if (kind == kFieldGrid) {
    ivec3 i0;
    VEC3 f;
    gridCell(n, xi, i0, f);
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
          REAL weight = (di == 1 ? f.x : 1 - f.x) * (dj == 1 ? f.y : 1 - f.y) *
                        (dk == 1 ? f.z : 1 - f.z);
          uint point = uint(((i0.z + dk) * n.y + (i0.y + dj)) * n.x + (i0.x + di));
          for (uint c = 0u; c < w; ++c)
            acc[c] += weight * REAL(fieldValueAt(el.offsets.y + point * w + c));
        }
  } else {
    REAL b0[4], b1[4], b2[4];
    bernstein(n.x - 1, xi.x, b0);
    bernstein(n.y - 1, xi.y, b1);
    bernstein(n.z - 1, xi.z, b2);
    // Sum-factorised: each row along ξ1 first, then the rows weighted by ξ2's and ξ3's basis
    // (n1·n2·n3 + n2·n3 + n3 products instead of 3 per coefficient).
    uint point = 0u;
    for (int k = 0; k < n.z; ++k) {
      REAL plane[9];
      for (uint c = 0u; c < w; ++c) plane[c] = REAL(0);
      for (int j = 0; j < n.y; ++j) {
        REAL row[9];
        for (uint c = 0u; c < w; ++c) row[c] = REAL(0);
        for (int i = 0; i < n.x; ++i, ++point)
          for (uint c = 0u; c < w; ++c)
            row[c] += b0[i] * REAL(fieldValueAt(el.offsets.y + point * w + c));
        for (uint c = 0u; c < w; ++c) plane[c] += b1[j] * row[c];
      }
      for (uint c = 0u; c < w; ++c) acc[c] += b2[k] * plane[c];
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

// fieldValueOf with the header loaded here.
bool fieldValue(uint e, VEC3 xi, out REAL value) { return fieldValueOf(e, elements[e], xi, value); }

#endif
