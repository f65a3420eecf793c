// Refinement of a ray/face hit on the exact (curved) face: Newton on F(u, v, s) =
// X(faceXi(f, u, v)) − (o + s·d), the twin of RaySegmenter::newtonHit (core/segments.cpp) in
// REAL (float, or double with XIRAY_DOUBLE) seeded from the rasterised (flat-triangle) hit.
// Needs element.glsl and newton.glsl.
#ifndef XIRAY_FACE_HIT_GLSL
#define XIRAY_FACE_HIT_GLSL

// The two ξ axes of a face (core/element.h faceParameterAxes).
void faceParameterAxes(uint face, out int uAxis, out int vAxis) {
  int a = int(face) / 2;
  uAxis = a == 0 ? 1 : 0;
  vAxis = a == 2 ? 1 : 2;
}

// What faceWorldAndTangents reads of element e, loaded once per refinement.
struct FacePatch {
  ivec3 degrees;
  uint first;   ///< first control point
  uint system;  ///< kCoordinate*
  REAL focus;
};

FacePatch facePatchOf(uint e) {
  FacePatch f;
  f.degrees = elementDegrees(elements[e]);
  f.first = elements[e].offsets.x;
  f.system = elementCoordinateSystem(e);
  f.focus = elementScalars[e].x;
  return f;
}

// X at ξ on face `face` of element e (ξ_axis = 0 or 1 there) and its tangents ∂X/∂ξ_ua,
// ∂X/∂ξ_va (faceParameterAxes): worldAndJacobian (element.glsl) restricted to the control points
// whose basis function does not vanish on the face, (p+1)² of (p+1)³
// (element.glsl faceComponentsWithTangents); the derivative across the face is not needed.
// The face refinements below need no more.
void faceWorldAndTangents(FacePatch el, uint face, VEC3 xi, out VEC3 x, out VEC3 tu,
                          out VEC3 tv) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  VEC3 q, dqu, dqv;
  faceComponentsWithTangents(el.degrees, el.first, int(face) / 2, int(face % 2u), ua, va, xi, q,
                             dqu, dqv);
  if (el.system == kCoordinateRectangular) {
    x = q;
    tu = dqu;
    tv = dqv;
    return;
  }
  MAT3 dxdq;
  toCartesianWithJacobian(el.system, el.focus, q, x, dxdq);
  tu = dxdq * dqu;
  tv = dxdq * dqv;
}

// Refines a peeled fragment's hit (ξ, s) of face `face` of element e by the ray o + s·d, an
// entry or an exit, on the exact face: Newton on the face (the twin of RaySegmenter::newtonHit,
// core/segments.cpp) from the rasterised hit, at most 4 iterations on an interior face and 8 on
// the inflated exterior surface (`boundary`, kPeelBoundaryBit), ending once a step is below
// 1e-5 (Newton converges quadratically from the raster hit: the next step would be below
// float precision). One loop for both kinds: on lavapipe a branch costs a row of lanes both
// sides when its lanes differ, and the first and last layers mix the kinds in most rows.
// True when the hit is confirmed: the exact crossing of the face itself was found.
// - Interior face: ξ and s move to the refined hit unless the iteration is singular or leaves
//   the face (by more than 1e-3 in u or v; within that ξ is clamped onto the face); confirmed
//   when the last step is below 1e-5 × the element's diameter and (u, v) within 1e-5 of
//   [0, 1]², not a crossing of the face's extension beyond its rim (next to the surface a ray
//   through the inflated hull may cross it, and ξ is then clamped onto the rim, off the ray).
// - Exterior face: the raster s is conservative (at or before the element's true entry for an
//   entry, at or after its true exit for an exit) and stays so unless the iteration (kept
//   within half a face, as RaySegmenter::newtonHit) converges (residual and last step <= 1e-5
//   × the element's diameter; a grazing ray converges slowly, and a loose residual there
//   leaves s far off) on the face where the ray crosses it in the fragment's sense (into the
//   element for an entry: ξ_axis leaves the face's side, from J⁻¹·d); confirmed when it moved.
//   Otherwise the ray grazes the inflated hull but misses the face, or its iteration was drawn
//   to the other of two nearby roots.
// An unconfirmed end is not the element's true entry or exit; its consumer must locate the
// samples near it (runtime/depth_peeling.h; shaders/newton_segment.glsl skips the others).
bool refinePeeledHit(uint e, uint face, bool boundary, bool entry, VEC3 o, VEC3 d,
                     inout VEC3 xi, inout REAL s) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  int axis = int(face) / 2;
  VEC3 x = xi;
  x[axis] = REAL(face % 2u);
  REAL t = s;
  VEC3 delta = VEC3(0.0);
  FacePatch facePatch = facePatchOf(e);
  const REAL tolerance = REAL(1e-5) * elementScalars[e].y;
  // Exterior faces keep the iterates within half a face; interior ones are not clamped.
  const REAL window = boundary ? REAL(0.5) : REAL(1e30);
  int iterations = boundary ? 8 : 4;
  for (int it = 0; it < iterations; ++it) {
    VEC3 p, tu, tv;
    faceWorldAndTangents(facePatch, face, x, p, tu, tv);
    VEC3 f = p - (o + t * d);
    if (!solveJacobian(MAT3(tu, tv, -d), -f, delta)) return false;
    x[ua] = clamp(x[ua] + delta.x, -window, REAL(1) + window);
    x[va] = clamp(x[va] + delta.y, -window, REAL(1) + window);
    t += delta.z;
    if (max(abs(delta.x), abs(delta.y)) <= REAL(1e-5) && abs(delta.z) <= tolerance) break;
  }
  // (The range tests are written so that a NaN fails too.)
  if (!boundary) {
    const REAL lo = REAL(-1e-3), hi = REAL(1.0 + 1e-3);
    if (!(x[ua] >= lo && x[va] >= lo && x[ua] <= hi && x[va] <= hi) || isnan(t) || isinf(t))
      return false;
    const REAL loExact = REAL(-1e-5), hiExact = REAL(1.0 + 1e-5);
    bool exact = abs(delta.z) <= tolerance && x[ua] >= loExact && x[va] >= loExact &&
                 x[ua] <= hiExact && x[va] <= hiExact;
    xi = clamp(x, VEC3(0.0), VEC3(1.0));
    s = t;
    return exact;
  }
  VEC3 p;
  MAT3 j;
  worldAndJacobian(e, x, p, j);
  if (!(length(p - (o + t * d)) <= tolerance && abs(delta.z) <= tolerance)) return false;
  const REAL lo = REAL(-1e-4), hi = REAL(1.0 + 1e-4);
  if (!(x[ua] >= lo && x[va] >= lo && x[ua] <= hi && x[va] <= hi)) return false;
  VEC3 w;  // dξ/ds along the ray
  if (!solveJacobian(j, d, w)) return false;
  bool into = face % 2u == 0u ? w[axis] > REAL(0.0) : w[axis] < REAL(0.0);
  if (into != entry) return false;
  xi = clamp(x, VEC3(0.0), VEC3(1.0));
  s = t;
  return true;
}

#endif
