// Proxy-ray lookup (docs/design.md §7 "Runtime lookup"): line-parallel twin of
// xiray::lookupProxyCurve, xiray::catmullRom, xiray::proxyDeviation, xiray::proxyXi and the
// stations (xiray::ProxyStations, proxyStations, proxyBaselineJet, proxyDeviationDerivative)
// (core/proxy.cpp), float. The arithmetic (grid cells, bilinear and Catmull-Rom weights, term
// counts) is single source in shaders/shared/proxy_math.h. Declares the proxy-table buffers of
// shaders/shared/proxy.h.
// One deliberate difference: loops over the control polygon run over the constant
// kProxyMaxControlPoints and test the actual count, so that the local array is only ever
// indexed by constants after unrolling (a variable index into a local array is lowered to
// scratch memory or a branch ladder by most drivers, lavapipe included).
// Two specialisation constants (shaders/shared/specialization.h; runtime/gpu_proxy.cpp sets
// them from the table and the frame's lookup mode) remove the code a table does not use.
#ifndef XIRAY_PROXY_GLSL
#define XIRAY_PROXY_GLSL

#include "shared/proxy.h"
#include "shared/proxy_math.h"
#include "shared/specialization.h"

// The lookup mode (kProxyLookup*) of every segment, or kSpecGeneric: lookupProxyCurve's `mode`.
layout(constant_id = kSpecProxyLookup) const uint kTableLookup = kSpecGeneric;
// The baseline forms the table holds and whether it has curves (kSpecForm* bits; generic: all).
layout(constant_id = kSpecProxyBaselineForms) const uint kTableBaselineForms = kSpecGeneric;
const bool kTableHasPolynomial = (kTableBaselineForms & kSpecFormPolynomial) != 0u;
const bool kTableHasSpline = (kTableBaselineForms & kSpecFormSpline) != 0u;
const bool kTableHasXiChord = (kTableBaselineForms & kSpecFormXiChord) != 0u;
const bool kTableHasCoordinates = (kTableBaselineForms & kSpecFormCoordinates) != 0u;
const bool kTableHasFitted = kTableHasPolynomial || kTableHasSpline;
const bool kTableHasCurves = (kTableBaselineForms & kSpecFormCurves) != 0u;
// How the table's elements sample their curves (kSpecStations* bits; generic: both): with
// stations, or exactly at every sample (ProxyTable::stations 0).
layout(constant_id = kSpecProxyStationForms) const uint kTableStationForms = kSpecGeneric;
const bool kTableHasStations = (kTableStationForms & kSpecStationsSpline) != 0u;
const bool kTableHasExact = (kTableStationForms & kSpecStationsExact) != 0u;
// The table's ξ tolerance (kSpecProxyXiSlack): how far a curve's ξ may lie beyond the element's
// unit cube and still be taken for a point inside it.
layout(constant_id = kSpecProxyXiSlack) const float kTableXiSlack = 1e-3;

// The tables as uniform texel buffers (runtime/gpu_proxy.cpp GpuProxyTable::upload; lavapipe
// reads them faster at a per-lane index than storage buffers): affine flags and cluster
// indices R32_UINT, centroid coordinates R32_SFLOAT, baseline rows and polynomial vectors
// R32G32B32A32_SFLOAT.
layout(set = 0, binding = kBindingProxyAffine) uniform usamplerBuffer proxyAffine;
layout(set = 0, binding = kBindingProxyClusters) uniform usamplerBuffer proxyClusters;
layout(set = 0, binding = kBindingProxyCentroids) uniform samplerBuffer proxyCentroids;
layout(set = 0, binding = kBindingProxyBaseline) uniform samplerBuffer proxyBaselines;
layout(set = 0, binding = kBindingProxyPolynomial) uniform samplerBuffer proxyPolynomials;

// Vector i of the polynomial and spline baselines (xyz of texel i).
vec3 proxyPolynomial(uint i) { return texelFetch(proxyPolynomials, int(i)).xyz; }

