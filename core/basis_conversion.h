#pragma once
/// Exact conversions from the bases users' files use to the canonical Bernstein form
/// (docs/design.md §3). Each 1-D basis has a (p+1)×(dofs) matrix M with b = M·dofs; tensor
/// products apply the per-direction matrices, which is how cross derivatives of a tricubic
/// Hermite element are consumed.

#include <array>
#include <span>
#include <string>

#include <Eigen/Core>

#include "core/bernstein.h"

namespace xiray {

/// 1-D source bases.
enum class Basis1D {
  LinearLagrange,     ///< nodes at 0, 1
  QuadraticLagrange,  ///< nodes at 0, 1/2, 1
  CubicLagrange,      ///< nodes at 0, 1/3, 2/3, 1
  CubicHermite,       ///< dofs (p0, d0, p1, d1), d = ∂/∂ξ
};

/// Number of dofs of a 1-D basis (2, 3, 4, 4).
int basisDofCount(Basis1D basis);
/// Degree of the Bernstein form of a 1-D basis (1, 2, 3, 3).
int basisDegree(Basis1D basis);
/// CMISS name: "l.Lagrange", "q.Lagrange", "c.Lagrange", "c.Hermite".
std::string basisName(Basis1D basis);
/// "c.Hermite*c.Hermite*l.Lagrange".
std::string basisName(const std::array<Basis1D, 3>& bases);

/// b = M·dofs for one direction.
Eigen::MatrixXd bernsteinFromBasis(Basis1D basis);
/// Bernstein coefficients of the degree-n polynomial through equispaced nodes i/n
/// (VTK Lagrange order n, n >= 1): the inverse of the Bernstein collocation matrix.
Eigen::MatrixXd bernsteinFromEquispacedLagrange(int n);

/// Converts a tensor-product element to Bernstein form.
/// `dofs` layout: dofs[((l3*n2 + l2)*n1 + l1)*components + c] with l_a the local dof index
/// along direction a (for Hermite: 0 = node 0 value, 1 = node 0 derivative, 2 = node 1 value,
/// 3 = node 1 derivative; a 3-D dof (l1,l2,l3) is the mixed derivative whose order in
/// direction a is l_a % 2 at the node (l1/2, l2/2, l3/2)).
BernsteinVolume toBernstein(const std::array<Basis1D, 3>& bases, int components,
                            std::span<const double> dofs);

/// The same with an arbitrary per-direction matrix (rows = Bernstein degree + 1).
BernsteinVolume toBernstein(const std::array<Eigen::MatrixXd, 3>& matrices, int components,
                            std::span<const double> dofs);

}  // namespace xiray
