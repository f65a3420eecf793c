// Element volumes by Gauss quadrature (core/model.h elementVolume) against analytic values and
// an independent fine-grid estimate of the built-in heart.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "core/basis_conversion.h"
#include "core/builtin.h"
#include "core/model.h"

using namespace xiray;

namespace {

// Trilinear element with the 8 corner component values q(l1, l2, l3).
Element trilinear(CoordinateSystem coords, const Eigen::Vector3d lo, const Eigen::Vector3d hi) {
  std::vector<double> dofs(8 * 3);
  for (int l3 = 0; l3 < 2; ++l3)
    for (int l2 = 0; l2 < 2; ++l2)
      for (int l1 = 0; l1 < 2; ++l1) {
        const int l[3] = {l1, l2, l3};
        for (int c = 0; c < 3; ++c) dofs[((l3 * 2 + l2) * 2 + l1) * 3 + c] = l[c] ? hi[c] : lo[c];
      }
  const std::array<Basis1D, 3> bases{Basis1D::LinearLagrange, Basis1D::LinearLagrange,
                                     Basis1D::LinearLagrange};
  Element e(coords, toBernstein(bases, 3, dofs));
  e.basis = basisName(bases);
  return e;
}

// Midpoint (Riemann) sum of |det J| over an M³ grid of cells per element.
double midpointVolume(const Model& m, int cells) {
  double v = 0.0;
  for (const Element& e : m.elements)
    for (int k = 0; k < cells; ++k)
      for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i)
          v += std::abs(
              e.jacobianDeterminant({(i + 0.5) / cells, (j + 0.5) / cells, (k + 0.5) / cells}));
  return v / (static_cast<double>(cells) * cells * cells);
}

}  // namespace

TEST_CASE("volume: unit cube trilinear element is 1", "[core]") {
  const Element cube = trilinear({}, {0, 0, 0}, {1, 1, 1});
  for (int n : {1, 2, 4}) {
    const double v = elementVolume(cube, n);
    CAPTURE(n, v);
    CHECK(std::abs(v - 1.0) <= 1e-14);
  }
  // A box 2 × 3 × 0.5 has volume 3 (Gauss exact for the constant det J).
  const double box = elementVolume(trilinear({}, {1, -1, 0}, {3, 2, 0.5}), 2);
  CHECK(std::abs(box - 3.0) <= 1e-13);
}

TEST_CASE("volume: cylindrical polar shell element is 3π/4", "[core]") {
  // r 1..2, θ 0..π/2, z 0..1; linear interpolation of (r, θ, z) is exact for this shell.
  const CoordinateSystem cyl{CoordinateSystemType::CylindricalPolar, 1.0};
  const Element shell = trilinear(cyl, {1.0, 0.0, 0.0}, {2.0, std::numbers::pi / 2, 1.0});
  const double analytic = std::numbers::pi / 4 * (4.0 - 1.0) * 1.0;  // ½(r2² − r1²)·Δθ·Δz
  for (int n : {2, 4, 6}) {
    const double v = elementVolume(shell, n);
    CAPTURE(n, v, analytic);
    CHECK(std::abs(v - analytic) <= 1e-12);
  }
  // One Gauss point integrates only constants: det J = r is linear, so even n = 1 is exact.
  CHECK(std::abs(elementVolume(shell, 1) - analytic) <= 1e-12);
  CHECK(minJacobianDeterminant(shell, 4) > 0.0);
}

TEST_CASE("volume: built-in heart by Gauss quadrature against a fine-grid estimate", "[core]") {
  const Model heart = makeBuiltinModel("heart").value();
  const double v4 = modelVolume(heart, 4);
  const double v6 = modelVolume(heart, 6);
  // Independent estimate: midpoint sums over 16³ and 32³ cells per element (error O(h²)) and
  // their Richardson extrapolation (error O(h⁴)).
  const double m16 = midpointVolume(heart, 16);
  const double m32 = midpointVolume(heart, 32);
  const double richardson = (4.0 * m32 - m16) / 3.0;
  CAPTURE(v4, v6, m16, m32, richardson);
  // Gauss converges: 4 and 6 points agree to 3e-10 relative (measured 8.5e-11); Richardson
  // to 2e-9 (measured 7.9e-10).
  CHECK(std::abs(v4 - v6) <= 3e-10 * v6);
  CHECK(std::abs(m32 - v6) <= 1e-5 * v6);
  CHECK(std::abs(richardson - v6) <= 2e-9 * v6);
  // The midpoint error shrinks by ~4 from 16 to 32 cells (it really is O(h²) convergence to v6).
  const double ratio = (m16 - v6) / (m32 - v6);
  CAPTURE(ratio);
  CHECK(ratio == Approx(4.0).epsilon(0.05));
  // Plausible size: ≈ 95,149 mm³ (95 mL of myocardium), against the analytic volume of the
  // perfect prolate spheroidal shell λ ∈ [0.57, 0.75], μ ∈ [0, 120°] that the analytic λ
  // perturbs: V = 2π d³ ∫∫ sinh λ sin μ (sinh²λ + sin²μ) dλ dμ.
  const double d = 42.0, la = 0.57, lb = 0.75, muB = 2.0 * std::numbers::pi / 3.0;
  const auto c3 = [](double l) { return std::pow(std::cosh(l), 3) / 3.0 - std::cosh(l); };
  const double sinMu = 1.0 - std::cos(muB);
  const double sin3Mu = (-std::cos(muB) + std::pow(std::cos(muB), 3) / 3.0) - (-1.0 + 1.0 / 3.0);
  const double spheroid = 2.0 * std::numbers::pi * d * d * d *
                          ((c3(lb) - c3(la)) * sinMu + (std::cosh(lb) - std::cosh(la)) * sin3Mu);
  CAPTURE(spheroid);
  CHECK(v6 == Approx(95149.27).epsilon(1e-6));
  CHECK(v6 > 0.7 * spheroid);
  CHECK(v6 < 1.1 * spheroid);
}