// The twin of xiray::ProxySegmentBaseline.
struct ProxySegmentBaseline {
  uint kind;  // kProxyBaseline*
  int coordinates;
  float focus;
  mat3 matrix;
  vec3 xiIn;
  vec3 qIn;
  vec3 rest;
  // Polynomial and Spline: the element's first vec4 in proxyPolynomials, d, n, the box centre
  // and the end corrections ξ_in − G(q_in), ξ_out − G(q_out).
  uint polynomial;
  int degree;
  int spline;
  vec3 centre;
  vec3 correctionIn;
  vec3 correctionOut;
};

// xiray::ProxyBaselinePolynomial::evaluate for the polynomial at proxyPolynomial(base):
// Σ c_abc T_a(z0) T_b(z1) T_c(z2), a + b + c ≤ degree, z = (q − centre)/halfWidth, by nested
// Clenshaw recurrences (innermost over c, then b, then a): one coefficient load and a few FMAs
// per term, loops of exactly the terms (the C++ sums the basis values; the two agree to float
// rounding). Coefficient (a, b, c) is term (T(d) − T(d − a)) + b(m + 1) − b(b − 1)/2 + c with
// m = d − a and T(n) = (n+1)(n+2)(n+3)/6.
vec3 proxyPolynomialEvaluate(uint base, int degree, vec3 q) {
  vec3 z = (q - proxyPolynomial(base)) / proxyPolynomial(base + 1u);
  uint first = base + 2u;
  int terms = proxyPolynomialTerms(degree);
  vec3 outer1 = vec3(0.0), outer2 = vec3(0.0), result = vec3(0.0);
  for (int a = degree; a >= 0; --a) {
    int m = degree - a;
    int offset = terms - proxyPolynomialTerms(m);
    vec3 middle1 = vec3(0.0), middle2 = vec3(0.0), sumB = vec3(0.0);
    for (int b = m; b >= 0; --b) {
      uint row = first + uint(offset + b * (m + 1) - b * (b - 1) / 2);
      vec3 inner1 = vec3(0.0), inner2 = vec3(0.0);
      for (int c = m - b; c >= 1; --c) {
        vec3 next = proxyPolynomial(row + uint(c)) + 2.0 * z.z * inner1 - inner2;
        inner2 = inner1;
        inner1 = next;
      }
      vec3 sumC = proxyPolynomial(row) + z.z * inner1 - inner2;
      if (b >= 1) {
        vec3 next = sumC + 2.0 * z.y * middle1 - middle2;
        middle2 = middle1;
        middle1 = next;
      } else {
        sumB = sumC + z.y * middle1 - middle2;
      }
    }
    if (a >= 1) {
      vec3 next = sumB + 2.0 * z.x * outer1 - outer2;
      outer2 = outer1;
      outer1 = next;
    } else {
      result = sumB + z.x * outer1 - outer2;
    }
  }
  return result;
}

