// Bernstein volumes and the exact conversions from Hermite and Lagrange bases (docs/design.md §3).
// Each conversion is checked against the source interpolant computed independently from its own
// basis functions, at random ξ.
#include <catch2/catch.hpp>

#include <random>

#include "core/basis_conversion.h"
#include "core/bernstein.h"

using namespace xiray;

namespace {

// Source 1-D basis functions, written from their definitions (not from the Bernstein form).
double hermite(int l, double t) {
  switch (l) {
    case 0: return 1 - 3 * t * t + 2 * t * t * t;  // node 0 value
    case 1: return t - 2 * t * t + t * t * t;      // node 0 derivative
    case 2: return 3 * t * t - 2 * t * t * t;      // node 1 value
    default: return -t * t + t * t * t;            // node 1 derivative
  }
}

double lagrange(int n, int l, double t) {
  double v = 1.0;
  for (int m = 0; m <= n; ++m)
    if (m != l) v *= (t - double(m) / n) / (double(l) / n - double(m) / n);
  return v;
}

double source1d(Basis1D b, int l, double t) {
  switch (b) {
    case Basis1D::LinearLagrange: return lagrange(1, l, t);
    case Basis1D::QuadraticLagrange: return lagrange(2, l, t);
    case Basis1D::CubicLagrange: return lagrange(3, l, t);
    case Basis1D::CubicHermite: return hermite(l, t);
  }
  return 0;
}

void checkConversion(const std::array<Basis1D, 3>& bases, int components, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0), unit(0.0, 1.0);
  const int n1 = basisDofCount(bases[0]), n2 = basisDofCount(bases[1]),
            n3 = basisDofCount(bases[2]);
  std::vector<double> dofs(n1 * n2 * n3 * components);
  for (double& d : dofs) d = u(rng);
  const BernsteinVolume b = toBernstein(bases, components, dofs);
  CHECK(b.degrees() == Degrees{basisDegree(bases[0]), basisDegree(bases[1]),
                               basisDegree(bases[2])});
  double worst = 0.0;
  for (int s = 0; s < 200; ++s) {
    const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
    double got[kMaxComponents];
    b.evaluate(xi, got);
    for (int c = 0; c < components; ++c) {
      double expect = 0.0, magnitude = 0.0;
      for (int l3 = 0; l3 < n3; ++l3)
        for (int l2 = 0; l2 < n2; ++l2)
          for (int l1 = 0; l1 < n1; ++l1) {
            const double term = source1d(bases[0], l1, xi[0]) * source1d(bases[1], l2, xi[1]) *
                                source1d(bases[2], l3, xi[2]) *
                                dofs[((l3 * n2 + l2) * n1 + l1) * components + c];
            expect += term;
            magnitude += std::abs(term);
          }
      CAPTURE(basisName(bases), xi.transpose(), c, expect, got[c]);
      worst = std::max(worst, std::abs(got[c] - expect) / magnitude);
      REQUIRE(std::abs(got[c] - expect) <= 1e-13 * magnitude);
    }
  }
  CAPTURE(worst);
  SUCCEED();
}

}  // namespace

TEST_CASE("Bernstein polynomials form a partition of unity with correct derivatives", "[core]") {
  for (int p = 0; p <= kMaxDegree; ++p)
    for (double t : {0.0, 0.13, 0.5, 0.77, 1.0}) {
      double b[4], db[4];
      bernsteinWithDerivative(p, t, b, db);
      double sum = 0, dsum = 0;
      for (int i = 0; i <= p; ++i) sum += b[i], dsum += db[i];
      CHECK(sum == Approx(1.0).epsilon(1e-15));
      CHECK(std::abs(dsum) < 1e-14);
      // Finite-difference check of each derivative.
      const double h = 1e-6;
      double bp[4], bm[4];
      bernstein(p, t + h, bp);
      bernstein(p, t - h, bm);
      for (int i = 0; i <= p; ++i) CHECK(db[i] == Approx((bp[i] - bm[i]) / (2 * h)).margin(1e-8));
    }
  double b[4];
  bernstein(3, 0.25, b);
  CHECK(b[0] == Approx(27.0 / 64));
  CHECK(b[1] == Approx(27.0 / 64));
  CHECK(b[2] == Approx(9.0 / 64));
  CHECK(b[3] == Approx(1.0 / 64));
}

TEST_CASE("Hermite to Bernstein reproduces the Hermite interpolant", "[core]") {
  SECTION("tricubic, 64 terms with all cross derivatives") {
    checkConversion({Basis1D::CubicHermite, Basis1D::CubicHermite, Basis1D::CubicHermite}, 3, 1);
  }
  SECTION("bicubic-linear (the heart's lambda)") {
    checkConversion({Basis1D::CubicHermite, Basis1D::CubicHermite, Basis1D::LinearLagrange}, 1,
                    2);
  }
}

TEST_CASE("Lagrange to Bernstein reproduces the Lagrange interpolant", "[core]") {
  checkConversion({Basis1D::LinearLagrange, Basis1D::LinearLagrange, Basis1D::LinearLagrange}, 3,
                  3);
  checkConversion(
      {Basis1D::QuadraticLagrange, Basis1D::QuadraticLagrange, Basis1D::QuadraticLagrange}, 3, 4);
  checkConversion({Basis1D::CubicLagrange, Basis1D::CubicLagrange, Basis1D::CubicLagrange}, 3, 5);
  checkConversion({Basis1D::CubicLagrange, Basis1D::LinearLagrange, Basis1D::QuadraticLagrange}, 2,
                  6);
  checkConversion({Basis1D::CubicHermite, Basis1D::LinearLagrange, Basis1D::LinearLagrange}, 3,
                  7);
}

TEST_CASE("Bernstein gradient matches finite differences", "[core]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.05, 0.95);
  BernsteinVolume v({3, 2, 1}, 2);
  for (double& c : v.coeffs()) c = u(rng);
  for (int s = 0; s < 20; ++s) {
    const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
    double val[2], grad[6];
    v.evaluateWithGradient(xi, val, grad);
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      h[a] = 1e-6;
      double vp[2], vm[2];
      v.evaluate(xi + h, vp);
      v.evaluate(xi - h, vm);
      for (int c = 0; c < 2; ++c)
        CHECK(grad[3 * c + a] == Approx((vp[c] - vm[c]) / 2e-6).margin(1e-8));
    }
  }
}
