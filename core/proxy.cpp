#include "core/proxy.h"

#include <algorithm>

#include <Eigen/QR>

#include "core/check.h"
#include "core/element.h"
#include "shaders/shared/proxy_math.h"

namespace xiray {

bool ProxyTable::consistent() const {
  if (facePoints < 2 || controlPoints < 3 || controlPoints > kMaxControlPoints) return false;
  const size_t e = elementCount, p = pointsPerElement();
  if (baselineDegree < 0 || baselineDegree > kProxyMaxBaselineDegree) return false;
  if (baselineSplineSize != 0 && (baselineSplineSize < kProxyMinBaselineSpline ||
                                  baselineSplineSize > kProxyMaxBaselineSpline))
    return false;
  const size_t terms = proxyBaselineTerms(baselineDegree);
  const size_t spline = static_cast<size_t>(baselineSplineSize) * baselineSplineSize *
                        baselineSplineSize;
  const size_t domainSize = baselineDegree > 0 || baselineSplineSize > 0 ? e * 6 : 0;
  if (baselineDomain.size() != domainSize || baselinePolynomial.size() != e * terms * 3 ||
      baselineSpline.size() != e * spline * 3)
    return false;
  for (uint8_t b : baseline) {
    if (baselineDegree == 0 && b == static_cast<uint8_t>(ProxyBaseline::Polynomial)) return false;
    if (baselineSplineSize == 0 && b == static_cast<uint8_t>(ProxyBaseline::Spline)) return false;
  }
  return degenerate.size() == e * 6 && affine.size() == e && baseline.size() == e &&
         baselineMatrix.size() == e * 9 && cluster.size() == e * p * p &&
         centroids.size() % (3 * static_cast<size_t>(interiorControlPoints())) == 0 &&
         stats.size() == e && (stations.empty() || stations.size() == e);
}

void proxyPointFaceUv(int point, int facePoints, int& face, double& u, double& v) {
  const int k = facePoints, kk = k * k;
  face = point / kk;
  const int rest = point - face * kk;
  const int b = rest / k, a = rest - b * k;
  u = static_cast<double>(a) / (k - 1);
  v = static_cast<double>(b) / (k - 1);
}

Eigen::Vector3d proxyPointXi(int point, int facePoints) {
  int face;
  double u, v;
  proxyPointFaceUv(point, facePoints, face, u, v);
  return faceXi(face, u, v);
}

const char* toString(ProxyBaseline baseline) {
  switch (baseline) {
    case ProxyBaseline::XiChord: return "xi-chord";
    case ProxyBaseline::Coordinates: return "coordinates";
    case ProxyBaseline::Polynomial: return "polynomial";
    case ProxyBaseline::Spline: return "spline";
  }
  return "?";
}

namespace {

/// T_0(z) .. T_d(z), Chebyshev polynomials of the first kind.
void chebyshev(double z, int degree, double* values) {
  values[0] = 1.0;
  if (degree >= 1) values[1] = z;
  for (int n = 2; n <= degree; ++n) values[n] = 2.0 * z * values[n - 1] - values[n - 2];
}

/// T_0 .. T_d at z and their derivatives dT_n/dz.
void chebyshevWithDerivative(double z, int degree, double* values, double* derivatives) {
  chebyshev(z, degree, values);
  derivatives[0] = 0.0;
  if (degree >= 1) derivatives[1] = 1.0;
  for (int n = 2; n <= degree; ++n)
    derivatives[n] = 2.0 * values[n - 1] + 2.0 * z * derivatives[n - 1] - derivatives[n - 2];
}

}  // namespace

void proxyPolynomialBasis(const Eigen::Vector3d& z, int degree, double* basis) {
  double t0[kProxyMaxBaselineDegree + 1], t1[kProxyMaxBaselineDegree + 1],
      t2[kProxyMaxBaselineDegree + 1];
  chebyshev(z[0], degree, t0);
  chebyshev(z[1], degree, t1);
  chebyshev(z[2], degree, t2);
  int n = 0;
  for (int a = 0; a <= degree; ++a)
    for (int b = 0; a + b <= degree; ++b)
      for (int c = 0; a + b + c <= degree; ++c) basis[n++] = t0[a] * t1[b] * t2[c];
}


Eigen::Vector3d ProxyBaselinePolynomial::evaluate(const Eigen::Vector3d& q) const {
  const Eigen::Vector3d z = (q - centre).cwiseQuotient(halfWidth);
  if (splineSize > 0) {
    const int n = splineSize;
    int start[3];
    double w[3][4];
    for (int d = 0; d < 3; ++d)
      start[d] = pm::proxySplineInterval(z[d], n, w[d][0], w[d][1], w[d][2], w[d][3]);
    Eigen::Vector3d xi(0, 0, 0);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int c = 0; c < 4; ++c) {
          const double* v =
              &spline[(((start[0] + a) * n + start[1] + b) * n + start[2] + c) * 3];
          xi += w[0][a] * w[1][b] * w[2][c] * Eigen::Vector3d(v[0], v[1], v[2]);
        }
    return xi;
  }
  double basis[proxyPolynomialTerms(kProxyMaxBaselineDegree)];
  proxyPolynomialBasis(z, degree, basis);
  Eigen::Vector3d xi(0, 0, 0);
  const int terms = proxyPolynomialTerms(degree);
  for (int n = 0; n < terms; ++n)
    xi += basis[n] * Eigen::Vector3d(coefficients[n * 3], coefficients[n * 3 + 1],
                                     coefficients[n * 3 + 2]);
  return xi;
}