// xiray::ProxyBaselinePolynomial::evaluatePolynomial: proxyPolynomialEvaluate's value, by the
// same recurrences, and in `derivative` its rate of change along dq, each recurrence carried
// with its derivative (forward mode: d(2z·u − v) = 2 dz·u + 2z·du − dv, dz = dq/halfWidth).
vec3 proxyPolynomialJet(uint base, int degree, vec3 q, vec3 dq, out vec3 derivative) {
  vec3 halfWidth = proxyPolynomial(base + 1u);
  vec3 z = (q - proxyPolynomial(base)) / halfWidth, dz = dq / halfWidth;
  uint first = base + 2u;
  int terms = proxyPolynomialTerms(degree);
  vec3 outer1 = vec3(0.0), outer2 = vec3(0.0), result = vec3(0.0);
  vec3 dOuter1 = vec3(0.0), dOuter2 = vec3(0.0);
  derivative = vec3(0.0);
  for (int a = degree; a >= 0; --a) {
    int m = degree - a;
    int offset = terms - proxyPolynomialTerms(m);
    vec3 middle1 = vec3(0.0), middle2 = vec3(0.0), sumB = vec3(0.0);
    vec3 dMiddle1 = vec3(0.0), dMiddle2 = vec3(0.0), dSumB = vec3(0.0);
    for (int b = m; b >= 0; --b) {
      uint row = first + uint(offset + b * (m + 1) - b * (b - 1) / 2);
      vec3 inner1 = vec3(0.0), inner2 = vec3(0.0), dInner1 = vec3(0.0), dInner2 = vec3(0.0);
      for (int c = m - b; c >= 1; --c) {
        vec3 next = proxyPolynomial(row + uint(c)) + 2.0 * z.z * inner1 - inner2;
        vec3 dNext = 2.0 * dz.z * inner1 + 2.0 * z.z * dInner1 - dInner2;
        inner2 = inner1;
        inner1 = next;
        dInner2 = dInner1;
        dInner1 = dNext;
      }
      vec3 sumC = proxyPolynomial(row) + z.z * inner1 - inner2;
      vec3 dSumC = dz.z * inner1 + z.z * dInner1 - dInner2;
      if (b >= 1) {
        vec3 next = sumC + 2.0 * z.y * middle1 - middle2;
        vec3 dNext = dSumC + 2.0 * dz.y * middle1 + 2.0 * z.y * dMiddle1 - dMiddle2;
        middle2 = middle1;
        middle1 = next;
        dMiddle2 = dMiddle1;
        dMiddle1 = dNext;
      } else {
        sumB = sumC + z.y * middle1 - middle2;
        dSumB = dSumC + dz.y * middle1 + z.y * dMiddle1 - dMiddle2;
      }
    }
    if (a >= 1) {
      vec3 next = sumB + 2.0 * z.x * outer1 - outer2;
      vec3 dNext = dSumB + 2.0 * dz.x * outer1 + 2.0 * z.x * dOuter1 - dOuter2;
      outer2 = outer1;
      outer1 = next;
      dOuter2 = dOuter1;
      dOuter1 = dNext;
    } else {
      result = sumB + z.x * outer1 - outer2;
      derivative = dSumB + dz.x * outer1 + z.x * dOuter1 - dOuter2;
    }
  }
  return result;
}

// The spline G of ProxyBaselinePolynomial::evaluate: its n³ control points start at
// proxyPolynomial(first); the header (box) is at base.
vec3 proxySplineEvaluate(uint base, uint first, int n, vec3 q) {
  vec3 z = (q - proxyPolynomial(base)) / proxyPolynomial(base + 1u);
  vec4 wx, wy, wz;
  int i = proxySplineInterval(z.x, n, wx.x, wx.y, wx.z, wx.w);
  int j = proxySplineInterval(z.y, n, wy.x, wy.y, wy.z, wy.w);
  int k = proxySplineInterval(z.z, n, wz.x, wz.y, wz.z, wz.w);
  // 16 rows of four control points along the third axis, each weighted by wz, then by wx·wy.
  uint row = first + uint((i * n + j) * n + k);
  uint stepJ = uint(n), stepI = uint(n * n);
  vec3 sum = vec3(0.0);
  for (int a = 0; a < 4; ++a) {
    vec3 plane = vec3(0.0);
    for (int b = 0; b < 4; ++b) {
      uint r = row + uint(a) * stepI + uint(b) * stepJ;
      vec3 line = wz.x * proxyPolynomial(r) + wz.y * proxyPolynomial(r + 1u) +
                  wz.z * proxyPolynomial(r + 2u) + wz.w * proxyPolynomial(r + 3u);
      plane += wy[b] * line;
    }
    sum += wx[a] * plane;
  }
  return sum;
}

