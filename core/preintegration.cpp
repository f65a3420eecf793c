#include "core/preintegration.h"

#include <algorithm>
#include <cmath>

#include "shaders/shared/integral.h"

namespace xiray {

namespace {

constexpr int kCells = static_cast<int>(gpu::kPreintegrationCells);
constexpr int kPad = static_cast<int>(gpu::kPreintegrationPadCells);

// (τ, τ·r, τ·g, τ·b) at v.
Eigen::Vector4d density(const TransferFunction& tf, double v) {
  const Eigen::Vector4d rgba = tf.lookup(v);
  const double tau = -std::log(std::clamp(1.0 - rgba[3], gpu::kPreintegrationOpaqueGap, 1.0));
  return {tau, tau * rgba[0], tau * rgba[1], tau * rgba[2]};
}

// ∫ density over [a, b], on which the transfer function is linear: 4-point Gauss–Legendre.
Eigen::Vector4d integratePiece(const TransferFunction& tf, double a, double b) {
  static constexpr double x[4] = {-0.8611363115940526, -0.3399810435848563,
                                  0.3399810435848563, 0.8611363115940526};
  static constexpr double w[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                                  0.3478548451374538};
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (int i = 0; i < 4; ++i) sum += w[i] * density(tf, mid + half * x[i]);
  return half * sum;
}

}  // namespace

PreintegrationTable buildPreintegrationTable(const TransferFunction& tf) {
  PreintegrationTable t;
  const double lo = tf.domainLo(), hi = tf.domainHi();
  // A zero-width function (one point, or a step) still needs cells of a positive width.
  const double width = hi > lo ? hi - lo : 1e-6 * std::max(1.0, std::abs(lo));
  const double h = width / (kCells - 2 * kPad);
  t.lo = lo - kPad * h;
  t.cellsPerUnit = 1.0 / h;
  t.cellMean.resize(kCells);
  t.prefix.resize(kCells + 1);
  t.prefix[0] = Eigen::Vector4d::Zero();
  // The transfer function's points, where a piece ends (its steps included).
  std::vector<double> breaks;
  for (const TransferFunctionPoint& p : tf.points) breaks.push_back(p.x);
  for (int i = 0; i < kCells; ++i) {
    const double a = t.lo + i * h, b = t.lo + (i + 1) * h;
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    double from = a;
    for (auto it = std::upper_bound(breaks.begin(), breaks.end(), a);
         it != breaks.end() && *it < b; ++it) {
      sum += integratePiece(tf, from, *it);
      from = *it;
    }
    sum += integratePiece(tf, from, b);
    t.cellMean[i] = sum / h;
    t.prefix[i + 1] = t.prefix[i] + t.cellMean[i];
  }
  return t;
}

std::optional<PreintegrationTable> preintegrationFor(IntegrationMethod method,
                                                     const TransferFunction& tf) {
  if (method != IntegrationMethod::Preintegrated) return std::nullopt;
  return buildPreintegrationTable(tf);
}

Eigen::Vector4d PreintegrationTable::mean(double vFront, double vBack) const {
  if (std::isnan(vFront) || std::isnan(vBack)) return Eigen::Vector4d::Constant(std::nan(""));
  // Cell coordinates, clamped far beyond the table (where the end cells hold) so that they
  // convert to int.
  const double limit = 1e6;
  double u0 = std::clamp((vFront - lo) * cellsPerUnit, -limit, kCells + limit);
  double u1 = std::clamp((vBack - lo) * cellsPerUnit, -limit, kCells + limit);
  if (u0 > u1) std::swap(u0, u1);
  const int i0 = std::clamp(static_cast<int>(std::floor(u0)), 0, kCells - 1);
  const int i1 = std::clamp(static_cast<int>(std::floor(u1)), 0, kCells - 1);
  if (i0 == i1) return cellMean[i0];
  const double f0 = u0 - i0, f1 = u1 - i1;
  // The part of cell i0 above u0, the whole cells between, the part of cell i1 below u1.
  return ((1.0 - f0) * cellMean[i0] + (prefix[i1] - prefix[i0 + 1]) + f1 * cellMean[i1]) /
         ((1.0 - f0) + (i1 - i0 - 1) + f1);
}

bool chainStep(IntervalChain& chain, double s, bool placed, double v, double halfStep,
               double& front, double& back, double& length) {
  bool has;
  if (placed) {
    front = chain.open ? chain.value : v;
    back = v;
    length = chain.open ? s - chain.s : std::min(halfStep, s - chain.s);
    has = true;
    chain.value = v;
    chain.open = true;
  } else {
    front = chain.value;
    back = chain.value;
    length = std::min(halfStep, s - chain.s);
    has = chain.open;
    chain.open = false;
  }
  chain.s = s;
  return has;
}

bool chainEnd(const IntervalChain& chain, double sOut, bool exitKnown, double vOut,
              double halfStep, double& front, double& back, double& length) {
  front = chain.value;
  back = exitKnown ? vOut : chain.value;
  // An exit peeled before its entry (an unconfirmed end beside a confirmed one) adds nothing.
  length = std::max(0.0, exitKnown ? sOut - chain.s : std::min(halfStep, sOut - chain.s));
  return chain.open;
}

void compositeInterval(Eigen::Vector4d& accumulated, const PreintegrationTable& table,
                       double vFront, double vBack, double lengthRatio) {
  const Eigen::Vector4d m = table.mean(vFront, vBack);
  if (!(m[0] > 0.0)) return;  // transparent, or NaN
  const double alpha = 1.0 - std::exp(-lengthRatio * m[0]);
  const double weight = (1.0 - accumulated[3]) * alpha / m[0];
  accumulated[0] += weight * m[1];
  accumulated[1] += weight * m[2];
  accumulated[2] += weight * m[3];
  accumulated[3] += (1.0 - accumulated[3]) * alpha;
}

}  // namespace xiray
