#include "core/bernstein.h"

#include <algorithm>

#include "core/check.h"

namespace xiray {

namespace {
constexpr double kBinomial[kMaxDegree + 1][kMaxDegree + 1] = {
    {1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
static_assert(kMaxDegree == 3, "extend kBinomial when raising kMaxDegree");
}  // namespace

void bernstein(int p, double t, double* b) {
  XIRAY_CHECK(p >= 0 && p <= kMaxDegree);
  const double s = 1.0 - t;
  double tp[kMaxDegree + 1], sp[kMaxDegree + 1];
  tp[0] = sp[0] = 1.0;
  for (int i = 1; i <= p; ++i) {
    tp[i] = tp[i - 1] * t;
    sp[i] = sp[i - 1] * s;
  }
  for (int i = 0; i <= p; ++i) b[i] = kBinomial[p][i] * tp[i] * sp[p - i];
}

void bernsteinWithDerivative(int p, double t, double* b, double* db) {
  if (p == 3) {
    // The general path below unrolled for cubics (the common case, and the inner loop of
    // every Newton step), with the same operations in the same order: the same bits.
    const double s = 1.0 - t, t2 = t * t, s2 = s * s;
    b[0] = s2 * s;
    b[1] = 3.0 * t * s2;
    b[2] = 3.0 * t2 * s;
    b[3] = t2 * t;
    const double l0 = s2, l1 = 2.0 * t * s, l2 = t2;
    db[0] = 3.0 * (0.0 - l0);
    db[1] = 3.0 * (l0 - l1);
    db[2] = 3.0 * (l1 - l2);
    db[3] = 3.0 * (l2 - 0.0);
    return;
  }
  bernstein(p, t, b);
  if (p == 0) {
    db[0] = 0.0;
    return;
  }
  // d/dt B_i^p = p (B_{i-1}^{p-1} - B_i^{p-1}).
  double lower[kMaxDegree + 1];
  bernstein(p - 1, t, lower);
  for (int i = 0; i <= p; ++i) {
    const double left = i > 0 ? lower[i - 1] : 0.0;
    const double right = i < p ? lower[i] : 0.0;
    db[i] = p * (left - right);
  }
}

BernsteinVolume::BernsteinVolume(Degrees degrees, int components)
    : degrees_(degrees), components_(components) {
  for (int d : degrees) XIRAY_CHECK(d >= 0 && d <= kMaxDegree);
  XIRAY_CHECK(components > 0 && components <= kMaxComponents);
  coeffs_.assign(static_cast<size_t>(controlPointCount()) * components, 0.0);
}

BernsteinVolume::BernsteinVolume(Degrees degrees, int components, std::vector<double> coeffs)
    : BernsteinVolume(degrees, components) {
  XIRAY_CHECK(coeffs.size() == coeffs_.size());
  coeffs_ = std::move(coeffs);
}

int BernsteinVolume::controlPointCount() const {
  return (degrees_[0] + 1) * (degrees_[1] + 1) * (degrees_[2] + 1);
}

void BernsteinVolume::evaluate(const Eigen::Vector3d& xi, double* value) const {
  double b0[kMaxDegree + 1], b1[kMaxDegree + 1], b2[kMaxDegree + 1];
  bernstein(degrees_[0], xi[0], b0);
  bernstein(degrees_[1], xi[1], b1);
  bernstein(degrees_[2], xi[2], b2);
  for (int c = 0; c < components_; ++c) value[c] = 0.0;
  const double* p = coeffs_.data();
  for (int k = 0; k <= degrees_[2]; ++k)
    for (int j = 0; j <= degrees_[1]; ++j) {
      const double wjk = b1[j] * b2[k];
      for (int i = 0; i <= degrees_[0]; ++i, p += components_) {
        const double w = b0[i] * wjk;
        for (int c = 0; c < components_; ++c) value[c] += w * p[c];
      }
    }
}

namespace {

/// Sum factorisation of the tensor product: contract ξ1 per row, then ξ2 per layer, then ξ3
/// (a third of the multiplications of the triple sum for a tricubic, and fixed-size loops
/// for the common component counts: the tracing of docs/design.md §7 spends most of its time
/// here).
template <int C>
void evaluateWithGradientFactored(const Degrees& degrees, const double* p, int components,
                                  const Eigen::Vector3d& xi, double* value, double* gradient) {
  const int n = C > 0 ? C : components;
  double b0[kMaxDegree + 1], b1[kMaxDegree + 1], b2[kMaxDegree + 1];
  double d0[kMaxDegree + 1], d1[kMaxDegree + 1], d2[kMaxDegree + 1];
  bernsteinWithDerivative(degrees[0], xi[0], b0, d0);
  bernsteinWithDerivative(degrees[1], xi[1], b1, d1);
  bernsteinWithDerivative(degrees[2], xi[2], b2, d2);
  double v[kMaxComponents] = {}, g0[kMaxComponents] = {}, g1[kMaxComponents] = {},
         g2[kMaxComponents] = {};
  for (int k = 0; k <= degrees[2]; ++k) {
    double sv[kMaxComponents] = {}, s0[kMaxComponents] = {}, s1[kMaxComponents] = {};
    for (int j = 0; j <= degrees[1]; ++j) {
      double rv[kMaxComponents] = {}, r0[kMaxComponents] = {};
      for (int i = 0; i <= degrees[0]; ++i, p += n)
        for (int c = 0; c < n; ++c) {
          rv[c] += b0[i] * p[c];
          r0[c] += d0[i] * p[c];
        }
      for (int c = 0; c < n; ++c) {
        sv[c] += b1[j] * rv[c];
        s0[c] += b1[j] * r0[c];
        s1[c] += d1[j] * rv[c];
      }
    }
    for (int c = 0; c < n; ++c) {
      v[c] += b2[k] * sv[c];
      g0[c] += b2[k] * s0[c];
      g1[c] += b2[k] * s1[c];
      g2[c] += d2[k] * sv[c];
    }
  }
  for (int c = 0; c < n; ++c) {
    value[c] = v[c];
    gradient[3 * c] = g0[c];
    gradient[3 * c + 1] = g1[c];
    gradient[3 * c + 2] = g2[c];
  }
}

}  // namespace

void BernsteinVolume::evaluateWithGradient(const Eigen::Vector3d& xi, double* value,
                                           double* gradient) const {
  switch (components_) {
    case 1:
      evaluateWithGradientFactored<1>(degrees_, coeffs_.data(), 1, xi, value, gradient);
      break;
    case 3:
      evaluateWithGradientFactored<3>(degrees_, coeffs_.data(), 3, xi, value, gradient);
      break;
    default:
      evaluateWithGradientFactored<0>(degrees_, coeffs_.data(), components_, xi, value,
                                      gradient);
  }
}

void BernsteinVolume::controlBounds(double* lo, double* hi) const {
  for (int c = 0; c < components_; ++c) {
    lo[c] = hi[c] = coeffs_[c];
  }
  for (size_t n = 0; n < coeffs_.size(); n += components_)
    for (int c = 0; c < components_; ++c) {
      lo[c] = std::min(lo[c], coeffs_[n + c]);
      hi[c] = std::max(hi[c], coeffs_[n + c]);
    }
}

}  // namespace xiray