// xiray::ProxyBaselinePolynomial::evaluateSpline: proxySplineEvaluate's G at q, and in
// `derivative` ∇G · dq (the B-spline weights' derivatives, proxySplineWeightDerivatives).
vec3 proxySplineJet(uint base, uint first, int n, vec3 q, vec3 dq, out vec3 derivative) {
  vec3 halfWidth = proxyPolynomial(base + 1u);
  vec3 z = (q - proxyPolynomial(base)) / halfWidth;
  vec3 dz = dq / halfWidth;
  vec4 wx, wy, wz, dx, dy, dw;
  int i = proxySplineInterval(z.x, n, wx.x, wx.y, wx.z, wx.w);
  int j = proxySplineInterval(z.y, n, wy.x, wy.y, wy.z, wy.w);
  int k = proxySplineInterval(z.z, n, wz.x, wz.y, wz.z, wz.w);
  proxySplineWeightDerivatives(z.x, n, dx.x, dx.y, dx.z, dx.w);
  proxySplineWeightDerivatives(z.y, n, dy.x, dy.y, dy.z, dy.w);
  proxySplineWeightDerivatives(z.z, n, dw.x, dw.y, dw.z, dw.w);
  dx *= dz.x;
  dy *= dz.y;
  dw *= dz.z;
  uint row = first + uint((i * n + j) * n + k);
  uint stepJ = uint(n), stepI = uint(n * n);
  vec3 sum = vec3(0.0);
  derivative = vec3(0.0);
  for (int a = 0; a < 4; ++a) {
    vec3 plane = vec3(0.0), planeD = vec3(0.0);
    for (int b = 0; b < 4; ++b) {
      uint r = row + uint(a) * stepI + uint(b) * stepJ;
      vec3 p0 = proxyPolynomial(r), p1 = proxyPolynomial(r + 1u), p2 = proxyPolynomial(r + 2u),
           p3 = proxyPolynomial(r + 3u);
      vec3 line = wz.x * p0 + wz.y * p1 + wz.z * p2 + wz.w * p3;
      vec3 lineD = dw.x * p0 + dw.y * p1 + dw.z * p2 + dw.w * p3;
      plane += wy[b] * line;
      planeD += dy[b] * line + wy[b] * lineD;
    }
    sum += wx[a] * plane;
    derivative += dx[a] * plane + wx[a] * planeD;
  }
  return sum;
}

// G of the segment's baseline (Polynomial or Spline) at q. Only the forms the table holds are
// kept (kTableBaselineForms, specialised by runtime/gpu_proxy.cpp): on lavapipe a sample loop
// that holds both runs about 30 % slower than one that holds either.
vec3 proxyBaselineG(ProxySegmentBaseline b, vec3 q) {
  if (kTableHasSpline && (!kTableHasPolynomial || b.kind == kProxyBaselineSpline)) {
    uint first = b.polynomial + 2u + uint(proxyBaselineTerms(b.degree));
    return proxySplineEvaluate(b.polynomial, first, b.spline, q);
  }
  if (kTableHasPolynomial) return proxyPolynomialEvaluate(b.polynomial, b.degree, q);
  return vec3(0.0);
}

// Whether the baseline is one of the fitted forms (Polynomial or Spline) the table holds.
bool proxyFittedBaseline(uint kind) {
  return (kTableHasPolynomial && kind == kProxyBaselinePolynomial) ||
         (kTableHasSpline && kind == kProxyBaselineSpline);
}

// The component of q that is an angle (unwrapped), or -1 (angleComponent in core/proxy.cpp).
int proxyAngleComponent(int coordinates) {
  return coordinates == XR_COORDINATES_CYLINDRICAL ? 1
                                                   : coordinates == XR_COORDINATES_PROLATE ? 2 : -1;
}

// q(x), θ unwrapped to within π of thetaRef (coordinatesOf in core/proxy.cpp).
vec3 proxyCoordinatesOf(int coordinates, float focus, vec3 x, float thetaRef) {
  vec3 q;
  coordinatesFromWorld(coordinates, focus, x.x, x.y, x.z, thetaRef, q.x, q.y, q.z);
  return q;
}