Eigen::Vector3d ProxyBaselinePolynomial::evaluatePolynomial(const Eigen::Vector3d& q,
                                                            const Eigen::Vector3d& dq,
                                                            Eigen::Vector3d& derivative) const {
  XIRAY_CHECK(splineSize == 0);
  const Eigen::Vector3d z = (q - centre).cwiseQuotient(halfWidth);
  const Eigen::Vector3d dz = dq.cwiseQuotient(halfWidth);
  double t[3][kProxyMaxBaselineDegree + 1], dt[3][kProxyMaxBaselineDegree + 1];
  for (int d = 0; d < 3; ++d) chebyshevWithDerivative(z[d], degree, t[d], dt[d]);
  // The terms in evaluate's order, with the same basis products, so that the value is
  // evaluate(q)'s.
  Eigen::Vector3d xi(0, 0, 0);
  derivative.setZero();
  int n = 0;
  for (int a = 0; a <= degree; ++a)
    for (int b = 0; a + b <= degree; ++b)
      for (int c = 0; a + b + c <= degree; ++c, ++n) {
        const Eigen::Vector3d coefficient(coefficients[n * 3], coefficients[n * 3 + 1],
                                          coefficients[n * 3 + 2]);
        xi += (t[0][a] * t[1][b] * t[2][c]) * coefficient;
        derivative += (dt[0][a] * dz[0] * t[1][b] * t[2][c] + t[0][a] * dt[1][b] * dz[1] * t[2][c] +
                       t[0][a] * t[1][b] * dt[2][c] * dz[2]) *
                      coefficient;
      }
  return xi;
}

Eigen::Vector3d ProxyBaselinePolynomial::evaluateSpline(const Eigen::Vector3d& q,
                                                        const Eigen::Vector3d& dq,
                                                        Eigen::Vector3d& derivative) const {
  XIRAY_CHECK(splineSize > 0);
  const Eigen::Vector3d z = (q - centre).cwiseQuotient(halfWidth);
  const Eigen::Vector3d dz = dq.cwiseQuotient(halfWidth);
  const int n = splineSize;
  int start[3];
  double w[3][4], dw[3][4];
  for (int d = 0; d < 3; ++d) {
    start[d] = pm::proxySplineInterval(z[d], n, w[d][0], w[d][1], w[d][2], w[d][3]);
    pm::proxySplineWeightDerivatives(z[d], n, dw[d][0], dw[d][1], dw[d][2], dw[d][3]);
    for (double& v : dw[d]) v *= dz[d];
  }
  Eigen::Vector3d xi(0, 0, 0);
  derivative.setZero();
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c) {
        const double* v = &spline[(((start[0] + a) * n + start[1] + b) * n + start[2] + c) * 3];
        const Eigen::Vector3d p(v[0], v[1], v[2]);
        xi += w[0][a] * w[1][b] * w[2][c] * p;
        derivative += (dw[0][a] * w[1][b] * w[2][c] + w[0][a] * dw[1][b] * w[2][c] +
                       w[0][a] * w[1][b] * dw[2][c]) *
                      p;
      }
  return xi;
}

