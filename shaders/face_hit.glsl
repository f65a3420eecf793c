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

// Whether the converged face iteration (x, t, last step delta) on exterior face `face` of
// element e is the crossing of the face itself in the fragment's sense (refinePeeledHit).
bool confirmedOnExteriorFace(uint e, uint face, bool entry, VEC3 o, VEC3 d, VEC3 x, REAL t,
                             VEC3 delta, REAL tolerance) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  int axis = int(face) / 2;
  VEC3 p;
  MAT3 j;
  worldAndJacobian(e, x, p, j);
  if (!(length(p - (o + t * d)) <= tolerance && abs(delta.z) <= tolerance)) return false;
  const REAL lo = REAL(-1e-5), hi = REAL(1.0 + 1e-5);
  if (!(x[ua] >= lo && x[va] >= lo && x[ua] <= hi && x[va] <= hi)) return false;
  VEC3 w;  // dξ/ds along the ray
  if (!solveJacobian(j, d, w)) return false;
  bool into = face % 2u == 0u ? w[axis] > REAL(0.0) : w[axis] < REAL(0.0);
  return into == entry;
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
//   Where that crossing lies beyond the rim (by at most 0.05 in one of u, v) next to an
//   exterior face of the element (elementScalars[e].z, runtime/gpu_model.h), the ray may
//   enter or leave the element through that face, near the edge: the iteration goes on there
//   (at most 8 more steps, as on an exterior face) and the hit is confirmed where it converges
//   there as below. Otherwise, or where it does not, the interior face's result stands.
// - Exterior face: the raster s is conservative (at or before the element's true entry for an
//   entry, at or after its true exit for an exit) and stays so unless the iteration (kept
//   within half a face, as RaySegmenter::newtonHit) converges (residual and last step <= 1e-5
//   × the element's diameter; a grazing ray converges slowly, and a loose residual there
//   leaves s far off) on the face, (u, v) within 1e-5 of [0, 1]² (1e-4 confirmed rays that
//   cross the surface just beyond the flat base's rim and enter through the base further on),
//   where the ray crosses it in the fragment's sense (into the element for an entry: ξ_axis
//   leaves the face's side, from J⁻¹·d); confirmed when it moved.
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
  const REAL loExact = REAL(-1e-5), hiExact = REAL(1.0 + 1e-5);
  // Bit f: face f of the element lies on the exterior surface (runtime/gpu_model.h).
  const uint exterior = uint(elementScalars[e].z);
  // `moved`: an interior face's crossing converged beyond the face's rim next to an exterior
  // face of the element, and the iteration went on on that face (the interior result waits in
  // the *Interior variables).
  bool moved = false, singular = false;
  uint faceInterior = face;
  VEC3 xInterior = x, deltaInterior = delta;
  REAL tInterior = t;
  int iterations = boundary ? 8 : 4;
  for (int it = 0; it < iterations; ++it) {
    VEC3 p, tu, tv;
    faceWorldAndTangents(facePatch, face, x, p, tu, tv);
    VEC3 f = p - (o + t * d);
    if (!solveJacobian(MAT3(tu, tv, -d), -f, delta)) {
      singular = true;
      break;
    }
    // Exterior faces keep the iterates within half a face; interior ones are not clamped.
    const REAL window = boundary ? REAL(0.5) : REAL(1e30);
    x[ua] = clamp(x[ua] + delta.x, -window, REAL(1) + window);
    x[va] = clamp(x[va] + delta.y, -window, REAL(1) + window);
    t += delta.z;
    bool converged = max(abs(delta.x), abs(delta.y)) <= REAL(1e-5) && abs(delta.z) <= tolerance;
    if (!converged && it + 1 < iterations) continue;
    if (boundary) break;
    // The interior face's crossing: beyond the rim in exactly one of u, v (by at most 0.05),
    // across the edge with an exterior face of the element?
    const REAL reach = REAL(0.05);
    bool uIn = x[ua] >= loExact && x[ua] <= hiExact;
    bool vIn = x[va] >= loExact && x[va] <= hiExact;
    bool uNear = x[ua] >= -reach && x[ua] <= REAL(1) + reach;
    bool vNear = x[va] >= -reach && x[va] <= REAL(1) + reach;
    int edgeFace = -1;
    if (!uIn && uNear && vIn) edgeFace = 2 * ua + (x[ua] > REAL(0.5) ? 1 : 0);
    if (!vIn && vNear && uIn) edgeFace = 2 * va + (x[va] > REAL(0.5) ? 1 : 0);
    if (!converged || edgeFace < 0 || (exterior & (1u << uint(edgeFace))) == 0u) break;
    faceInterior = face;
    xInterior = x;
    tInterior = t;
    deltaInterior = delta;
    moved = true;
    boundary = true;
    face = uint(edgeFace);
    faceParameterAxes(face, ua, va);
    axis = int(face) / 2;
    x = clamp(x, VEC3(0.0), VEC3(1.0));
    x[axis] = REAL(face % 2u);
    iterations = it + 1 + 8;
  }
  if (moved) {
    if (!singular && confirmedOnExteriorFace(e, face, entry, o, d, x, t, delta, tolerance)) {
      xi = clamp(x, VEC3(0.0), VEC3(1.0));
      s = t;
      return true;
    }
    // Not through the exterior face either: the interior face's result, unconfirmed.
    singular = false;
    boundary = false;
    face = faceInterior;
    faceParameterAxes(face, ua, va);
    x = xInterior;
    t = tInterior;
    delta = deltaInterior;
  }
  if (singular) return false;
  // (The range tests are written so that a NaN fails too.)
  if (!boundary) {
    const REAL lo = REAL(-1e-3), hi = REAL(1.0 + 1e-3);
    if (!(x[ua] >= lo && x[va] >= lo && x[ua] <= hi && x[va] <= hi) || isnan(t) || isinf(t))
      return false;
    bool exact = abs(delta.z) <= tolerance && x[ua] >= loExact && x[va] >= loExact &&
                 x[ua] <= hiExact && x[va] <= hiExact;
    xi = clamp(x, VEC3(0.0), VEC3(1.0));
    s = t;
    return exact;
  }
  if (!confirmedOnExteriorFace(e, face, entry, o, d, x, t, delta, tolerance)) return false;
  xi = clamp(x, VEC3(0.0), VEC3(1.0));
  s = t;
  return true;
}

#endif