// xiray::proxySegmentBaseline with the table's baseline of element e, in coordinate system
// `coordinates` (XR_COORDINATES_*) with focus `focus`.
ProxySegmentBaseline proxySegmentBaseline(uint e, int coordinates, float focus, int degree,
                                          int spline, vec3 xiIn, vec3 xiOut, vec3 xIn,
                                          vec3 xOut) {
  ProxySegmentBaseline b;
  vec4 r0 = texelFetch(proxyBaselines, int(e * 3u)),
       r1 = texelFetch(proxyBaselines, int(e * 3u + 1u)),
       r2 = texelFetch(proxyBaselines, int(e * 3u + 2u));
  b.kind = uint(r0.w);
  b.coordinates = coordinates;
  b.focus = focus;
  b.matrix = transpose(mat3(r0.xyz, r1.xyz, r2.xyz));  // GLSL matrices are column-major
  b.xiIn = xiIn;
  b.qIn = vec3(0.0);
  b.rest = xiOut - xiIn;
  b.polynomial = 0u;
  b.degree = degree;
  b.spline = spline;
  b.centre = vec3(0.0);
  b.correctionIn = vec3(0.0);
  b.correctionOut = vec3(0.0);
  if (b.kind == kProxyBaselineXiChord) return b;
  int a = proxyAngleComponent(coordinates);
  if (proxyFittedBaseline(b.kind)) {
    // q of the world end points (C++ takes the element's own coordinates at ξ_in, ξ_out; the
    // two differ only on the coordinates' axis, where no segment ends).
    b.polynomial = e * uint(2 + proxyBaselineTerms(degree) + spline * spline * spline);
    b.centre = proxyPolynomial(b.polynomial);
    float thetaRef = a >= 0 ? b.centre[a] : 0.0;
    b.qIn = proxyCoordinatesOf(coordinates, focus, xIn, thetaRef);
    vec3 qOut = proxyCoordinatesOf(coordinates, focus, xOut, thetaRef);
    b.correctionIn = xiIn - proxyBaselineG(b, b.qIn);
    b.correctionOut = xiOut - proxyBaselineG(b, qOut);
    return b;
  }
  b.qIn = proxyCoordinatesOf(coordinates, focus, xIn, 0.0);
  vec3 qOut = proxyCoordinatesOf(coordinates, focus, xOut, a >= 0 ? b.qIn[a] : 0.0);
  b.rest -= b.matrix * (qOut - b.qIn);
  return b;
}

// xiray::proxyBaselineXi: b(t) at the world point x = x(t).
// Only the forms the table holds are compiled (kTableBaselineForms): on lavapipe a branch
// no lane takes costs as much as one they all take.
vec3 proxyBaselineXi(ProxySegmentBaseline b, float t, vec3 x) {
  if (kTableHasXiChord &&
      (!(kTableHasFitted || kTableHasCoordinates) || b.kind == kProxyBaselineXiChord))
    return b.xiIn + t * b.rest;
  int a = proxyAngleComponent(b.coordinates);
  if (kTableHasFitted && (!kTableHasCoordinates || proxyFittedBaseline(b.kind))) {
    if (t <= 0.0) return b.xiIn;
    if (t >= 1.0) return b.xiIn + b.rest;
    vec3 qp = proxyCoordinatesOf(b.coordinates, b.focus, x, a >= 0 ? b.centre[a] : 0.0);
    return proxyBaselineG(b, qp) + (1.0 - t) * b.correctionIn + t * b.correctionOut;
  }
  vec3 q = proxyCoordinatesOf(b.coordinates, b.focus, x, a >= 0 ? b.qIn[a] : 0.0);
  return b.xiIn + b.matrix * (q - b.qIn) + t * b.rest;
}

