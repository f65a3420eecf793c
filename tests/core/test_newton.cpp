// Inverse mapping ξ(x) (docs/design.md §4): round trips ξ → x → ξ and outside classification.
#include <catch2/catch.hpp>

#include <random>

#include "core/basis_conversion.h"
#include "core/newton.h"
#include "tests/core/test_elements.h"

using namespace xiray;

namespace {

struct RoundTripStats {
  int total = 0, back = 0, wrongInside = 0, outsideTotal = 0, outsideReported = 0;
};

void roundTrip(const Element& e, std::mt19937& rng, int samples, RoundTripStats& s) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int n = 0; n < samples; ++n) {
    const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
    const Eigen::Vector3d x = e.worldFromXi(xi);
    const InverseResult r = inverseMap(e, x);
    ++s.total;
    if (r.status == InverseStatus::Inside && (r.xi - xi).cwiseAbs().maxCoeff() <= 1e-10) ++s.back;
  }
}

}  // namespace

TEST_CASE("Newton round trips on randomly distorted tricubic elements", "[core]") {
  std::mt19937 rng(42);
  RoundTripStats s;
  for (int e = 0; e < 20; ++e) {
    const Element el = test::distortedTricubic(rng, 0.12);
    roundTrip(el, rng, 500, s);
  }
  CAPTURE(s.total, s.back);
  CHECK(s.total == 10000);
  CHECK(s.back >= 9990);
}

TEST_CASE("Newton reports points outside as Outside, never Inside", "[core]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0), off(0.05, 0.6);
  int outside = 0, wrongInside = 0, total = 0;
  for (int e = 0; e < 10; ++e) {
    const Element el = test::distortedTricubic(rng, 0.08);
    for (int n = 0; n < 200; ++n) {
      // A point whose preimage is outside the cube along one axis. The map is injective near
      // the cube for these mild distortions, so it has no preimage inside.
      Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      const int axis = n % 3;
      xi[axis] = (n / 3) % 2 ? 1.0 + off(rng) * 0.3 : -off(rng) * 0.3;
      const Eigen::Vector3d x = el.worldFromXi(xi);
      const InverseResult r = inverseMap(el, x);
      ++total;
      if (r.status == InverseStatus::Outside) ++outside;
      if (r.status == InverseStatus::Inside) {
        ++wrongInside;
        CAPTURE(xi.transpose(), r.xi.transpose(), r.residual);
      }
    }
  }
  CAPTURE(total, outside, wrongInside);
  CHECK(wrongInside == 0);
  CHECK(outside == total);
}

TEST_CASE("Newton predictor gives a first-order guess along a ray", "[core]") {
  std::mt19937 rng(3);
  const Element el = test::distortedTricubic(rng, 0.1);
  const Eigen::Vector3d xi{0.4, 0.5, 0.6};
  const Eigen::Vector3d x = el.worldFromXi(xi);
  const Eigen::Vector3d dx{1e-3, -2e-3, 0.5e-3};
  const Eigen::Vector3d predicted = predictXi(el, xi, dx);
  const InverseResult exact = inverseMap(el, x + dx);
  REQUIRE(exact.status == InverseStatus::Inside);
  // First order: the error is O(|Δx|²) (measured 1.4e-6), far below |Δξ| ~ 1e-3.
  CHECK((predicted - exact.xi).norm() < 4e-6);
  NewtonOptions given;
  given.initialGuess = InitialGuess::Given;
  const InverseResult fromPredictor = inverseMap(el, x + dx, given, predicted);
  CHECK(fromPredictor.status == InverseStatus::Inside);
  CHECK(fromPredictor.iterations <= 3);
  CHECK((fromPredictor.xi - exact.xi).norm() < 1e-12);
}
