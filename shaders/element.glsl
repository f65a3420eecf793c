// Element evaluation: line-parallel twins of BernsteinVolume::evaluate/evaluateWithGradient
// (core/bernstein.cpp), CoordinateSystem::toCartesian/toCartesianWithJacobian
// (core/coordinate_system.cpp) and Element::worldFromXi/worldAndJacobian (core/element.cpp).
// The including shader declares the buffers of shaders/shared/element_layout.h as
// `elements`, `controlPoints` and `elementScalars`, and the specialisation constants
// kModelCoordinates and kModelFieldKind (element_buffers.glsl).
// Matrices are GLSL column-major: m[c][r] is row r, column c; J[a] = ∂X/∂ξ_a.
#ifndef XIRAY_ELEMENT_GLSL
#define XIRAY_ELEMENT_GLSL

#include "bernstein.glsl"

// Element e's coordinate system (kCoordinate*): the model's when it is specialised to one
// (the driver then drops the other systems' code), else the element's.
uint elementCoordinateSystem(uint e) {
  if (kModelCoordinates != kSpecGeneric) return kModelCoordinates;
  return elements[e].degrees.w;
}

// The field kind (kField*) of element `el`, which has a field: the model's when specialised.
uint elementFieldKind(GpuElement el) {
  if (kModelFieldKind != kSpecGeneric) return kModelFieldKind;
  return el.offsets.z;
}

// q(ξ): the coordinate-system components.
VEC3 elementComponents(uint e, VEC3 xi) {
  GpuElement el = elements[e];
  int p0 = int(el.degrees.x), p1 = int(el.degrees.y), p2 = int(el.degrees.z);
  REAL b0[4], b1[4], b2[4];
  bernstein(p0, xi.x, b0);
  bernstein(p1, xi.y, b1);
  bernstein(p2, xi.z, b2);
  VEC3 q = VEC3(0);
  uint n = el.offsets.x;
  for (int k = 0; k <= p2; ++k)
    for (int j = 0; j <= p1; ++j) {
      REAL wjk = b1[j] * b2[k];
      for (int i = 0; i <= p0; ++i, ++n) q += (b0[i] * wjk) * controlPointAt(n);
    }
  return q;
}

// q(ξ) and dq[a] = ∂q/∂ξ_a of the element of degrees p whose control points start at `first`,
// summed over the control points (i, j, k) in [lo, hi] (all of them, 0..p: the element's; one
// layer of an axis: a face's, shaders/face_hit.glsl) in the order of the full sum, so the
// terms left out of a face's are the exact zeros of the basis on it.
void componentsWithGradientOver(ivec3 p, uint first, VEC3 xi, ivec3 lo, ivec3 hi, out VEC3 q,
                                out MAT3 dq) {
  REAL b0[4], b1[4], b2[4], d0[4], d1[4], d2[4];
  bernsteinWithDerivative(p.x, xi.x, b0, d0);
  bernsteinWithDerivative(p.y, xi.y, b1, d1);
  bernsteinWithDerivative(p.z, xi.z, b2, d2);
  q = VEC3(0);
  dq = MAT3(0);
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
      for (int i = lo.x; i <= hi.x; ++i) {
        VEC3 c = controlPointAt(first + uint(i + (p.x + 1) * (j + (p.y + 1) * k)));
        q += (b0[i] * b1[j] * b2[k]) * c;
        dq[0] += (d0[i] * b1[j] * b2[k]) * c;
        dq[1] += (b0[i] * d1[j] * b2[k]) * c;
        dq[2] += (b0[i] * b1[j] * d2[k]) * c;
      }
}

// q(ξ) and dq[a] = ∂q/∂ξ_a.
void elementComponentsWithGradient(uint e, VEC3 xi, out VEC3 q, out MAT3 dq) {
  GpuElement el = elements[e];
  ivec3 p = ivec3(el.degrees.xyz);
  componentsWithGradientOver(p, el.offsets.x, xi, ivec3(0), p, q, dq);
}

VEC3 toCartesian(uint system, REAL focus, VEC3 q) {
  if (system == kCoordinateCylindrical) {
    REAL s, c;
    realSinCos(q.y, s, c);
    return VEC3(q.x * c, q.x * s, q.z);
  }
  if (system == kCoordinateProlate) {
    REAL ch, sh, sm, cm, st, ct;
    realCoshSinh(q.x, ch, sh);
    realSinCos(q.y, sm, cm);
    realSinCos(q.z, st, ct);
    return VEC3(focus * ch * cm, focus * sh * sm * ct, focus * sh * sm * st);
  }
  return q;
}

// x(q) and dxdq[c] = ∂x/∂q_c.
void toCartesianWithJacobian(uint system, REAL focus, VEC3 q, out VEC3 x, out MAT3 dxdq) {
  if (system == kCoordinateCylindrical) {
    REAL s, c;
    realSinCos(q.y, s, c);
    x = VEC3(q.x * c, q.x * s, q.z);
    dxdq = MAT3(c, s, 0, -q.x * s, q.x * c, 0, 0, 0, 1);
    return;
  }
  if (system == kCoordinateProlate) {
    REAL ch, sh, sm, cm, st, ct;
    realCoshSinh(q.x, ch, sh);
    realSinCos(q.y, sm, cm);
    realSinCos(q.z, st, ct);
    REAL d = focus;
    x = VEC3(d * ch * cm, d * sh * sm * ct, d * sh * sm * st);
    dxdq = MAT3(d * sh * cm, d * ch * sm * ct, d * ch * sm * st,     // ∂x/∂λ
                -d * ch * sm, d * sh * cm * ct, d * sh * cm * st,    // ∂x/∂μ
                0, -d * sh * sm * st, d * sh * sm * ct);             // ∂x/∂θ
    return;
  }
  x = q;
  dxdq = MAT3(1);
}

VEC3 worldFromXi(uint e, VEC3 xi) {
  return toCartesian(elementCoordinateSystem(e), elementScalars[e].x, elementComponents(e, xi));
}

void worldAndJacobian(uint e, VEC3 xi, out VEC3 x, out MAT3 jacobian) {
  VEC3 q;
  MAT3 dqdxi;
  elementComponentsWithGradient(e, xi, q, dqdxi);
  uint system = elementCoordinateSystem(e);
  if (system == kCoordinateRectangular) {
    x = q;
    jacobian = dqdxi;
    return;
  }
  MAT3 dxdq;
  toCartesianWithJacobian(system, elementScalars[e].x, q, x, dxdq);
  jacobian = dxdq * dqdxi;
}

#endif
