#include "core/model.h"

#include <cmath>
#include <numbers>

#include "core/check.h"

namespace xiray {

Box3 Model::bounds() const {
  Box3 b;
  for (const Element& e : elements) b.extend(e.bounds());
  return b;
}

const Field* Model::findField(const std::string& fieldName) const {
  for (const Field& f : fields)
    if (f.name == fieldName) return &f;
  return nullptr;
}

Field* Model::findField(const std::string& fieldName) {
  for (Field& f : fields)
    if (f.name == fieldName) return &f;
  return nullptr;
}

void gaussLegendre01(int n, double* points, double* weights) {
  XIRAY_CHECK(n >= 1 && n <= 8);
  // Newton on the Legendre polynomial P_n, then map [-1, 1] → [0, 1].
  for (int i = 0; i < n; ++i) {
    double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    points[i] = 0.5 * (1.0 - x);
    weights[i] = 1.0 / ((1.0 - x * x) * dp * dp);  // (2/((1-x²)P'²)) / 2
  }
}

double elementVolume(const Element& element, int n) {
  double p[8], w[8];
  gaussLegendre01(n, p, w);
  double v = 0.0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        v += w[i] * w[j] * w[k] * std::abs(element.jacobianDeterminant({p[i], p[j], p[k]}));
  return v;
}

double minJacobianDeterminant(const Element& element, int n) {
  double p[8], w[8];
  gaussLegendre01(n, p, w);
  double m = 1e300;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m = std::min(m, element.jacobianDeterminant({p[i], p[j], p[k]}));
  return m;
}

double modelVolume(const Model& model, int n) {
  double v = 0.0;
  for (const Element& e : model.elements) v += elementVolume(e, n);
  return v;
}

}  // namespace xiray
