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

void BernsteinVolume::evaluateWithGradient(const Eigen::Vector3d& xi, double* value,
                                           double* gradient) const {
  double b0[kMaxDegree + 1], b1[kMaxDegree + 1], b2[kMaxDegree + 1];
  double d0[kMaxDegree + 1], d1[kMaxDegree + 1], d2[kMaxDegree + 1];
  bernsteinWithDerivative(degrees_[0], xi[0], b0, d0);
  bernsteinWithDerivative(degrees_[1], xi[1], b1, d1);
  bernsteinWithDerivative(degrees_[2], xi[2], b2, d2);
  for (int c = 0; c < components_; ++c) {
    value[c] = 0.0;
    gradient[3 * c] = gradient[3 * c + 1] = gradient[3 * c + 2] = 0.0;
  }
  const double* p = coeffs_.data();
  for (int k = 0; k <= degrees_[2]; ++k)
    for (int j = 0; j <= degrees_[1]; ++j)
      for (int i = 0; i <= degrees_[0]; ++i, p += components_) {
        const double w = b0[i] * b1[j] * b2[k];
        const double w0 = d0[i] * b1[j] * b2[k];
        const double w1 = b0[i] * d1[j] * b2[k];
        const double w2 = b0[i] * b1[j] * d2[k];
        for (int c = 0; c < components_; ++c) {
          value[c] += w * p[c];
          gradient[3 * c] += w0 * p[c];
          gradient[3 * c + 1] += w1 * p[c];
          gradient[3 * c + 2] += w2 * p[c];
        }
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
