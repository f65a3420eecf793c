#pragma once
// Synthetic models for the geometry tests (BVH, faces, segments): blocks of trilinear cubes and
// a cylindrical shell. Conforming: neighbouring elements share their nodes exactly.
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "core/basis_conversion.h"
#include "core/model.h"

namespace xiray::test {

/// n1×n2×n3 trilinear elements; element (i, j, k) has index (k·n2 + j)·n1 + i and its node at
/// lattice point (a, b, c) (integers) is `node(a, b, c)` in the components of `coordinates`.
inline Model latticeModel(int n1, int n2, int n3,
                          const std::function<Eigen::Vector3d(double, double, double)>& node,
                          CoordinateSystem coordinates = {}) {
  Model model;
  model.name = "lattice";
  for (int k = 0; k < n3; ++k)
    for (int j = 0; j < n2; ++j)
      for (int i = 0; i < n1; ++i) {
        std::vector<double> dofs(8 * 3);
        for (int l3 = 0; l3 < 2; ++l3)
          for (int l2 = 0; l2 < 2; ++l2)
            for (int l1 = 0; l1 < 2; ++l1) {
              const Eigen::Vector3d p = node(i + l1, j + l2, k + l3);
              for (int c = 0; c < 3; ++c) dofs[((l3 * 2 + l2) * 2 + l1) * 3 + c] = p[c];
            }
        Element e(coordinates,
                  toBernstein({Basis1D::LinearLagrange, Basis1D::LinearLagrange,
                               Basis1D::LinearLagrange},
                              3, dofs));
        e.basis = "l.Lagrange*l.Lagrange*l.Lagrange";
        model.elements.push_back(std::move(e));
      }
  return model;
}

/// A block of n1×n2×n3 unit cubes, [0, n1]×[0, n2]×[0, n3].
inline Model cubeBlock(int n1, int n2, int n3) {
  return latticeModel(n1, n2, n3, [](double a, double b, double c) {
    return Eigen::Vector3d(a, b, c);
  });
}

/// A cylindrical shell r ∈ [1, 2] (ξ1), θ around in `around` elements (ξ2), z ∈ [0, height]
/// in `along` elements (ξ3): trilinear in (r, θ, z), so curved (non-convex) in world space.
inline Model cylindricalShell(int around, int along, double height = 2.0) {
  const double dTheta = 2.0 * std::numbers::pi / around;
  return latticeModel(
      1, around, along,
      [&](double a, double b, double c) {
        return Eigen::Vector3d(1.0 + a, b * dTheta, c * height / along);
      },
      CoordinateSystem{CoordinateSystemType::CylindricalPolar, 1.0});
}

}  // namespace xiray::test
