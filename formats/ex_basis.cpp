#include "formats/ex_basis.h"

#include "core/basis_conversion.h"
#include "core/check.h"

namespace xiray {

namespace {
constexpr std::string_view kLabels[8] = {"value", "d/ds1",     "d/ds2",     "d2/ds1ds2",
                                         "d/ds3", "d2/ds1ds3", "d2/ds2ds3", "d3/ds1ds2ds3"};
}  // namespace

bool parseExBasis(std::string_view text, std::vector<ExBasis1D>& bases) {
  bases.clear();
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i < text.size() && text[i] != '*') continue;
    std::string_view t = text.substr(start, i - start);
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
    start = i + 1;
    if (t == "constant")
      bases.push_back(ExBasis1D::Constant);
    else if (t == "l.Lagrange")
      bases.push_back(ExBasis1D::LinearLagrange);
    else if (t == "q.Lagrange")
      bases.push_back(ExBasis1D::QuadraticLagrange);
    else if (t == "c.Lagrange")
      bases.push_back(ExBasis1D::CubicLagrange);
    else if (t == "c.Hermite")
      bases.push_back(ExBasis1D::CubicHermite);
    else if (t == "LagrangeHermite")
      bases.push_back(ExBasis1D::LagrangeHermite);
    else if (t == "HermiteLagrange")
      bases.push_back(ExBasis1D::HermiteLagrange);
    else
      return false;
  }
  return !bases.empty() && bases.size() <= 3;
}

std::string_view exBasisName(ExBasis1D b) {
  switch (b) {
    case ExBasis1D::Constant:
      return "constant";
    case ExBasis1D::LinearLagrange:
      return "l.Lagrange";
    case ExBasis1D::QuadraticLagrange:
      return "q.Lagrange";
    case ExBasis1D::CubicLagrange:
      return "c.Lagrange";
    case ExBasis1D::CubicHermite:
      return "c.Hermite";
    case ExBasis1D::LagrangeHermite:
      return "LagrangeHermite";
    case ExBasis1D::HermiteLagrange:
      return "HermiteLagrange";
  }
  return "?";
}

int exBasisNodeCount(ExBasis1D b) {
  switch (b) {
    case ExBasis1D::Constant:
      return 1;
    case ExBasis1D::QuadraticLagrange:
      return 3;
    case ExBasis1D::CubicLagrange:
      return 4;
    default:
      return 2;
  }
}

const std::vector<int>& exBasisNodeDofs(ExBasis1D b, int m) {
  static const std::vector<int> d0{0}, d1{1}, d2{2}, d3{3}, d01{0, 1}, d23{2, 3}, d12{1, 2};
  XIRAY_CHECK(m >= 0 && m < exBasisNodeCount(b));
  switch (b) {
    case ExBasis1D::Constant:
      return d0;
    case ExBasis1D::LinearLagrange:
    case ExBasis1D::QuadraticLagrange:
    case ExBasis1D::CubicLagrange: {
      static const std::vector<int>* single[4] = {&d0, &d1, &d2, &d3};
      return *single[m];
    }
    case ExBasis1D::CubicHermite:
      return m == 0 ? d01 : d23;
    case ExBasis1D::LagrangeHermite:
      return m == 0 ? d0 : d12;
    case ExBasis1D::HermiteLagrange:
      return m == 0 ? d01 : d2;
  }
  return d0;
}

int exBasisDofCount(ExBasis1D b) {
  switch (b) {
    case ExBasis1D::Constant:
      return 1;
    case ExBasis1D::LinearLagrange:
      return 2;
    case ExBasis1D::QuadraticLagrange:
      return 3;
    case ExBasis1D::CubicLagrange:
      return 4;
    case ExBasis1D::CubicHermite:
      return 4;
    case ExBasis1D::LagrangeHermite:
      return 3;
    case ExBasis1D::HermiteLagrange:
      return 3;
  }
  return 0;
}

