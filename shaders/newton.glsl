// Newton inverse map ξ(x): line-parallel twin of xiray::solveJacobian, xiray::predictXi and
// xiray::inverseMap (core/newton.cpp; docs/design.md §4). Where J is near singular (the collapsed
// apex) both use the truncated pseudo-inverse; here it comes from a Jacobi eigen-decomposition
// of JᵀJ instead of Eigen's SVD, with a precision-dependent cut (shaders/shared/newton_options.h).
#ifndef XIRAY_NEWTON_GLSL
#define XIRAY_NEWTON_GLSL

#include "element.glsl"
#include "shared/newton_options.h"

#ifdef XIRAY_DOUBLE
const REAL kDetRelative = kDoubleDetRelative;
const REAL kSingularRelative = kDoubleSingularRelative;
#else
const REAL kDetRelative = kFloatDetRelative;
const REAL kSingularRelative = kFloatSingularRelative;
#endif

struct InverseResult {
  VEC3 xi;
  uint status;  // kStatus*
  int iterations;
  REAL residual;  // |X(ξ) − x|, world units
};

// Eigen-decomposition A = V diag(λ) Vᵀ of a symmetric 3×3 matrix by cyclic Jacobi rotations
// (Numerical Recipes §11.1); λ returned in `lambda`, eigenvectors in the columns of v.
void symmetricEigen3(MAT3 a, out VEC3 lambda, out MAT3 v) {
  v = MAT3(1);
  for (int sweep = 0; sweep < 8; ++sweep)
    for (int pair = 0; pair < 3; ++pair) {
      int p = pair == 2 ? 1 : 0;
      int q = pair == 0 ? 1 : 2;
      REAL apq = a[q][p];
      if (abs(apq) <= REAL(1e-30) * (abs(a[p][p]) + abs(a[q][q]))) continue;
      REAL theta = (a[q][q] - a[p][p]) / (REAL(2) * apq);
      REAL t = sign(theta) / (abs(theta) + sqrt(theta * theta + REAL(1)));
      if (theta == REAL(0)) t = REAL(1);
      REAL c = REAL(1) / sqrt(t * t + REAL(1));
      REAL s = t * c;
      MAT3 g = MAT3(1);  // rotation: g_pp = g_qq = c, g_pq = s, g_qp = −s (row, column)
      g[p][p] = c;
      g[q][q] = c;
      g[q][p] = s;
      g[p][q] = -s;
      a = transpose(g) * a * g;
      v = v * g;
    }
  lambda = VEC3(a[0][0], a[1][1], a[2][2]);
}

// Twin of xiray::solveJacobian: J·δ = rhs, closed form where J is well conditioned, truncated
// pseudo-inverse (minimum-norm least squares) otherwise. False where J is zero or not finite.
bool solveJacobian(MAT3 j, VEC3 rhs, out VEC3 delta) {
  delta = VEC3(0);
  REAL scale = REAL(0);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) scale = max(scale, abs(j[c][r]));
  if (!(scale > REAL(0)) || isinf(scale) || isnan(scale)) return false;
  REAL det = determinant(j);
  if (abs(det) > kDetRelative * scale * scale * scale) {
    delta = inverse(j) * rhs;
    return true;
  }
  VEC3 lambda;
  MAT3 v;
  symmetricEigen3(transpose(j) * j, lambda, v);
  REAL top = max(lambda.x, max(lambda.y, lambda.z));
  VEC3 jtr = transpose(j) * rhs;
  for (int i = 0; i < 3; ++i) {
    REAL sigma = sqrt(max(lambda[i], REAL(0)));
    if (sigma > kSingularRelative * sqrt(top)) delta += (dot(v[i], jtr) / lambda[i]) * v[i];
  }
  return true;
}

// Twin of xiray::predictXi: ξ + J(ξ)⁺·Δx.
VEC3 predictXi(uint e, VEC3 xi, VEC3 deltaWorld) {
  VEC3 x, d;
  MAT3 j;
  worldAndJacobian(e, xi, x, j);
  if (!solveJacobian(j, deltaWorld, d)) return xi;
  return xi + d;
}

VEC3 bestOfGrid(uint e, VEC3 target) {
  const REAL g[3] = REAL[3](REAL(1) / REAL(6), REAL(0.5), REAL(5) / REAL(6));
  VEC3 best = VEC3(0.5);
  REAL bestDistance = REAL(1e30);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        VEC3 xi = VEC3(g[a], g[b], g[c]);
        VEC3 d = worldFromXi(e, xi) - target;
        if (dot(d, d) < bestDistance) {
          bestDistance = dot(d, d);
          best = xi;
        }
      }
  return best;
}

