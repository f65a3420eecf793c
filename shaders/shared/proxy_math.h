#ifndef XIRAY_SHADERS_SHARED_PROXY_MATH_H
#define XIRAY_SHADERS_SHARED_PROXY_MATH_H
// Proxy-ray lookup arithmetic (docs/design.md §7), single source for C++ (core/proxy.cpp,
// precompute/proxy_trace.cpp) and GLSL (shaders/proxy.glsl). Written in the GLSL ∩ C++ subset:
// scalar int / XR_REAL arithmetic, floor and clamp, output parameters through XR_OUT(T) (and
// XR_INOUT(T) for those also read);
// XR_FN marks functions (inline in C++), XR_CONSTEXPR_FN those C++ also needs at compile time
// (array sizes). XR_REAL is double in C++ and float in GLSL unless the shader defines it (e.g.
// as double where shaderFloat64 is used) before including this file.

#ifdef __cplusplus
#include <algorithm>
#include <cmath>
namespace xiray::pm {
using std::clamp;
using std::floor;
using std::sqrt;
using std::log;
using std::max;
using std::sin;
using std::cos;
using std::sinh;
using std::cosh;
#define XR_ATAN2(y, x) std::atan2(y, x)
#define XR_REAL double
#define XR_OUT(T) T&
#define XR_INOUT(T) T&
#define XR_FN inline
#define XR_CONSTEXPR_FN constexpr
#else
#ifndef XR_REAL
#define XR_REAL float
#endif
#define XR_OUT(T) out T
#define XR_INOUT(T) inout T
#define XR_FN
#define XR_CONSTEXPR_FN
#define XR_ATAN2(y, x) atan(y, x)
#endif

// Terms T(d) = (d+1)(d+2)(d+3)/6 of a trivariate polynomial of total degree d.
XR_CONSTEXPR_FN int proxyPolynomialTerms(int degree) {
  return (degree + 1) * (degree + 2) * (degree + 3) / 6;
}

// Coefficient vectors per element of a table whose polynomial baselines have degree d: T(d),
// or none where d = 0 (the table holds no polynomial baseline).
XR_CONSTEXPR_FN int proxyBaselineTerms(int degree) {
  return degree > 0 ? proxyPolynomialTerms(degree) : 0;
}

// Index of face grid point (a, b) on face f with k×k points: p = f·k² + b·k + a.
XR_FN int proxyPointIndex(int face, int a, int b, int k) { return face * k * k + b * k + a; }

// Lower grid index of the cell holding face parameter u ∈ [0, 1] on a k-point grid
// (u_a = a/(k−1)), and the fraction of u within it (0 at grid point a0, 1 at a0 + 1).
XR_FN int proxyGridCell(XR_REAL u, int k, XR_OUT(XR_REAL) fraction) {
  XR_REAL g = clamp(u, XR_REAL(0), XR_REAL(1)) * XR_REAL(k - 1);
  int a0 = clamp(int(floor(g)), 0, k - 2);
  fraction = g - XR_REAL(a0);
  return a0;
}

// Nearest grid index to u ∈ [0, 1] on a k-point grid (the seed's nearest-proxy lookup).
XR_FN int proxyNearestGridIndex(XR_REAL u, int k) {
  XR_REAL g = clamp(u, XR_REAL(0), XR_REAL(1)) * XR_REAL(k - 1);
  return clamp(int(floor(g + XR_REAL(0.5))), 0, k - 1);
}

// Bilinear weights of the four grid points (a0, b0), (a0+1, b0), (a0, b0+1), (a0+1, b0+1)
// for in-cell fractions (fu, fv). They sum to one.
XR_FN void proxyBilinearWeights(XR_REAL fu, XR_REAL fv, XR_OUT(XR_REAL) w00, XR_OUT(XR_REAL) w10,
                          XR_OUT(XR_REAL) w01, XR_OUT(XR_REAL) w11) {
  w00 = (XR_REAL(1) - fu) * (XR_REAL(1) - fv);
  w10 = fu * (XR_REAL(1) - fv);
  w01 = (XR_REAL(1) - fu) * fv;
  w11 = fu * fv;
}

// Uniform Catmull-Rom weights (tension ½) of P[s−1], P[s], P[s+1], P[s+2] at local parameter
// τ ∈ [0, 1] of segment s: the curve passes through P[s] at τ = 0 and P[s+1] at τ = 1.
XR_FN void catmullRomWeights(XR_REAL tau, XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1, XR_OUT(XR_REAL) w2,
                       XR_OUT(XR_REAL) w3) {
  XR_REAL t2 = tau * tau;
  XR_REAL t3 = t2 * tau;
  w0 = XR_REAL(0.5) * (-t3 + XR_REAL(2) * t2 - tau);
  w1 = XR_REAL(0.5) * (XR_REAL(3) * t3 - XR_REAL(5) * t2 + XR_REAL(2));
  w2 = XR_REAL(0.5) * (XR_REAL(-3) * t3 + XR_REAL(4) * t2 + tau);
  w3 = XR_REAL(0.5) * (t3 - t2);
}

// The segment s of a uniform Catmull-Rom spline through C ≥ 2 control points at t_i = i/(C−1)
// that holds t ∈ [0, 1], and t's local parameter τ ∈ [0, 1] in it.
XR_FN int catmullRomSegment(XR_REAL t, int controlPoints, XR_OUT(XR_REAL) tau) {
  int segments = controlPoints - 1;
  XR_REAL g = clamp(t, XR_REAL(0), XR_REAL(1)) * XR_REAL(segments);
  int s = clamp(int(floor(g)), 0, segments - 1);
  tau = g - XR_REAL(s);
  return s;
}

// The control indices of segment s's weights w0..w3 (of P[s−1] .. P[s+2]), with the phantom end
// points, P[−1] = 2P[0] − P[1] and P[C] = 2P[C−1] − P[C−2], folded into the weights so that every
// index lies in [0, C−1]. Linear in the weights: it serves their derivatives too.
XR_FN void catmullRomFoldEnds(int s, int controlPoints, XR_OUT(int) i0, XR_OUT(int) i1,
                              XR_OUT(int) i2, XR_OUT(int) i3, XR_INOUT(XR_REAL) w0,
                              XR_INOUT(XR_REAL) w1, XR_INOUT(XR_REAL) w2,
                              XR_INOUT(XR_REAL) w3) {
  i0 = s - 1;
  i1 = s;
  i2 = s + 1;
  i3 = s + 2;
  if (s == 0) {  // P[−1] = 2P[0] − P[1]
    w1 = w1 + XR_REAL(2) * w0;
    w2 = w2 - w0;
    w0 = XR_REAL(0);
    i0 = 0;
  }
  if (s == controlPoints - 2) {  // P[C] = 2P[C−1] − P[C−2]
    w2 = w2 + XR_REAL(2) * w3;
    w1 = w1 - w3;
    w3 = XR_REAL(0);
    i3 = controlPoints - 1;
  }
}

// The four control indices and weights of a uniform Catmull-Rom spline through C ≥ 2 control
// points P[0..C−1] at t_i = i/(C−1), evaluated at t ∈ [0, 1], the phantom end points by
// reflection (catmullRomFoldEnds): f(t) = Σ w_n P[i_n].
XR_FN void catmullRomStencil(XR_REAL t, int controlPoints, XR_OUT(int) i0, XR_OUT(int) i1,
                       XR_OUT(int) i2, XR_OUT(int) i3, XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1,
                       XR_OUT(XR_REAL) w2, XR_OUT(XR_REAL) w3) {
  XR_REAL tau;
  int s = catmullRomSegment(t, controlPoints, tau);
  catmullRomWeights(tau, w0, w1, w2, w3);
  catmullRomFoldEnds(s, controlPoints, i0, i1, i2, i3, w0, w1, w2, w3);
}

// The same for the spline's derivative in t: f'(t) = Σ w_n P[i_n] (one-sided at the knots,
// from the segment catmullRomSegment picks).
XR_FN void catmullRomDerivativeStencil(XR_REAL t, int controlPoints, XR_OUT(int) i0,
                                       XR_OUT(int) i1, XR_OUT(int) i2, XR_OUT(int) i3,
                                       XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1,
                                       XR_OUT(XR_REAL) w2, XR_OUT(XR_REAL) w3) {
  XR_REAL tau;
  int s = catmullRomSegment(t, controlPoints, tau);
  XR_REAL scale = XR_REAL(0.5) * XR_REAL(controlPoints - 1);  // ½ of dτ/dt
  XR_REAL t2 = tau * tau;
  w0 = scale * (XR_REAL(-3) * t2 + XR_REAL(4) * tau - XR_REAL(1));
  w1 = scale * (XR_REAL(9) * t2 - XR_REAL(10) * tau);
  w2 = scale * (XR_REAL(-9) * t2 + XR_REAL(8) * tau + XR_REAL(1));
  w3 = scale * (XR_REAL(3) * t2 - XR_REAL(2) * tau);
  catmullRomFoldEnds(s, controlPoints, i0, i1, i2, i3, w0, w1, w2, w3);
}

// Piecewise cubic Hermite interpolation through `count` ≥ 2 stations p_j with derivatives m_j =
// dp/dt at t_j = j/(count − 1) (the proxy's stations, core/proxy.h ProxyStations): the interval
// s (0 ≤ s ≤ count − 2) that holds t ∈ [0, 1] and the weights of p_s, m_s, p_{s+1}, m_{s+1},
// f(t) = w0 p_s + w1 m_s + w2 p_{s+1} + w3 m_{s+1} (the derivatives' weights include the
// interval's length h). Exact for cubics; O(h⁴) for a smooth curve.
// The weights alone, for the local parameter f ∈ [0, 1] of an interval of length h (what a
// caller that already knows the interval needs: shaders/proxy.comp integrateStations).
XR_FN void proxyHermiteWeights(XR_REAL f, XR_REAL h, XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1,
                               XR_OUT(XR_REAL) w2, XR_OUT(XR_REAL) w3) {
  XR_REAL f2 = f * f;
  XR_REAL f3 = f2 * f;
  w0 = XR_REAL(2) * f3 - XR_REAL(3) * f2 + XR_REAL(1);
  w1 = (f3 - XR_REAL(2) * f2 + f) * h;
  w2 = XR_REAL(3) * f2 - XR_REAL(2) * f3;
  w3 = (f3 - f2) * h;
}

XR_FN int proxyHermiteStencil(XR_REAL t, int count, XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1,
                              XR_OUT(XR_REAL) w2, XR_OUT(XR_REAL) w3) {
  XR_REAL f;
  int s = catmullRomSegment(t, count, f);
  proxyHermiteWeights(f, XR_REAL(1) / XR_REAL(count - 1), w0, w1, w2, w3);
  return s;
}

// The uniform cubic B-spline with n ≥ 4 control points on [−1, 1] (n − 3 intervals): the
// interval i holding z (z clamped to [−1, 1]) and z's local parameter t ∈ [0, 1] in it.
XR_FN int proxySplineCell(XR_REAL z, int n, XR_OUT(XR_REAL) t) {
  int intervals = n - 3;
  XR_REAL g = (clamp(z, XR_REAL(-1), XR_REAL(1)) + XR_REAL(1)) * XR_REAL(0.5) * XR_REAL(intervals);
  int i = clamp(int(floor(g)), 0, intervals - 1);
  t = g - XR_REAL(i);
  return i;
}

// The same spline: the first of the four control points that carry z and their weights, which
// sum to one.
XR_FN int proxySplineInterval(XR_REAL z, int n, XR_OUT(XR_REAL) w0, XR_OUT(XR_REAL) w1,
                              XR_OUT(XR_REAL) w2, XR_OUT(XR_REAL) w3) {
  XR_REAL t;
  int i = proxySplineCell(z, n, t);
  XR_REAL s = XR_REAL(1) - t;
  XR_REAL t2 = t * t;
  XR_REAL t3 = t2 * t;
  w0 = s * s * s / XR_REAL(6);
  w1 = (XR_REAL(3) * t3 - XR_REAL(6) * t2 + XR_REAL(4)) / XR_REAL(6);
  w2 = (XR_REAL(-3) * t3 + XR_REAL(3) * t2 + XR_REAL(3) * t + XR_REAL(1)) / XR_REAL(6);
  w3 = t3 / XR_REAL(6);
  return i;
}

// The derivatives in z of proxySplineInterval's weights (zero where z is clamped), same
// interval; they sum to zero.
XR_FN void proxySplineWeightDerivatives(XR_REAL z, int n, XR_OUT(XR_REAL) d0, XR_OUT(XR_REAL) d1,
                                        XR_OUT(XR_REAL) d2, XR_OUT(XR_REAL) d3) {
  XR_REAL t;
  proxySplineCell(z, n, t);
  // dt/dz = (n − 3)/2 inside [−1, 1], 0 beyond (the clamp).
  XR_REAL scale = (z < XR_REAL(-1) || z > XR_REAL(1)) ? XR_REAL(0) : XR_REAL(0.5) * XR_REAL(n - 3);
  XR_REAL s = XR_REAL(1) - t;
  XR_REAL t2 = t * t;
  d0 = scale * (XR_REAL(-0.5) * s * s);
  d1 = scale * (XR_REAL(1.5) * t2 - XR_REAL(2) * t);
  d2 = scale * (XR_REAL(-1.5) * t2 + t + XR_REAL(0.5));
  d3 = scale * (XR_REAL(0.5) * t2);
}

// Coordinate system codes (core/coordinate_system.h CoordinateSystemType, in that order).
#define XR_COORDINATES_RECTANGULAR 0
#define XR_COORDINATES_CYLINDRICAL 1
#define XR_COORDINATES_PROLATE 2

// Angle a moved by a whole number of turns to within π of `reference` (θ continuity).
XR_FN XR_REAL unwrapAngle(XR_REAL a, XR_REAL reference) {
  XR_REAL turn = XR_REAL(6.283185307179586476925);
  return a + turn * floor((reference - a) / turn + XR_REAL(0.5));
}

// The coordinates q of world point x in a coordinate system (the inverse of
// CoordinateSystem::toCartesian), θ unwrapped to within π of thetaRef:
// - cylindrical polar (r, θ, z): r = |(x, y)|, θ = atan2(y, x);
// - prolate spheroidal (λ, μ, θ), foci (±d, 0, 0): with r± the distances to them,
//   cosh λ = (r+ + r−)/2d, μ = atan2(ρ/(d sinh λ), x/(d cosh λ)) with ρ = |(y, z)|,
//   θ = atan2(z, y). Well conditioned away from the focal segment (λ = 0), where the
//   coordinates themselves are singular.
XR_FN void coordinatesFromWorld(int type, XR_REAL focus, XR_REAL x, XR_REAL y, XR_REAL z,
                                XR_REAL thetaRef, XR_OUT(XR_REAL) q0, XR_OUT(XR_REAL) q1,
                                XR_OUT(XR_REAL) q2) {
  if (type == XR_COORDINATES_CYLINDRICAL) {
    q0 = sqrt(x * x + y * y);
    q1 = unwrapAngle(XR_ATAN2(y, x), thetaRef);
    q2 = z;
  } else if (type == XR_COORDINATES_PROLATE) {
    XR_REAL rho2 = y * y + z * z;
    XR_REAL rPlus = sqrt((x - focus) * (x - focus) + rho2);
    XR_REAL rMinus = sqrt((x + focus) * (x + focus) + rho2);
    XR_REAL ch = max(XR_REAL(0.5) * (rPlus + rMinus) / focus, XR_REAL(1));
    XR_REAL sh = sqrt(max(ch * ch - XR_REAL(1), XR_REAL(0)));
    q0 = log(ch + sh);
    q1 = XR_ATAN2(sqrt(rho2) * ch, x * sh);
    q2 = unwrapAngle(XR_ATAN2(z, y), thetaRef);
  } else {
    q0 = x;
    q1 = y;
    q2 = z;
  }
}

// The rate of change dq/dt of the coordinates q = (q0, q1, q2) of a world point moving at
// dx/dt = (dx, dy, dz): the inverse of ∂x/∂q (CoordinateSystem::toCartesian's Jacobian) applied
// to dx/dt. Both curvilinear systems are orthogonal, so (∂x/∂q)⁻¹ = diag(1/|e_i|²) (∂x/∂q)ᵀ with
// e_i = ∂x/∂q_i:
// - cylindrical polar: e_r = (cos θ, sin θ, 0), e_θ = r(−sin θ, cos θ, 0), e_z = (0, 0, 1);
// - prolate spheroidal: e_λ = d(sinh λ cos μ, cosh λ sin μ cos θ, cosh λ sin μ sin θ),
//   e_μ = d(−cosh λ sin μ, sinh λ cos μ cos θ, sinh λ cos μ sin θ),
//   e_θ = d sinh λ sin μ (0, −sin θ, cos θ), |e_λ|² = |e_μ|² = d²(sinh²λ + sin²μ).
// On the axis (r = 0, or sinh λ sin μ = 0), where θ is undefined, dθ/dt is taken as 0, and on
// the focal points as dλ/dt = dμ/dt = 0.
XR_FN void coordinatesDerivative(int type, XR_REAL focus, XR_REAL q0, XR_REAL q1, XR_REAL q2,
                                 XR_REAL dx, XR_REAL dy, XR_REAL dz, XR_OUT(XR_REAL) dq0,
                                 XR_OUT(XR_REAL) dq1, XR_OUT(XR_REAL) dq2) {
  if (type == XR_COORDINATES_CYLINDRICAL) {
    XR_REAL c = cos(q1), s = sin(q1);
    dq0 = c * dx + s * dy;
    dq1 = q0 > XR_REAL(0) ? (c * dy - s * dx) / q0 : XR_REAL(0);
    dq2 = dz;
  } else if (type == XR_COORDINATES_PROLATE) {
    XR_REAL sh = sinh(q0), ch = cosh(q0), sm = sin(q1), cm = cos(q1);
    XR_REAL ct = cos(q2), st = sin(q2);
    XR_REAL h2 = focus * (sh * sh + sm * sm);  // |e_λ|²/d
    XR_REAL along = ct * dy + st * dz;          // dx/dt along (0, cos θ, sin θ)
    dq0 = h2 > XR_REAL(0) ? (sh * cm * dx + ch * sm * along) / h2 : XR_REAL(0);
    dq1 = h2 > XR_REAL(0) ? (sh * cm * along - ch * sm * dx) / h2 : XR_REAL(0);
    XR_REAL ht = focus * sh * sm;  // |e_θ|
    dq2 = ht != XR_REAL(0) ? (ct * dz - st * dy) / ht : XR_REAL(0);
  } else {
    dq0 = dx;
    dq1 = dy;
    dq2 = dz;
  }
}

#ifdef __cplusplus
}  // namespace xiray::pm
#endif

#endif  // XIRAY_SHADERS_SHARED_PROXY_MATH_H
