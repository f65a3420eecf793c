// Newton inverse map (core/newton.h, default options) on the built-in models: round trips
// ξ → x → ξ over every element, including the heart's apex row whose points near the collapsed
// face ξ2 = 0 are ill-conditioned, and points outside each element.
#include <catch2/catch.hpp>

#include <random>

#include "core/builtin.h"
#include "core/newton.h"

using namespace xiray;

namespace {

struct RoundTrips {
  int total = 0, back = 0;
  int status[4] = {0, 0, 0, 0};
  double worstXi = 0.0;  // max-norm ξ error over the points that came back Inside
};

// `count` random interior ξ spread evenly over the elements; ξ2 drawn from [xi2Lo, xi2Hi].
RoundTrips roundTrips(const Model& m, int count, unsigned seed, double xi2Lo = 0.0,
                      double xi2Hi = 1.0, int elementStride = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), u2(xi2Lo, xi2Hi);
  RoundTrips s;
  const int elements = static_cast<int>(m.elements.size());
  for (int t = 0; t < count; ++t) {
    const int e = (t * elementStride) % elements;
    const Eigen::Vector3d xi(u(rng), u2(rng), u(rng));
    const Element& el = m.elements[e];
    const InverseResult r = inverseMap(el, el.worldFromXi(xi));
    ++s.total;
    ++s.status[static_cast<int>(r.status)];
    const double err = (r.xi - xi).cwiseAbs().maxCoeff();
    if (r.status == InverseStatus::Inside) s.worstXi = std::max(s.worstXi, err);
    if (r.status == InverseStatus::Inside && err <= 1e-10) {
      ++s.back;
    } else {
      UNSCOPED_INFO("miss: element " << e << " xi " << xi.transpose() << " status "
                                     << toString(r.status) << " err " << err << " residual "
                                     << r.residual << " iterations " << r.iterations);
    }
  }
  return s;
}

struct OutsideCounts {
  int total = 0;
  int status[4] = {0, 0, 0, 0};
};

// World points of ξ outside the cube (one coordinate pushed out by 0.05..0.3); the element
// must never report them Inside.
OutsideCounts outsidePoints(const Model& m, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), out(0.05, 0.3);
  std::uniform_int_distribution<int> pick(0, 5);
  OutsideCounts s;
  const int elements = static_cast<int>(m.elements.size());
  for (int t = 0; t < count; ++t) {
    const int e = t % elements;
    const int face = pick(rng);
    const int axis = face / 2, side = face % 2;
    Eigen::Vector3d xi(u(rng), u(rng), u(rng));
    xi[axis] = side == 0 ? -out(rng) : 1.0 + out(rng);
    const Element& el = m.elements[e];
    const InverseResult r = inverseMap(el, el.worldFromXi(xi));
    ++s.total;
    ++s.status[static_cast<int>(r.status)];
    if (r.status == InverseStatus::Inside)
      UNSCOPED_INFO("inside: element " << e << " xi " << xi.transpose() << " found "
                                       << r.xi.transpose() << " residual " << r.residual);
  }
  return s;
}

}  // namespace

TEST_CASE("Newton round trips on the built-in heart (10,000 points, every element)", "[core]") {
  const Model heart = makeBuiltinModel("heart").value();
  const RoundTrips s = roundTrips(heart, 10000, 1234);
  CAPTURE(s.total, s.back, s.worstXi, s.status[0], s.status[1], s.status[2], s.status[3]);
  CHECK(s.back >= 9990);  // ≥ 99.9 % back Inside within 1e-10 (max-norm ξ)
  // Polishing takes every Inside point to rounding (measured 6e-15).
  CHECK(s.worstXi <= 1e-13);
}

TEST_CASE("Newton round trips next to the collapsed heart apex", "[core]") {
  // 2,000 points of the apex row (elements 0..3) with ξ2 ∈ [1e-4, 0.02]: J is nearly singular.
  const Model heart = makeBuiltinModel("heart").value();
  Model apexRow = heart;
  apexRow.elements.resize(4);
  const RoundTrips s = roundTrips(apexRow, 2000, 99, 1e-4, 0.02);
  CAPTURE(s.total, s.back, s.worstXi, s.status[0], s.status[1], s.status[2], s.status[3]);
  CHECK(s.back >= 1998);
}

TEST_CASE("Newton round trips on the built-in tongue (10,000 points)", "[core]") {
  const Model tongue = makeBuiltinModel("tongue").value();
  const RoundTrips s = roundTrips(tongue, 10000, 4321);
  CAPTURE(s.total, s.back, s.worstXi, s.status[0], s.status[1], s.status[2], s.status[3]);
  CHECK(s.back >= 9990);
  CHECK(s.worstXi <= 1e-13);  // measured 1.1e-14
}

TEST_CASE("Newton never reports points outside a built-in element as Inside", "[core]") {
  SECTION("heart: through the wall (ξ3), around (ξ1), along, beyond the base and the apex (ξ2)") {
    // ξ2 < 0 in the apex row is μ < 0: the mirror image through the focal axis, which lies in
    // the element opposite (θ + π), not in this one.
    const Model heart = makeBuiltinModel("heart").value();
    const OutsideCounts s = outsidePoints(heart, 4000, 5);
    CAPTURE(s.total, s.status[0], s.status[1], s.status[2], s.status[3]);
    CHECK(s.status[static_cast<int>(InverseStatus::Inside)] == 0);
    CHECK(s.status[static_cast<int>(InverseStatus::Outside)] >= 0.99 * s.total);
  }
  SECTION("tongue: every face direction") {
    const Model tongue = makeBuiltinModel("tongue").value();
    const OutsideCounts s = outsidePoints(tongue, 4000, 6);
    CAPTURE(s.total, s.status[0], s.status[1], s.status[2], s.status[3]);
    CHECK(s.status[static_cast<int>(InverseStatus::Inside)] == 0);
    CHECK(s.status[static_cast<int>(InverseStatus::Outside)] >= 0.99 * s.total);
  }
}