// xiray::proxyBaselineJet: b(t) at x = x(t) in `value` and b'(t) in `derivative` for a world
// point moving at dxdt. Only the forms the table holds are compiled, as in proxyBaselineXi.
void proxyBaselineJet(ProxySegmentBaseline b, float t, vec3 x, vec3 dxdt, out vec3 value,
                      out vec3 derivative) {
  derivative = vec3(0.0);
  if (kTableHasXiChord &&
      (!(kTableHasFitted || kTableHasCoordinates) || b.kind == kProxyBaselineXiChord)) {
    value = b.xiIn + t * b.rest;
    derivative = b.rest;
    return;
  }
  int a = proxyAngleComponent(b.coordinates);
  bool fitted = kTableHasFitted && (!kTableHasCoordinates || proxyFittedBaseline(b.kind));
  bool spline = kTableHasSpline && (!kTableHasPolynomial || b.kind == kProxyBaselineSpline);
  float thetaRef = a < 0 ? 0.0 : fitted ? b.centre[a] : b.qIn[a];
  vec3 q = proxyCoordinatesOf(b.coordinates, b.focus, x, thetaRef);
  vec3 dq;
  coordinatesDerivative(b.coordinates, b.focus, q.x, q.y, q.z, dxdt.x, dxdt.y, dxdt.z, dq.x, dq.y,
                        dq.z);
  if (fitted) {
    vec3 g;
    if (spline) {
      uint first = b.polynomial + 2u + uint(proxyBaselineTerms(b.degree));
      g = proxySplineJet(b.polynomial, first, b.spline, q, dq, derivative);
    } else {
      g = proxyPolynomialJet(b.polynomial, b.degree, q, dq, derivative);
    }
    value = g + (1.0 - t) * b.correctionIn + t * b.correctionOut;
    derivative += b.correctionOut - b.correctionIn;
    // The ends exactly, as proxyBaselineXi.
    if (t <= 0.0) value = b.xiIn;
    if (t >= 1.0) value = b.xiIn + b.rest;
    return;
  }
  value = b.xiIn + b.matrix * (q - b.qIn) + t * b.rest;
  derivative = b.matrix * dq + b.rest;
}

// The twin of xiray::ProxyCurve: the full control polygon (C points, zero ends).
struct ProxyCurve {
  uint kind;  // kProxyCurve / kProxyAffineCurve / kProxyFallback
  int controlPoints;
  float validWeight;
  vec3 control[kProxyMaxControlPoints];
};

// ProxyTable::clusterOf (k = facePoints).
uint proxyClusterOf(uint e, int pointIn, int pointOut, int k) {
  uint p = uint(6 * k * k);
  return texelFetch(proxyClusters, int((e * p + uint(pointIn)) * p + uint(pointOut))).x;
}

// ProxyTable::centroidPoint: interior control point i of centroid c.
vec3 proxyCentroidPoint(uint c, int i, int controlPoints) {
  uint b = (c * uint(controlPoints - 2) + uint(i)) * 3u;
  return vec3(texelFetch(proxyCentroids, int(b)).x, texelFetch(proxyCentroids, int(b + 1u)).x,
              texelFetch(proxyCentroids, int(b + 2u)).x);
}

// cornerStencil (core/proxy.cpp): the four grid points around (u, v) on `face` and their
// bilinear weights.
void proxyCornerStencil(int face, vec2 uv, int k, out int points[4], out float weights[4]) {
  float fu, fv;
  int a0 = proxyGridCell(uv.x, k, fu);
  int b0 = proxyGridCell(uv.y, k, fv);
  proxyBilinearWeights(fu, fv, weights[0], weights[1], weights[2], weights[3]);
  points[0] = proxyPointIndex(face, a0, b0, k);
  points[1] = proxyPointIndex(face, a0 + 1, b0, k);
  points[2] = proxyPointIndex(face, a0, b0 + 1, k);
  points[3] = proxyPointIndex(face, a0 + 1, b0 + 1, k);
}

