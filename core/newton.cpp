#include "core/newton.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "shaders/shared/newton_options.h"

namespace xiray {

const char* toString(InverseStatus status) {
  switch (status) {
    case InverseStatus::Inside: return "inside";
    case InverseStatus::Outside: return "outside";
    case InverseStatus::NotConverged: return "not-converged";
    case InverseStatus::Singular: return "singular";
  }
  return "?";
}

bool solveJacobian(const Eigen::Matrix3d& j, const Eigen::Vector3d& rhs, Eigen::Vector3d& delta) {
  const double scale = j.cwiseAbs().maxCoeff();
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  const double det = j.determinant();
  if (std::abs(det) > gpu::kDoubleDetRelative * scale * scale * scale) {
    delta = j.inverse() * rhs;
    return true;
  }
  // Rank-deficient: truncated pseudo-inverse.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(j, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d s = svd.singularValues();
  Eigen::Vector3d utr = svd.matrixU().transpose() * rhs;
  for (int i = 0; i < 3; ++i)
    utr[i] = s[i] > gpu::kDoubleSingularRelative * s[0] ? utr[i] / s[i] : 0.0;
  delta = svd.matrixV() * utr;
  return true;
}

Eigen::Vector3d predictXi(const Element& element, const Eigen::Vector3d& xi,
                          const Eigen::Vector3d& deltaWorld) {
  Eigen::Vector3d x;
  Eigen::Matrix3d j;
  element.worldAndJacobian(xi, x, j);
  return predictXi(j, xi, deltaWorld);
}

Eigen::Vector3d predictXi(const Eigen::Matrix3d& jacobian, const Eigen::Vector3d& xi,
                          const Eigen::Vector3d& deltaWorld) {
  Eigen::Vector3d d;
  if (!solveJacobian(jacobian, deltaWorld, d)) return xi;
  return xi + d;
}

namespace {

Eigen::Vector3d bestOfGrid(const Element& element, const Eigen::Vector3d& target) {
  constexpr double g[3] = {1.0 / 6.0, 0.5, 5.0 / 6.0};
  Eigen::Vector3d best{0.5, 0.5, 0.5};
  double bestDistance = 1e300;
  for (double a : g)
    for (double b : g)
      for (double c : g) {
        const Eigen::Vector3d xi{a, b, c};
        const double d = (element.worldFromXi(xi) - target).squaredNorm();
        if (d < bestDistance) {
          bestDistance = d;
          best = xi;
        }
      }
  return best;
}

}  // namespace

double residualToleranceAt(const NewtonOptions& options, const Element& element,
                           const Eigen::Vector3d& target) {
  return std::max(options.residualTolerance * element.diameter(),
                  double(gpu::kResidualRoundingUlps) * std::numeric_limits<double>::epsilon() *
                      target.cwiseAbs().maxCoeff());
}

InverseResult inverseMap(const Element& element, const Eigen::Vector3d& target,
                         const NewtonOptions& options, const Eigen::Vector3d& guess) {
  const double lo = -options.xiSlack, hi = 1.0 + options.xiSlack;
  auto clampBox = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(std::clamp(v[0], lo, hi), std::clamp(v[1], lo, hi),
                           std::clamp(v[2], lo, hi));
  };
  auto onBoundary = [&](const Eigen::Vector3d& v) {
    for (int a = 0; a < 3; ++a)
      if (v[a] <= lo || v[a] >= hi) return true;
    return false;
  };

  InverseResult result;
  switch (options.initialGuess) {
    case InitialGuess::Given: result.xi = clampBox(guess); break;
    case InitialGuess::ElementCentre: result.xi = {0.5, 0.5, 0.5}; break;
    case InitialGuess::BestOfGrid: result.xi = bestOfGrid(element, target); break;
  }
  const double tolerance = residualToleranceAt(options, element, target);

  Eigen::Vector3d x;
  Eigen::Matrix3d j;
  element.worldAndJacobian(result.xi, x, j);
  Eigen::Vector3d f = x - target;
  double r = f.norm();
  bool converged = r <= tolerance;
  int polish = 0;

  for (int it = 0; it < options.maxIterations + options.polishIterations; ++it) {
    if (converged && polish >= options.polishIterations) break;
    if (!converged && it >= options.maxIterations) break;
    Eigen::Vector3d delta;
    if (!solveJacobian(j, -f, delta)) {
      result.status = InverseStatus::Singular;
      result.residual = r;
      result.jacobian = j;
      result.iterations = it;
      return result;
    }
    // Damped, projected step: halve while the residual grows.
    double lambda = 1.0;
    Eigen::Vector3d xiTry, xTry;
    Eigen::Matrix3d jTry;
    double rTry = 0.0;
    bool accepted = false;
    for (int h = 0; h < gpu::kNewtonHalvings; ++h, lambda *= 0.5) {
      xiTry = clampBox(result.xi + lambda * delta);
      element.worldAndJacobian(xiTry, xTry, jTry);
      rTry = (xTry - target).norm();
      if (rTry < r || (rTry <= r && !converged)) {
        accepted = true;
        break;
      }
    }
    result.iterations = it + 1;
    if (!accepted || (xiTry - result.xi).cwiseAbs().maxCoeff() < gpu::kNewtonStallStep) {
      if (converged) break;  // polishing found nothing better
      // Stalled short of the tolerance: on the box boundary this is the projection of a point
      // that lies outside; in the interior Newton gave up.
      const Eigen::Vector3d full = result.xi + delta;
      const bool stepLeavesBox = (full - clampBox(full)).cwiseAbs().maxCoeff() > 0.0;
      result.status = onBoundary(result.xi) || stepLeavesBox ? InverseStatus::Outside
                                                             : InverseStatus::NotConverged;
      result.residual = r;
      result.jacobian = j;
      return result;
    }
    result.xi = xiTry;
    x = xTry;
    j = jTry;
    f = x - target;
    r = rTry;
    if (converged)
      ++polish;
    else if (r <= tolerance)
      converged = true;
  }
  result.residual = r;
  result.jacobian = j;
  if (converged)
    result.status = InverseStatus::Inside;
  else
    result.status = onBoundary(result.xi) ? InverseStatus::Outside : InverseStatus::NotConverged;
  return result;
}

}  // namespace xiray
