#pragma once
/// EX basis functions and value labels shared by the EX reader and writer
/// (docs/ex-format.md §5, §8): 1-D bases, their per-node dofs, exact Bernstein
/// matrices, the tensor-product function order (node-major, xi1 fastest, derivatives xi1
/// fastest within a node) and the canonical value labels.

#include <Eigen/Core>
#include <string_view>
#include <vector>

namespace xiray {

enum class ExBasis1D {
  Constant,           ///< "constant": 1 node, 1 function
  LinearLagrange,     ///< "l.Lagrange": nodes 0, 1
  QuadraticLagrange,  ///< "q.Lagrange": nodes 0, 1/2, 1
  CubicLagrange,      ///< "c.Lagrange": nodes 0, 1/3, 2/3, 1
  CubicHermite,       ///< "c.Hermite": (value, d/dxi) at 0 and at 1
  LagrangeHermite,    ///< "LagrangeHermite": value at 0; value, d/dxi at 1 (quadratic)
  HermiteLagrange,    ///< "HermiteLagrange": value, d/dxi at 0; value at 1 (quadratic)
};

/// Parses "c.Hermite*c.Hermite*l.Lagrange" into per-direction bases; false for bases this
/// code does not evaluate (simplex, serendipity, polygon, ...).
bool parseExBasis(std::string_view text, std::vector<ExBasis1D>& bases);
/// "l.Lagrange", "c.Hermite", ...
std::string_view exBasisName(ExBasis1D b);
/// Number of basis nodes along the direction.
int exBasisNodeCount(ExBasis1D b);
/// 1-D dof indices (columns of exBasisBernsteinMatrix) at basis node m, in EX order.
const std::vector<int>& exBasisNodeDofs(ExBasis1D b, int m);
/// Total 1-D dofs.
int exBasisDofCount(ExBasis1D b);
/// Degree of the polynomial space (0..3).
int exBasisDegree(ExBasis1D b);
/// (degree+1) × dofs matrix: Bernstein coefficients = M · dofs (exact).
Eigen::MatrixXd exBasisBernsteinMatrix(ExBasis1D b);
/// (q+1) × (p+1) degree elevation of Bernstein coefficients from degree p to q >= p.
Eigen::MatrixXd degreeElevation(int p, int q);
/// Number of functions of a tensor-product basis.
int exBasisFunctionCount(const std::vector<ExBasis1D>& bases);
/// For each EX function (in EX order) of a 3-D tensor-product basis, its index in the
/// core/basis_conversion.h dof layout ((l3*n2 + l2)*n1 + l1).
std::vector<int> exFunctionToDof(const std::vector<ExBasis1D>& bases);

/// Canonical value labels: 0 value, 1 d/ds1, 2 d/ds2, 3 d2/ds1ds2, 4 d/ds3, 5 d2/ds1ds3,
/// 6 d2/ds2ds3, 7 d3/ds1ds2ds3 (bit a set = derivative in direction a). -1 if unknown.
int exValueLabelIndex(std::string_view name);
std::string_view exValueLabelName(int index);

}  // namespace xiray