// xiray::lookupProxyCurve for element e with k face points and C control points; `mode` is
// kTableLookup's where that is specialised.
ProxyCurve lookupProxyCurve(uint e, int faceIn, vec2 uvIn, int faceOut, vec2 uvOut, int k,
                            int controlPoints, uint mode) {
  ProxyCurve curve;
  curve.kind = kProxyFallback;
  int c = controlPoints;
  curve.controlPoints = c;
  curve.validWeight = 0.0;
  if (kTableLookup != kSpecGeneric) mode = kTableLookup;
  for (int i = 0; i < kProxyMaxControlPoints; ++i) curve.control[i] = vec3(0.0);
  int interior = c - 2;
  // An affine element's baseline serves any chord inside it, whatever its proxies' validity.
  if (texelFetch(proxyAffine, int(e)).x != 0u) {
    curve.validWeight = 1.0;
    curve.kind = kProxyAffineCurve;
    return curve;
  }

  if (mode == kProxyLookupNearest) {
    int pIn = proxyPointIndex(faceIn, proxyNearestGridIndex(uvIn.x, k),
                              proxyNearestGridIndex(uvIn.y, k), k);
    int pOut = proxyPointIndex(faceOut, proxyNearestGridIndex(uvOut.x, k),
                               proxyNearestGridIndex(uvOut.y, k), k);
    uint id = proxyClusterOf(e, pIn, pOut, k);
    if (id == kProxyInvalid) return curve;
    curve.validWeight = 1.0;
    for (int i = 0; i < kProxyMaxControlPoints - 2; ++i)
      if (i < interior) curve.control[i + 1] = proxyCentroidPoint(id, i, c);
    curve.kind = kProxyCurve;
    return curve;
  }

  int pointsIn[4], pointsOut[4];
  float weightsIn[4], weightsOut[4];
  proxyCornerStencil(faceIn, uvIn, k, pointsIn, weightsIn);
  proxyCornerStencil(faceOut, uvOut, k, pointsOut, weightsOut);
  uint ids[16];
  float weights[16];
  float valid = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int o = 0; o < 4; ++o) {
      int n = i * 4 + o;
      ids[n] = proxyClusterOf(e, pointsIn[i], pointsOut[o], k);
      weights[n] = ids[n] == kProxyInvalid ? 0.0 : weightsIn[i] * weightsOut[o];
      valid += weights[n];
    }
  curve.validWeight = valid;
  if (valid < 0.5) return curve;
  for (int n = 0; n < 16; ++n) {
    if (weights[n] == 0.0) continue;
    float w = weights[n] / valid;
    for (int i = 0; i < kProxyMaxControlPoints - 2; ++i)
      if (i < interior) curve.control[i + 1] += w * proxyCentroidPoint(ids[n], i, c);
  }
  curve.kind = kProxyCurve;
  return curve;
}

// xiray::catmullRom on the curve's control polygon.
vec3 proxyCatmullRom(ProxyCurve curve, float t) {
  int i0, i1, i2, i3;
  float w0, w1, w2, w3;
  catmullRomStencil(t, curve.controlPoints, i0, i1, i2, i3, w0, w1, w2, w3);
  // Σ w_n P[i_n], gathered with constant indices (see the top of this file).
  vec3 sum = vec3(0.0);
  for (int j = 0; j < kProxyMaxControlPoints; ++j) {
    float w = (j == i0 ? w0 : 0.0) + (j == i1 ? w1 : 0.0) + (j == i2 ? w2 : 0.0) +
              (j == i3 ? w3 : 0.0);
    sum += w * curve.control[j];
  }
  return sum;
}

// xiray::proxyDeviation: δ(t), zero for an affine curve (compiled so for a table of affine
// elements only, kTableHasCurves). Requires kind != kProxyFallback.
vec3 proxyDeviation(ProxyCurve curve, float t) {
  if (!kTableHasCurves || curve.kind == kProxyAffineCurve) return vec3(0.0);
  return proxyCatmullRom(curve, t);
}

// xiray::proxyXi: ξ(t) = b(t) + δ(t) at x = x(t).
vec3 proxyXi(ProxyCurve curve, ProxySegmentBaseline baseline, float t, vec3 x) {
  return proxyBaselineXi(baseline, t, x) + proxyDeviation(curve, t);
}

