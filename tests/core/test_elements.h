#pragma once
// Elements built for tests.
#include <random>

#include "core/basis_conversion.h"
#include "core/element.h"

namespace xiray::test {

/// A tricubic Hermite element of the unit cube (scaled by `size`) with random perturbations
/// of every nodal value and derivative of relative size `amount`.
inline Element distortedTricubic(std::mt19937& rng, double amount, double size = 1.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> dofs(64 * 3);
  for (int l3 = 0; l3 < 4; ++l3)
    for (int l2 = 0; l2 < 4; ++l2)
      for (int l1 = 0; l1 < 4; ++l1) {
        const int l[3] = {l1, l2, l3};
        for (int c = 0; c < 3; ++c) {
          // Identity map: value = node position, ∂x_c/∂ξ_c = 1, everything else 0.
          double v = 0.0;
          const int derivOrder = (l1 % 2) + (l2 % 2) + (l3 % 2);
          if (derivOrder == 0) v = l[c] / 2;
          if (derivOrder == 1 && l[c] % 2 == 1) v = 1.0;
          v += amount * u(rng);
          dofs[((l3 * 4 + l2) * 4 + l1) * 3 + c] = size * v;
        }
      }
  Element e({}, toBernstein({Basis1D::CubicHermite, Basis1D::CubicHermite, Basis1D::CubicHermite},
                            3, dofs));
  e.basis = "c.Hermite*c.Hermite*c.Hermite";
  return e;
}

}  // namespace xiray::test
