#include "precompute/proxy_baseline_fit.h"

#include <algorithm>
#include <vector>

#include <Eigen/QR>
#include <Eigen/SparseCholesky>

#include "core/check.h"
#include "shaders/shared/proxy_math.h"

namespace xiray {

namespace {

/// ξ on an n³ grid of [0, 1]³, the element's coordinates q there (θ continuous), and their box.
struct ElementSamples {
  std::vector<Eigen::Vector3d> xi, q;
  Eigen::Vector3d lo, hi;
  /// A box half width no smaller than a rounding floor (a component that does not vary).
  Eigen::Vector3d halfWidth(double scale) const {
    const double floor = 1e-12 * std::max(1.0, (hi - lo).maxCoeff());
    return (scale * (hi - lo)).cwiseMax(floor);
  }
};

ElementSamples sampleElement(const Element& element, int n) {
  ElementSamples s;
  s.xi.reserve(n * n * n);
  s.q.reserve(n * n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d xi(double(i) / (n - 1), double(j) / (n - 1), double(k) / (n - 1));
        s.xi.push_back(xi);
        s.q.push_back(element.components(xi));
      }
  s.lo = s.hi = s.q[0];
  for (const Eigen::Vector3d& q : s.q) {
    s.lo = s.lo.cwiseMin(q);
    s.hi = s.hi.cwiseMax(q);
  }
  return s;
}

}  // namespace

ProxyBaselinePolynomial fitProxyBaselinePolynomial(const Element& element, int degree) {
  XIRAY_CHECK(degree >= 1 && degree <= kProxyMaxBaselineDegree);
  const int terms = proxyPolynomialTerms(degree);
  const ElementSamples samples = sampleElement(element, 2 * degree + 3);
  const std::vector<Eigen::Vector3d>& xis = samples.xi;
  const std::vector<Eigen::Vector3d>& qs = samples.q;
  ProxyBaselinePolynomial g;
  g.degree = degree;
  g.centre = 0.5 * (samples.lo + samples.hi);
  g.halfWidth = samples.halfWidth(0.5);
  Eigen::MatrixXd a(static_cast<Eigen::Index>(qs.size()), terms);
  Eigen::MatrixXd b(static_cast<Eigen::Index>(qs.size()), 3);
  double basis[proxyPolynomialTerms(kProxyMaxBaselineDegree)];
  for (size_t r = 0; r < qs.size(); ++r) {
    proxyPolynomialBasis((qs[r] - g.centre).cwiseQuotient(g.halfWidth), degree, basis);
    for (int t = 0; t < terms; ++t) a(static_cast<Eigen::Index>(r), t) = basis[t];
    b.row(static_cast<Eigen::Index>(r)) = xis[r].transpose();
  }
  const Eigen::MatrixXd fit = a.colPivHouseholderQr().solve(b);
  for (int t = 0; t < terms; ++t)
    for (int d = 0; d < 3; ++d) g.coefficients[t * 3 + d] = fit(t, d);
  return g;
}

ProxyBaselinePolynomial fitProxyBaselineSpline(const Element& element, int n) {
  XIRAY_CHECK(n >= kProxyMinBaselineSpline && n <= kProxyMaxBaselineSpline);
  const ElementSamples samples = sampleElement(element, 17);
  const std::vector<Eigen::Vector3d>& xis = samples.xi;
  const std::vector<Eigen::Vector3d>& qs = samples.q;
  ProxyBaselinePolynomial g;
  g.splineSize = n;
  g.centre = 0.5 * (samples.lo + samples.hi);
  // The box reaches an eighth of the element's extent beyond it on every side, so that the
  // extended chords (ξ outside [0, 1]³) near the element still see a G that the smoothing
  // continues, not one clamped at the box.
  g.halfWidth = samples.halfWidth(0.625);
  const int unknowns = n * n * n;
  const auto index = [n](int i, int j, int k) { return (i * n + j) * n + k; };
  // A: one row per sample, its 64 control points' weights; the fit solves the normal
  // equations (AᵀA + εDᵀD) c = Aᵀξ.
  std::vector<Eigen::Triplet<double>> rows, entries;
  for (size_t r = 0; r < qs.size(); ++r) {
    const Eigen::Vector3d z = (qs[r] - g.centre).cwiseQuotient(g.halfWidth);
    int start[3];
    double w[3][4];
    for (int d = 0; d < 3; ++d)
      start[d] = pm::proxySplineInterval(z[d], n, w[d][0], w[d][1], w[d][2], w[d][3]);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int c = 0; c < 4; ++c)
          rows.emplace_back(static_cast<int>(r), index(start[0] + a, start[1] + b, start[2] + c),
                            w[0][a] * w[1][b] * w[2][c]);
  }
  Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(qs.size()), unknowns);
  a.setFromTriplets(rows.begin(), rows.end());
  Eigen::MatrixXd xiRows(static_cast<Eigen::Index>(qs.size()), 3);
  for (size_t r = 0; r < qs.size(); ++r) xiRows.row(static_cast<Eigen::Index>(r)) = xis[r];
  // Second differences along each axis, weighted lightly: they decide the control points
  // outside the element's image in q and keep the fit smooth, without biting inside.
  int penalty = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          int at[3] = {i, j, k};
          if (at[axis] < 1 || at[axis] > n - 2) continue;
          for (int step = -1; step <= 1; ++step) {
            int p[3] = {i, j, k};
            p[axis] += step;
            entries.emplace_back(penalty, index(p[0], p[1], p[2]), step == 0 ? -2.0 : 1.0);
          }
          ++penalty;
        }
  Eigen::SparseMatrix<double> smooth(penalty, unknowns);
  smooth.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SparseMatrix<double> normal =
      Eigen::SparseMatrix<double>(a.transpose() * a) +
      1e-6 * Eigen::SparseMatrix<double>(smooth.transpose() * smooth);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  XIRAY_CHECK(solver.info() == Eigen::Success);
  const Eigen::MatrixXd rhs = a.transpose() * xiRows;
  const Eigen::MatrixXd c = solver.solve(rhs);
  g.spline.resize(static_cast<size_t>(unknowns) * 3);
  for (int u = 0; u < unknowns; ++u)
    for (int d = 0; d < 3; ++d) g.spline[u * 3 + d] = c(u, d);
  return g;
}

double proxyBaselinePolynomialResidual(const Element& element,
                                       const ProxyBaselinePolynomial& polynomial) {
  const int n = 16;
  double worst = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d xi(double(i) / (n - 1), double(j) / (n - 1), double(k) / (n - 1));
        worst = std::max(worst, (polynomial.evaluate(element.components(xi)) - xi).norm());
      }
  return worst;
}

}  // namespace xiray
