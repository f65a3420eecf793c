// Refinement of a ray/face hit on the exact (curved) face: Newton on F(u, v, s) =
// X(faceXi(f, u, v)) − (o + s·d), the float twin of RaySegmenter::newtonHit (core/segments.cpp)
// seeded from the rasterised (flat-triangle) hit. Needs element.glsl and newton.glsl.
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
bool refineFaceHit(uint e, uint face, vec3 o, vec3 d, inout vec3 xi, inout float s,
                   int iterations) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  int axis = int(face) / 2;
  vec3 x = xi;
  x[axis] = float(face % 2u);
  float t = s;
  for (int it = 0; it < iterations; ++it) {
    vec3 p;
    mat3 j;
    worldAndJacobian(e, x, p, j);
    vec3 f = p - (o + t * d);
    vec3 delta;
    if (!solveJacobian(mat3(j[ua], j[va], -d), -f, delta)) return false;
    x[ua] += delta.x;
    x[va] += delta.y;
    t += delta.z;
  }
  if (any(lessThan(vec2(x[ua], x[va]), vec2(-1e-3))) ||
      any(greaterThan(vec2(x[ua], x[va]), vec2(1.0 + 1e-3))))
    return false;
  xi = clamp(x, vec3(0.0), vec3(1.0));
  s = t;
  return true;
}

#endif
