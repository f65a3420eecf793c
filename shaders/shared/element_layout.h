#ifndef XIRAY_SHADERS_SHARED_ELEMENT_LAYOUT_H
#define XIRAY_SHADERS_SHARED_ELEMENT_LAYOUT_H
/// GPU layout of the canonical elements (docs/design.md §3) and of a grid field over them,
/// shared by runtime/gpu_model.cpp (the packer from xiray::Model) and shaders/element.glsl.
///
/// Buffers (std430, set 0):
/// - kBindingElements:       GpuElement elements[E]
/// - kBindingControlPoints:  REAL4 controlPoints[]  — xyz = the components q of the element's
///   coordinate system (not world positions), w unused; element e's control point (i, j, k) is
///   controlPoints[e.offsets.x + (k*(p2+1) + j)*(p1+1) + i] (core/bernstein.h layout).
/// - kBindingElementScalars: REAL4 elementScalars[E] — x = focus (prolate spheroidal), y =
///   element diameter (world units, bounding-box diagonal), z = the bit mask of
///   its faces on the exterior surface (bit f: face f; computeFaceAdjacency boundaryFaces), w
///   unused. Kept apart from
///   GpuElement so the double-precision shaders read them in double.
/// - kBindingFieldValues:    float fieldValues[] — the rendered scalar field, per element of
///   kind e.offsets.z (kField*) with e.offsets.w values per point:
///   - kFieldGrid: grid samples (i, j, k) at fieldValues[e.offsets.y + ((k*n1 + j)*n0 + i)*w]
///     (core/field.h layout), n = e.fieldSize.xyz;
///   - kFieldBernstein: Bernstein coefficients (i, j, k) at the same index with n = degree + 1
///     (core/bernstein.h layout);
///   - kFieldXi: no values, the field is ξ[e.offsets.w]; kFieldDetJ: no values, det J(ξ).
///   With w = 1 the value is the stored component; with w > 1 it is the magnitude of the w
///   stored components (ScalarFieldRef::Kind::FieldMagnitude).
/// REAL4 is vec4 in the float shaders and dvec4 in the double ones (shaders/real.glsl).

#include "common.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kCoordinateRectangular, 0u);
XIRAY_CONST(uint, kCoordinateCylindrical, 1u);
XIRAY_CONST(uint, kCoordinateProlate, 2u);

/// No field on this element (GpuElement::offsets.y).
XIRAY_CONST(uint, kNoField, 0xffffffffu);
/// Field kinds (GpuElement::offsets.z).
XIRAY_CONST(uint, kFieldGrid, 0u);
XIRAY_CONST(uint, kFieldBernstein, 1u);
XIRAY_CONST(uint, kFieldXi, 2u);
XIRAY_CONST(uint, kFieldDetJ, 3u);
XIRAY_CONST(uint, kMaxGpuDegree, 3u);

XIRAY_CONST(uint, kBindingElements, 0u);
XIRAY_CONST(uint, kBindingControlPoints, 1u);
XIRAY_CONST(uint, kBindingElementScalars, 2u);
XIRAY_CONST(uint, kBindingFieldValues, 3u);

struct GpuElement {
  uvec4 degrees;    ///< xyz = (p1, p2, p3), w = coordinate system (kCoordinate*)
  uvec4 offsets;    ///< x = first control point, y = first field value or kNoField,
                    ///< z = field kind (kField*), w = values per point (or the ξ axis)
  uvec4 fieldSize;  ///< xyz = grid samples (n1, n2, n3) or Bernstein degree + 1 per axis
  vec4 boundsLo;    ///< conservative world bounding box (core Element::bounds), xyz
  vec4 boundsHi;
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::GpuElement) == 80);
static_assert(offsetof(xiray::gpu::GpuElement, offsets) == 16);
static_assert(offsetof(xiray::gpu::GpuElement, fieldSize) == 32);
static_assert(offsetof(xiray::gpu::GpuElement, boundsLo) == 48);
static_assert(offsetof(xiray::gpu::GpuElement, boundsHi) == 64);
#endif

#endif