// xiray::proxyDeviationDerivative: δ'(t), zero for an affine curve. Requires kind !=
// kProxyFallback.
vec3 proxyDeviationDerivative(ProxyCurve curve, float t) {
  if (!kTableHasCurves || curve.kind == kProxyAffineCurve) return vec3(0.0);
  int i0, i1, i2, i3;
  float w0, w1, w2, w3;
  catmullRomDerivativeStencil(t, curve.controlPoints, i0, i1, i2, i3, w0, w1, w2, w3);
  vec3 sum = vec3(0.0);  // gathered with constant indices, as proxyCatmullRom
  for (int j = 0; j < kProxyMaxControlPoints; ++j) {
    float w = (j == i0 ? w0 : 0.0) + (j == i1 ? w1 : 0.0) + (j == i2 ? w2 : 0.0) +
              (j == i3 ? w3 : 0.0);
    sum += w * curve.control[j];
  }
  return sum;
}

// The twin of xiray::ProxyStations: the segment's curve at `count` stations t_j = j/(count − 1)
// (count clamped to [2, kProxyMaxStations]), ξ(t_j) = b(t_j) + δ(t_j) and its derivative
// ξ'(t_j) = b'(t_j) + δ'(t_j) (proxyBaselineJet, proxyDeviationDerivative), once each per
// segment; a sample then costs the piecewise cubic Hermite interpolant alone
// (proxyStationXi), no q(x) and no G. The arrays are written and read with constant indices only (see the
// top of this file); the loop runs to the element's own count, so a row of lanes pays for its
// largest.
struct ProxyStations {
  int count;
  vec3 xi[kProxyMaxStations];
  vec3 tangent[kProxyMaxStations];  // dξ/dt
};

// xiray::proxyStations.
ProxyStations proxyStations(ProxyCurve curve, ProxySegmentBaseline baseline, int count, vec3 xIn,
                            vec3 xOut) {
  ProxyStations st;
  st.count = clamp(count, 2, kProxyMaxStations);
  for (int i = 0; i < kProxyMaxStations; ++i) {
    st.xi[i] = vec3(0.0);
    st.tangent[i] = vec3(0.0);
  }
  int last = st.count - 1;
  vec3 dxdt = xOut - xIn;
  for (int j = 0; j < st.count; ++j) {
    float t = float(j) / float(last);
    vec3 b, db;
    proxyBaselineJet(baseline, t, xIn + t * dxdt, dxdt, b, db);
    vec3 xi = b + proxyDeviation(curve, t);
    vec3 tangent = db + proxyDeviationDerivative(curve, t);
    for (int i = 0; i < kProxyMaxStations; ++i)
      if (i == j) {
        st.xi[i] = xi;
        st.tangent[i] = tangent;
      }
  }
  return st;
}

// The element's station count (kBindingProxyBaseline, row 1's w; 0 = exact per sample).
int proxyStationCount(uint e) { return int(texelFetch(proxyBaselines, int(e * 3u + 1u)).w); }

// xiray::ProxyStations::at: ξ(t) on the stations' Hermite interpolant.
vec3 proxyStationXi(ProxyStations st, float t) {
  float w0, w1, w2, w3;
  int s = proxyHermiteStencil(t, st.count, w0, w1, w2, w3);
  // The interval's two stations, selected with constant indices (see the top of this file).
  vec3 p0 = st.xi[0], m0 = st.tangent[0], p1 = st.xi[1], m1 = st.tangent[1];
  for (int j = 1; j < kProxyMaxStations - 1; ++j)
    if (j == s) {
      p0 = st.xi[j];
      m0 = st.tangent[j];
      p1 = st.xi[j + 1];
      m1 = st.tangent[j + 1];
    }
  return w0 * p0 + w1 * m0 + w2 * p1 + w3 * m1;
}

#endif