ProxyBaselinePolynomial ProxyTable::baselinePolynomialOf(int element) const {
  ProxyBaselinePolynomial g;
  const ProxyBaseline kind = baselineOf(element);
  if (kind != ProxyBaseline::Polynomial && kind != ProxyBaseline::Spline) return g;
  const double* d = &baselineDomain[static_cast<size_t>(element) * 6];
  g.centre = {d[0], d[1], d[2]};
  g.halfWidth = {d[3], d[4], d[5]};
  if (kind == ProxyBaseline::Spline) {
    g.splineSize = baselineSplineSize;
    const size_t size = static_cast<size_t>(baselineSplineSize) * baselineSplineSize *
                        baselineSplineSize * 3;
    const double* c = &baselineSpline[static_cast<size_t>(element) * size];
    g.spline.assign(c, c + size);
    return g;
  }
  g.degree = baselineDegree;
  const size_t terms = proxyPolynomialTerms(baselineDegree);
  const double* c = &baselinePolynomial[static_cast<size_t>(element) * terms * 3];
  std::copy(c, c + terms * 3, g.coefficients.begin());
  return g;
}

Eigen::Matrix3d ProxyTable::baselineMatrixOf(int element) const {
  Eigen::Matrix3d m;
  const double* v = &baselineMatrix[static_cast<size_t>(element) * 9];
  m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return m;
}

Eigen::Matrix3d proxyBaselineMatrix(const Element& element) {
  constexpr int n = 5;
  Eigen::Matrix<double, n * n * n, 4> a;
  Eigen::Matrix<double, n * n * n, 3> b;
  int row = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k, ++row) {
        const Eigen::Vector3d xi((i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n);
        const Eigen::Vector3d q = element.components(xi);
        a.row(row) << q[0], q[1], q[2], 1.0;
        b.row(row) = xi.transpose();
      }
  const Eigen::Matrix<double, 4, 3> fit = a.colPivHouseholderQr().solve(b);
  return fit.topRows<3>().transpose();
}

namespace {

int proxyCoordinateCode(const Element& element) {
  switch (element.coordinates().type) {
    case CoordinateSystemType::RectangularCartesian: return XR_COORDINATES_RECTANGULAR;
    case CoordinateSystemType::CylindricalPolar: return XR_COORDINATES_CYLINDRICAL;
    case CoordinateSystemType::ProlateSpheroidal: return XR_COORDINATES_PROLATE;
  }
  return XR_COORDINATES_RECTANGULAR;
}

/// q(x), θ unwrapped to within π of thetaRef.
Eigen::Vector3d coordinatesOf(int code, double focus, const Eigen::Vector3d& x,
                              double thetaRef) {
  Eigen::Vector3d q;
  pm::coordinatesFromWorld(code, focus, x[0], x[1], x[2], thetaRef, q[0], q[1], q[2]);
  return q;
}

/// The component of q that is an angle θ (unwrapped), or -1.
int angleComponent(int code) {
  return code == XR_COORDINATES_CYLINDRICAL ? 1 : code == XR_COORDINATES_PROLATE ? 2 : -1;
}

}  // namespace

