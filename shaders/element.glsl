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

// The model's degrees p1, p2, p3 when specialised (kSpecDegrees packs them, 4 bits each), and
// their largest. Specialisation-constant expressions allow no built-in functions, so the
// maximum is written with selects.
const int kModelDegree1 = int(kModelDegrees & 15u);
const int kModelDegree2 = int((kModelDegrees >> kSpecDegreeBits) & 15u);
const int kModelDegree3 = int((kModelDegrees >> (2u * kSpecDegreeBits)) & 15u);
const int kModelDegree12 = kModelDegree1 >= kModelDegree2 ? kModelDegree1 : kModelDegree2;
const int kModelDegreeMax = kModelDegree12 >= kModelDegree3 ? kModelDegree12 : kModelDegree3;

// The degrees (p1, p2, p3) of element `el`: the model's when specialised (the loops below then
// have constant bounds and index their basis arrays by constants only), else the element's.
ivec3 elementDegrees(GpuElement el) {
  if (kModelDegrees != kSpecGeneric) return ivec3(kModelDegree1, kModelDegree2, kModelDegree3);
  return ivec3(el.degrees.xyz);
}

// The largest degree of any element along any axis: the model's when specialised, else 3
// (core/bernstein.h kMaxDegree, the bound of the basis arrays): the constant bound of the face
// sums.
const int kModelDegreeBound = kModelDegrees == kSpecGeneric ? 3 : kModelDegreeMax;

// q(ξ): the coordinate-system components.
VEC3 elementComponents(uint e, VEC3 xi) {
  GpuElement el = elements[e];
  ivec3 p = elementDegrees(el);
  REAL b0[4], b1[4], b2[4];
  bernstein(p.x, xi.x, b0);
  bernstein(p.y, xi.y, b1);
  bernstein(p.z, xi.z, b2);
  VEC3 q = VEC3(0);
  uint n = el.offsets.x;
  for (int k = 0; k <= p.z; ++k)
    for (int j = 0; j <= p.y; ++j) {
      REAL wjk = b1[j] * b2[k];
      for (int i = 0; i <= p.x; ++i, ++n) q += (b0[i] * wjk) * controlPointAt(n);
    }
  return q;
}

// q(ξ) and dq[a] = ∂q/∂ξ_a.
void elementComponentsWithGradient(uint e, VEC3 xi, out VEC3 q, out MAT3 dq) {
  GpuElement el = elements[e];
  ivec3 p = elementDegrees(el);
  REAL b0[4], b1[4], b2[4], d0[4], d1[4], d2[4];
  bernsteinWithDerivative(p.x, xi.x, b0, d0);
  bernsteinWithDerivative(p.y, xi.y, b1, d1);
  bernsteinWithDerivative(p.z, xi.z, b2, d2);
  q = VEC3(0);
  dq = MAT3(0);
  uint n = el.offsets.x;
  for (int k = 0; k <= p.z; ++k)
    for (int j = 0; j <= p.y; ++j)
      for (int i = 0; i <= p.x; ++i, ++n) {
        VEC3 c = controlPointAt(n);
        q += (b0[i] * b1[j] * b2[k]) * c;
        dq[0] += (d0[i] * b1[j] * b2[k]) * c;
        dq[1] += (b0[i] * d1[j] * b2[k]) * c;
        dq[2] += (b0[i] * b1[j] * d2[k]) * c;
      }
}

// q and the tangents ∂q/∂ξ_ua, ∂q/∂ξ_va at ξ on face `face` (ξ_axis = 0 or 1 there; ua, va
// its parameter axes, shaders/face_hit.glsl faceParameterAxes) of the element of degrees p
// whose control points start at `first`: elementComponentsWithGradient's sum over the
// (p_ua + 1)(p_va + 1) control points whose basis does not vanish on the face, in the order of
// the full sum, without the derivative across the face. The loops run to a constant bound
// (kModelDegreeBound) and the terms beyond the face's degrees have zero weight (the basis is
// zero above the degree; their index is clamped into the element), so that the basis arrays
// are indexed by constants only, whichever axis the face's lane has.
void faceComponentsWithTangents(ivec3 p, uint first, int axis, int side, int ua, int va,
                                VEC3 xi, out VEC3 q, out VEC3 dqu, out VEC3 dqv) {
  REAL b0[4], b1[4], b2[4], d0[4], d1[4], d2[4];
  bernsteinWithDerivative(p.x, xi.x, b0, d0);
  bernsteinWithDerivative(p.y, xi.y, b1, d1);
  bernsteinWithDerivative(p.z, xi.z, b2, d2);
  // The parameter axes' bases (ua is 0 or 1, va 1 or 2); on the face the third axis's basis
  // is exactly 1 at index side·p_axis and 0 elsewhere.
  REAL bu[4], du[4], bv[4], dv[4];
  for (int i = 0; i < 4; ++i) {
    bu[i] = ua == 0 ? b0[i] : b1[i];
    du[i] = ua == 0 ? d0[i] : d1[i];
    bv[i] = va == 1 ? b1[i] : b2[i];
    dv[i] = va == 1 ? d1[i] : d2[i];
  }
  ivec3 stride = ivec3(1, p.x + 1, (p.x + 1) * (p.y + 1));
  uint base = first + uint(side * p[axis] * stride[axis]);
  int pu = p[ua], pv = p[va], su = stride[ua], sv = stride[va];
  q = VEC3(0);
  dqu = VEC3(0);
  dqv = VEC3(0);
  for (int n = 0; n <= kModelDegreeBound; ++n)
    for (int m = 0; m <= kModelDegreeBound; ++m) {
      VEC3 c = controlPointAt(base + uint(min(m, pu) * su + min(n, pv) * sv));
      q += (bu[m] * bv[n]) * c;
      dqu += (du[m] * bv[n]) * c;
      dqv += (bu[m] * dv[n]) * c;
    }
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
