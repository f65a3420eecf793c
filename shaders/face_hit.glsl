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

// Refines (ξ, s) of a hit of face `face` of element e by the ray o + s·d; ξ stays on the face.
// False (ξ, s unchanged) where the iteration is singular or leaves the face.
bool refineFaceHit(uint e, uint face, VEC3 o, VEC3 d, inout VEC3 xi, inout REAL s,
                   int iterations) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  int axis = int(face) / 2;
  VEC3 x = xi;
  x[axis] = REAL(face % 2u);
  REAL t = s;
  for (int it = 0; it < iterations; ++it) {
    VEC3 p;
    MAT3 j;
    worldAndJacobian(e, x, p, j);
    VEC3 f = p - (o + t * d);
    VEC3 delta;
    if (!solveJacobian(MAT3(j[ua], j[va], -d), -f, delta)) return false;
    x[ua] += delta.x;
    x[va] += delta.y;
    t += delta.z;
  }
  const REAL lo = REAL(-1e-3), hi = REAL(1.0 + 1e-3);
  if (x[ua] < lo || x[va] < lo || x[ua] > hi || x[va] > hi) return false;
  xi = clamp(x, VEC3(0.0), VEC3(1.0));
  s = t;
  return true;
}

#endif