ProxySegmentBaseline proxySegmentBaseline(ProxyBaseline baseline, const Eigen::Matrix3d& matrix,
                                          const ProxyBaselinePolynomial& polynomial,
                                          const Element& element, const Eigen::Vector3d& xiIn,
                                          const Eigen::Vector3d& xiOut,
                                          const Eigen::Vector3d& xIn,
                                          const Eigen::Vector3d& xOut) {
  ProxySegmentBaseline b;
  b.kind = baseline;
  b.xiIn = xiIn;
  b.rest = xiOut - xiIn;
  if (baseline == ProxyBaseline::XiChord) return b;
  b.coordinates = proxyCoordinateCode(element);
  b.focus = element.coordinates().focus;
  if (baseline == ProxyBaseline::Polynomial || baseline == ProxyBaseline::Spline) {
    XIRAY_CHECK(baseline == ProxyBaseline::Polynomial ? polynomial.degree >= 1
                                                      : polynomial.splineSize >= 4);
    b.polynomial = polynomial;
    const int a = angleComponent(b.coordinates);
    // The element's own coordinates at the ends: the world point's θ is undefined on the
    // axis, where a collapsed face lies, but components(ξ) is not.
    Eigen::Vector3d qIn = element.components(xiIn), qOut = element.components(xiOut);
    if (a >= 0) {
      qIn[a] = pm::unwrapAngle(qIn[a], polynomial.centre[a]);
      qOut[a] = pm::unwrapAngle(qOut[a], polynomial.centre[a]);
    }
    b.qIn = qIn;
    b.correctionIn = xiIn - polynomial.evaluate(qIn);
    b.correctionOut = xiOut - polynomial.evaluate(qOut);
    return b;
  }
  b.matrix = matrix;
  b.qIn = coordinatesOf(b.coordinates, b.focus, xIn, 0.0);
  const int a = angleComponent(b.coordinates);
  const Eigen::Vector3d qOut = coordinatesOf(b.coordinates, b.focus, xOut, a >= 0 ? b.qIn[a] : 0.0);
  b.rest -= matrix * (qOut - b.qIn);
  return b;
}

ProxySegmentBaseline proxySegmentBaseline(const ProxyTable& table, int element,
                                          const Element& geometry, const Eigen::Vector3d& xiIn,
                                          const Eigen::Vector3d& xiOut,
                                          const Eigen::Vector3d& xIn,
                                          const Eigen::Vector3d& xOut) {
  XIRAY_CHECK(element >= 0 && element < table.elementCount);
  return proxySegmentBaseline(table.baselineOf(element), table.baselineMatrixOf(element),
                              table.baselinePolynomialOf(element), geometry, xiIn, xiOut, xIn,
                              xOut);
}

Eigen::Vector3d proxyBaselineXi(const ProxySegmentBaseline& b, double t,
                                const Eigen::Vector3d& x) {
  if (b.kind == ProxyBaseline::XiChord) return b.xiIn + t * b.rest;
  const int a = angleComponent(b.coordinates);
  if (b.kind == ProxyBaseline::Polynomial || b.kind == ProxyBaseline::Spline) {
    // The ends exactly, also where the world point lies on the coordinates' axis.
    if (t <= 0.0) return b.xiIn;
    if (t >= 1.0) return b.xiIn + b.rest;
    const Eigen::Vector3d q =
        coordinatesOf(b.coordinates, b.focus, x, a >= 0 ? b.polynomial.centre[a] : 0.0);
    return b.polynomial.evaluate(q) + (1.0 - t) * b.correctionIn + t * b.correctionOut;
  }
  const Eigen::Vector3d q = coordinatesOf(b.coordinates, b.focus, x, a >= 0 ? b.qIn[a] : 0.0);
  return b.xiIn + b.matrix * (q - b.qIn) + t * b.rest;
}