bool onBoundary(VEC3 v, REAL lo, REAL hi) {
  return any(lessThanEqual(v, VEC3(lo))) || any(greaterThanEqual(v, VEC3(hi)));
}

const int kStepMoved = 0;
const int kStepSingular = 1;  // J is zero or not finite
const int kStepStalled = 2;   // no halving lowers the residual, or the step is below rounding

// One damped, projected Newton step from ξ towards X(ξ) = target: the body of inverseMap's loop
// (clamp to [lo, hi]³, halve while |F| grows). x, j and r hold X(ξ), J(ξ) and |X(ξ) − target|
// and are updated with ξ; delta is the full undamped step.
int newtonStep(uint e, VEC3 target, REAL lo, REAL hi, bool converged, inout VEC3 xi,
               inout VEC3 x, inout MAT3 j, inout REAL r, out VEC3 delta) {
  if (!solveJacobian(j, target - x, delta)) return kStepSingular;
  REAL lambda = REAL(1);
  for (int h = 0; h < kNewtonHalvings; ++h, lambda *= REAL(0.5)) {
    VEC3 xiTry = clamp(xi + lambda * delta, VEC3(lo), VEC3(hi));
    VEC3 xTry;
    MAT3 jTry;
    worldAndJacobian(e, xiTry, xTry, jTry);
    REAL rTry = length(xTry - target);
    if (rTry < r || (rTry <= r && !converged)) {
      if (all(lessThan(abs(xiTry - xi), VEC3(kNewtonStallStep)))) return kStepStalled;
      xi = xiTry;
      x = xTry;
      j = jTry;
      r = rTry;
      return kStepMoved;
    }
  }
  return kStepStalled;
}

// Twin of xiray::inverseMap with the options of shaders/shared/newton_options.h.
InverseResult inverseMap(uint e, VEC3 target, GpuNewtonOptions options, VEC3 guess) {
  REAL lo = -REAL(options.xiSlack), hi = REAL(1) + REAL(options.xiSlack);
  InverseResult result;
  result.status = kStatusNotConverged;
  result.iterations = 0;
  if (options.initialGuess == kGuessGiven)
    result.xi = clamp(guess, VEC3(lo), VEC3(hi));
  else if (options.initialGuess == kGuessElementCentre)
    result.xi = VEC3(0.5);
  else
    result.xi = bestOfGrid(e, target);
  // Relative to the element, but not below what REAL resolves at the target (newtonTolerance).
  REAL tolerance = max(REAL(options.residualTolerance) * elementScalars[e].y,
                       REAL(kResidualRoundingUlps) * kRealEpsilon *
                           max(max(abs(target.x), abs(target.y)), abs(target.z)));

  VEC3 x;
  MAT3 j;
  worldAndJacobian(e, result.xi, x, j);
  REAL r = length(x - target);
  bool converged = r <= tolerance;
  int polish = 0;
  int maxIterations = int(options.maxIterations), polishIterations = int(options.polishIterations);

  for (int it = 0; it < maxIterations + polishIterations; ++it) {
    if (converged && polish >= polishIterations) break;
    if (!converged && it >= maxIterations) break;
    VEC3 delta;
    VEC3 xiBefore = result.xi;
    int step = newtonStep(e, target, lo, hi, converged, result.xi, x, j, r, delta);
    if (step == kStepSingular) {
      result.status = kStatusSingular;
      result.residual = r;
      result.iterations = it;
      return result;
    }
    result.iterations = it + 1;
    if (step == kStepStalled) {
      if (converged) break;  // polishing found nothing better
      // Stalled short of the tolerance: on the box boundary this is the projection of a point
      // that lies outside; in the interior Newton gave up.
      VEC3 full = xiBefore + delta;
      bool stepLeavesBox = any(notEqual(full, clamp(full, VEC3(lo), VEC3(hi))));
      result.status = onBoundary(xiBefore, lo, hi) || stepLeavesBox ? kStatusOutside
                                                                     : kStatusNotConverged;
      result.residual = r;
      return result;
    }
    if (converged)
      ++polish;
    else if (r <= tolerance)
      converged = true;
  }
  result.residual = r;
  if (converged)
    result.status = kStatusInside;
  else
    result.status = onBoundary(result.xi, lo, hi) ? kStatusOutside : kStatusNotConverged;
  return result;
}

#endif