int exBasisDegree(ExBasis1D b) {
  switch (b) {
    case ExBasis1D::Constant:
      return 0;
    case ExBasis1D::LinearLagrange:
      return 1;
    case ExBasis1D::QuadraticLagrange:
      return 2;
    case ExBasis1D::CubicLagrange:
      return 3;
    case ExBasis1D::CubicHermite:
      return 3;
    case ExBasis1D::LagrangeHermite:
      return 2;
    case ExBasis1D::HermiteLagrange:
      return 2;
  }
  return 0;
}

Eigen::MatrixXd exBasisBernsteinMatrix(ExBasis1D b) {
  switch (b) {
    case ExBasis1D::Constant:
      return Eigen::MatrixXd::Ones(1, 1);
    case ExBasis1D::LinearLagrange:
      return bernsteinFromBasis(Basis1D::LinearLagrange);
    case ExBasis1D::QuadraticLagrange:
      return bernsteinFromBasis(Basis1D::QuadraticLagrange);
    case ExBasis1D::CubicLagrange:
      return bernsteinFromBasis(Basis1D::CubicLagrange);
    case ExBasis1D::CubicHermite:
      return bernsteinFromBasis(Basis1D::CubicHermite);
    case ExBasis1D::LagrangeHermite: {
      // dofs (p0, p1, d1): b0 = p0, b1 = p1 − d1/2, b2 = p1 (B' at 1 is 2(b2 − b1)).
      Eigen::MatrixXd m = Eigen::MatrixXd::Zero(3, 3);
      m(0, 0) = 1;
      m(1, 1) = 1;
      m(1, 2) = -0.5;
      m(2, 1) = 1;
      return m;
    }
    case ExBasis1D::HermiteLagrange: {
      // dofs (p0, d0, p1): b0 = p0, b1 = p0 + d0/2, b2 = p1.
      Eigen::MatrixXd m = Eigen::MatrixXd::Zero(3, 3);
      m(0, 0) = 1;
      m(1, 0) = 1;
      m(1, 1) = 0.5;
      m(2, 2) = 1;
      return m;
    }
  }
  return {};
}

Eigen::MatrixXd degreeElevation(int p, int q) {
  XIRAY_CHECK(p >= 0 && q >= p);
  Eigen::MatrixXd e = Eigen::MatrixXd::Identity(p + 1, p + 1);
  for (int r = p; r < q; ++r) {
    // Degree r → r+1: c'_i = (i/(r+1)) c_{i−1} + (1 − i/(r+1)) c_i.
    Eigen::MatrixXd step = Eigen::MatrixXd::Zero(r + 2, r + 1);
    for (int i = 0; i <= r + 1; ++i) {
      const double t = static_cast<double>(i) / (r + 1);
      if (i >= 1) step(i, i - 1) = t;
      if (i <= r) step(i, i) = 1.0 - t;
    }
    e = step * e;
  }
  return e;
}

int exBasisFunctionCount(const std::vector<ExBasis1D>& bases) {
  int n = 1;
  for (ExBasis1D b : bases) n *= exBasisDofCount(b);
  return n;
}

std::vector<int> exFunctionToDof(const std::vector<ExBasis1D>& bases) {
  XIRAY_CHECK(bases.size() == 3);
  const int n1 = exBasisDofCount(bases[0]), n2 = exBasisDofCount(bases[1]);
  std::vector<int> out;
  for (int m3 = 0; m3 < exBasisNodeCount(bases[2]); ++m3)
    for (int m2 = 0; m2 < exBasisNodeCount(bases[1]); ++m2)
      for (int m1 = 0; m1 < exBasisNodeCount(bases[0]); ++m1)
        for (int k3 : exBasisNodeDofs(bases[2], m3))
          for (int k2 : exBasisNodeDofs(bases[1], m2))
            for (int k1 : exBasisNodeDofs(bases[0], m1)) out.push_back((k3 * n2 + k2) * n1 + k1);
  return out;
}

int exValueLabelIndex(std::string_view name) {
  for (int i = 0; i < 8; ++i)
    if (kLabels[i] == name) return i;
  return -1;
}

std::string_view exValueLabelName(int index) {
  return index >= 0 && index < 8 ? kLabels[index] : std::string_view("?");
}

}  // namespace xiray