void proxyBaselineJet(const ProxySegmentBaseline& b, double t, const Eigen::Vector3d& x,
                      const Eigen::Vector3d& dxdt, Eigen::Vector3d& value,
                      Eigen::Vector3d& derivative) {
  if (b.kind == ProxyBaseline::XiChord) {
    value = b.xiIn + t * b.rest;
    derivative = b.rest;
    return;
  }
  const int a = angleComponent(b.coordinates);
  const bool fitted = b.kind == ProxyBaseline::Spline || b.kind == ProxyBaseline::Polynomial;
  const double thetaRef = a < 0 ? 0.0 : fitted ? b.polynomial.centre[a] : b.qIn[a];
  const Eigen::Vector3d q = coordinatesOf(b.coordinates, b.focus, x, thetaRef);
  Eigen::Vector3d dq;
  pm::coordinatesDerivative(b.coordinates, b.focus, q[0], q[1], q[2], dxdt[0], dxdt[1], dxdt[2],
                            dq[0], dq[1], dq[2]);
  if (fitted) {
    value = (b.kind == ProxyBaseline::Spline ? b.polynomial.evaluateSpline(q, dq, derivative)
                                              : b.polynomial.evaluatePolynomial(q, dq, derivative)) +
            (1.0 - t) * b.correctionIn + t * b.correctionOut;
    derivative += b.correctionOut - b.correctionIn;
    // The ends exactly, as proxyBaselineXi.
    if (t <= 0.0) value = b.xiIn;
    if (t >= 1.0) value = b.xiIn + b.rest;
    return;
  }
  value = b.xiIn + b.matrix * (q - b.qIn) + t * b.rest;
  derivative = b.matrix * dq + b.rest;
}

Eigen::Vector3d proxyXi(const ProxyCurve& curve, const ProxySegmentBaseline& baseline, double t,
                        const Eigen::Vector3d& x) {
  return proxyBaselineXi(baseline, t, x) + proxyDeviation(curve, t);
}

const char* toString(ProxyLookupMode mode) {
  switch (mode) {
    case ProxyLookupMode::Blend: return "blend";
    case ProxyLookupMode::Nearest: return "nearest";
  }
  return "?";
}

namespace {

/// The four grid points around (u, v) on `face` and their bilinear weights.
void cornerStencil(int face, const Eigen::Vector2d& uv, int k, int points[4], double weights[4]) {
  double fu, fv;
  const int a0 = pm::proxyGridCell(uv[0], k, fu);
  const int b0 = pm::proxyGridCell(uv[1], k, fv);
  pm::proxyBilinearWeights(fu, fv, weights[0], weights[1], weights[2], weights[3]);
  points[0] = pm::proxyPointIndex(face, a0, b0, k);
  points[1] = pm::proxyPointIndex(face, a0 + 1, b0, k);
  points[2] = pm::proxyPointIndex(face, a0, b0 + 1, k);
  points[3] = pm::proxyPointIndex(face, a0 + 1, b0 + 1, k);
}

}  // namespace

ProxyCurve lookupProxyCurve(const ProxyTable& table, int element, int faceIn,
                            const Eigen::Vector2d& uvIn, int faceOut,
                            const Eigen::Vector2d& uvOut, ProxyLookupMode mode) {
  XIRAY_CHECK(element >= 0 && element < table.elementCount);
  XIRAY_CHECK(faceIn >= 0 && faceIn < 6 && faceOut >= 0 && faceOut < 6);
  ProxyCurve curve;
  const int c = table.controlPoints;
  curve.controlPoints = c;
  for (int i = 0; i < c; ++i) curve.control[i].setZero();
  const int k = table.facePoints;
  const int interior = table.interiorControlPoints();
  const size_t clusters = table.clusterCount();
  // An affine element's baseline serves any chord inside it, whatever its proxies' validity.
  if (table.affine[element]) {
    curve.validWeight = 1.0;
    curve.kind = ProxyCurveKind::Affine;
    return curve;
  }

  if (mode == ProxyLookupMode::Nearest) {
    const int pIn = pm::proxyPointIndex(faceIn, pm::proxyNearestGridIndex(uvIn[0], k),
                                        pm::proxyNearestGridIndex(uvIn[1], k), k);
    const int pOut = pm::proxyPointIndex(faceOut, pm::proxyNearestGridIndex(uvOut[0], k),
                                         pm::proxyNearestGridIndex(uvOut[1], k), k);
    const uint32_t id = table.clusterOf(element, pIn, pOut);
    if (id == kInvalidProxy) return curve;
    XIRAY_CHECK(id < clusters);
    curve.validWeight = 1.0;
    for (int i = 0; i < interior; ++i) curve.control[i + 1] = table.centroidPoint(id, i);
    curve.kind = ProxyCurveKind::Curve;
    return curve;
  }

  int pointsIn[4], pointsOut[4];
  double weightsIn[4], weightsOut[4];
  cornerStencil(faceIn, uvIn, k, pointsIn, weightsIn);
  cornerStencil(faceOut, uvOut, k, pointsOut, weightsOut);
  uint32_t ids[16];
  double weights[16];
  double valid = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int o = 0; o < 4; ++o) {
      const int n = i * 4 + o;
      ids[n] = table.clusterOf(element, pointsIn[i], pointsOut[o]);
      weights[n] = ids[n] == kInvalidProxy ? 0.0 : weightsIn[i] * weightsOut[o];
      valid += weights[n];
    }
  curve.validWeight = valid;
  if (valid < 0.5) return curve;
  for (int n = 0; n < 16; ++n) {
    if (weights[n] == 0.0) continue;
    XIRAY_CHECK(ids[n] < clusters);
    const double w = weights[n] / valid;
    for (int i = 0; i < interior; ++i) curve.control[i + 1] += w * table.centroidPoint(ids[n], i);
  }
  curve.kind = ProxyCurveKind::Curve;
  return curve;
}

