#include "core/basis_conversion.h"

#include <Eigen/LU>

#include "core/check.h"

namespace xiray {

int basisDofCount(Basis1D basis) {
  switch (basis) {
    case Basis1D::LinearLagrange: return 2;
    case Basis1D::QuadraticLagrange: return 3;
    case Basis1D::CubicLagrange: return 4;
    case Basis1D::CubicHermite: return 4;
  }
  return 0;
}

int basisDegree(Basis1D basis) {
  switch (basis) {
    case Basis1D::LinearLagrange: return 1;
    case Basis1D::QuadraticLagrange: return 2;
    case Basis1D::CubicLagrange: return 3;
    case Basis1D::CubicHermite: return 3;
  }
  return 0;
}

std::string basisName(Basis1D basis) {
  switch (basis) {
    case Basis1D::LinearLagrange: return "l.Lagrange";
    case Basis1D::QuadraticLagrange: return "q.Lagrange";
    case Basis1D::CubicLagrange: return "c.Lagrange";
    case Basis1D::CubicHermite: return "c.Hermite";
  }
  return "?";
}

std::string basisName(const std::array<Basis1D, 3>& bases) {
  return basisName(bases[0]) + "*" + basisName(bases[1]) + "*" + basisName(bases[2]);
}

Eigen::MatrixXd bernsteinFromEquispacedLagrange(int n) {
  XIRAY_CHECK(n >= 1 && n <= kMaxDegree);
  // Collocation: f(t_m) = Σ_i B_i^n(t_m) b_i, so b = A⁻¹ f.
  Eigen::MatrixXd a(n + 1, n + 1);
  double b[kMaxDegree + 1];
  for (int m = 0; m <= n; ++m) {
    bernstein(n, static_cast<double>(m) / n, b);
    for (int i = 0; i <= n; ++i) a(m, i) = b[i];
  }
  return a.fullPivLu().inverse();
}

Eigen::MatrixXd bernsteinFromBasis(Basis1D basis) {
  switch (basis) {
    case Basis1D::LinearLagrange:
      return Eigen::MatrixXd::Identity(2, 2);
    case Basis1D::QuadraticLagrange:
      return bernsteinFromEquispacedLagrange(2);
    case Basis1D::CubicLagrange:
      return bernsteinFromEquispacedLagrange(3);
    case Basis1D::CubicHermite: {
      // b0 = p0, b1 = p0 + d0/3, b2 = p1 − d1/3, b3 = p1 (docs/design.md §3).
      Eigen::MatrixXd m = Eigen::MatrixXd::Zero(4, 4);
      m(0, 0) = 1;
      m(1, 0) = 1;
      m(1, 1) = 1.0 / 3.0;
      m(2, 2) = 1;
      m(2, 3) = -1.0 / 3.0;
      m(3, 2) = 1;
      return m;
    }
  }
  return {};
}

BernsteinVolume toBernstein(const std::array<Eigen::MatrixXd, 3>& m, int components,
                            std::span<const double> dofs) {
  const int n1 = m[0].cols(), n2 = m[1].cols(), n3 = m[2].cols();
  const int r1 = m[0].rows(), r2 = m[1].rows(), r3 = m[2].rows();
  XIRAY_CHECK(static_cast<int>(dofs.size()) == n1 * n2 * n3 * components);
  BernsteinVolume out({r1 - 1, r2 - 1, r3 - 1}, components);
  // Apply direction by direction: t1[l3][l2][i], t2[l3][j][i], out[k][j][i].
  std::vector<double> t1(static_cast<size_t>(n3) * n2 * r1 * components, 0.0);
  for (int l3 = 0; l3 < n3; ++l3)
    for (int l2 = 0; l2 < n2; ++l2)
      for (int i = 0; i < r1; ++i)
        for (int l1 = 0; l1 < n1; ++l1) {
          const double w = m[0](i, l1);
          if (w == 0.0) continue;
          for (int c = 0; c < components; ++c)
            t1[((l3 * n2 + l2) * r1 + i) * components + c] +=
                w * dofs[((l3 * n2 + l2) * n1 + l1) * components + c];
        }
  std::vector<double> t2(static_cast<size_t>(n3) * r2 * r1 * components, 0.0);
  for (int l3 = 0; l3 < n3; ++l3)
    for (int j = 0; j < r2; ++j)
      for (int l2 = 0; l2 < n2; ++l2) {
        const double w = m[1](j, l2);
        if (w == 0.0) continue;
        for (int i = 0; i < r1; ++i)
          for (int c = 0; c < components; ++c)
            t2[((l3 * r2 + j) * r1 + i) * components + c] +=
                w * t1[((l3 * n2 + l2) * r1 + i) * components + c];
      }
  for (int k = 0; k < r3; ++k)
    for (int l3 = 0; l3 < n3; ++l3) {
      const double w = m[2](k, l3);
      if (w == 0.0) continue;
      for (int j = 0; j < r2; ++j)
        for (int i = 0; i < r1; ++i)
          for (int c = 0; c < components; ++c)
            out.at(i, j, k, c) += w * t2[((l3 * r2 + j) * r1 + i) * components + c];
    }
  return out;
}

BernsteinVolume toBernstein(const std::array<Basis1D, 3>& bases, int components,
                            std::span<const double> dofs) {
  return toBernstein({bernsteinFromBasis(bases[0]), bernsteinFromBasis(bases[1]),
                      bernsteinFromBasis(bases[2])},
                     components, dofs);
}

}  // namespace xiray