Eigen::Vector3d catmullRom(const Eigen::Vector3d* values, int count, double t) {
  int i0, i1, i2, i3;
  double w0, w1, w2, w3;
  pm::catmullRomStencil(t, count, i0, i1, i2, i3, w0, w1, w2, w3);
  return w0 * values[i0] + w1 * values[i1] + w2 * values[i2] + w3 * values[i3];
}

Eigen::Vector3d proxyDeviation(const ProxyCurve& curve, double t) {
  XIRAY_CHECK(curve.kind != ProxyCurveKind::Fallback);
  if (curve.kind == ProxyCurveKind::Affine) return Eigen::Vector3d::Zero();
  return catmullRom(curve.control.data(), curve.controlPoints, t);
}

Eigen::Vector3d proxyXi(const ProxyCurve& curve, const Eigen::Vector3d& xiIn,
                        const Eigen::Vector3d& xiOut, double t) {
  return (1.0 - t) * xiIn + t * xiOut + proxyDeviation(curve, t);
}

Eigen::Vector3d proxyDeviationDerivative(const ProxyCurve& curve, double t) {
  XIRAY_CHECK(curve.kind != ProxyCurveKind::Fallback);
  if (curve.kind == ProxyCurveKind::Affine) return Eigen::Vector3d::Zero();
  int i0, i1, i2, i3;
  double w0, w1, w2, w3;
  pm::catmullRomDerivativeStencil(t, curve.controlPoints, i0, i1, i2, i3, w0, w1, w2, w3);
  const auto& p = curve.control;
  return w0 * p[i0] + w1 * p[i1] + w2 * p[i2] + w3 * p[i3];
}

Eigen::Vector3d ProxyStations::at(double t) const {
  double w0, w1, w2, w3;
  const int s = pm::proxyHermiteStencil(t, count, w0, w1, w2, w3);
  return w0 * xi[s] + w1 * tangent[s] + w2 * xi[s + 1] + w3 * tangent[s + 1];
}

ProxyStations proxyStations(const ProxyCurve& curve, const ProxySegmentBaseline& baseline,
                            int count, const Eigen::Vector3d& xIn, const Eigen::Vector3d& xOut) {
  ProxyStations st;
  st.count = std::clamp(count, 2, kProxyMaxStations);
  for (Eigen::Vector3d& v : st.xi) v.setZero();
  for (Eigen::Vector3d& v : st.tangent) v.setZero();
  const int last = st.count - 1;
  const Eigen::Vector3d dxdt = xOut - xIn;
  for (int j = 0; j < st.count; ++j) {
    const double t = double(j) / last;
    Eigen::Vector3d b, db;
    proxyBaselineJet(baseline, t, xIn + t * dxdt, dxdt, b, db);
    st.xi[j] = b + proxyDeviation(curve, t);
    st.tangent[j] = db + proxyDeviationDerivative(curve, t);
  }
  return st;
}

}  // namespace xiray
