// Built-in models (docs/design.md §11): layout, orientation, the collapsed heart apex, continuity
// across shared faces, field ranges and name parsing.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/builtin.h"

using namespace xiray;

namespace {

Model build(const std::string& name) {
  Result<Model> m = makeBuiltinModel(name);
  INFO((m.ok() ? std::string() : m.error()));
  REQUIRE(m.ok());
  return std::move(m).value();
}

// Heart element (i around, j along) and tongue element (a, b, c) indices, as built.
int heartIndex(int i, int j) { return j * 4 + i; }
int tongueIndex(int a, int b, int c, int n) { return (c * n + b) * n + a; }

// Largest difference of X and of J between the face `axis` = 1 of element `lo` and the face
// `axis` = 0 of element `hi`, on a 9×9 grid of face points.
void faceMismatch(const Element& lo, const Element& hi, int axis, double& dx, double& dj) {
  dx = 0.0;
  dj = 0.0;
  for (int b = 0; b <= 8; ++b)
    for (int a = 0; a <= 8; ++a) {
      const int face = 2 * axis;
      Eigen::Vector3d xiHi = faceXi(face, a / 8.0, b / 8.0);
      Eigen::Vector3d xiLo = faceXi(face + 1, a / 8.0, b / 8.0);
      Eigen::Vector3d xL, xH;
      Eigen::Matrix3d jL, jH;
      lo.worldAndJacobian(xiLo, xL, jL);
      hi.worldAndJacobian(xiHi, xH, jH);
      dx = std::max(dx, (xL - xH).cwiseAbs().maxCoeff());
      dj = std::max(dj, (jL - jH).cwiseAbs().maxCoeff());
    }
}

}  // namespace

TEST_CASE("builtin heart: layout, bases, prolate spheroidal coordinates", "[core]") {
  const Model m = build("heart");
  CHECK(m.name == "heart");
  CHECK(m.source == "builtin:heart");
  REQUIRE(m.elements.size() == 16);
  CHECK(m.nodeCount == 40);  // 4 around × 5 rows × 2 surfaces, apex as in cap_lv_16
  for (const Element& e : m.elements) {
    CHECK(e.basis == "c.Hermite*c.Hermite*l.Lagrange");
    CHECK(e.coordinates().type == CoordinateSystemType::ProlateSpheroidal);
    CHECK(e.coordinates().focus == 42.0);
    CHECK(e.degrees() == Degrees{3, 3, 1});
  }
  // θ along ξ1 (element i spans [i, i+1]·π/2, unwrapped), μ along ξ2 (0 → 120° in 4 rows),
  // λ along ξ3 from the epicardium (≈ 0.75) to the endocardium (≈ 0.57).
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const Element& e = m.elements[heartIndex(i, j)];
      CAPTURE(i, j);
      const Eigen::Vector3d q0 = e.components({0.0, 0.0, 0.0});
      const Eigen::Vector3d q1 = e.components({1.0, 1.0, 1.0});
      CHECK(q0[2] == Approx(i * std::numbers::pi / 2).margin(1e-15));
      CHECK(q1[2] == Approx((i + 1) * std::numbers::pi / 2).epsilon(1e-15));
      CHECK(q0[1] == Approx(j * std::numbers::pi / 6).margin(1e-15));
      CHECK(q1[1] == Approx((j + 1) * std::numbers::pi / 6).epsilon(1e-15));
      // μ and θ are linear: the midpoint is the mean.
      const Eigen::Vector3d qm = e.components({0.5, 0.5, 0.5});
      CHECK(qm[1] == Approx(0.5 * (q0[1] + q1[1])).epsilon(1e-14));
      CHECK(qm[2] == Approx(0.5 * (q0[2] + q1[2])).epsilon(1e-14));
    }
  // Apex λ exactly the analytic endo/epi values; around and along λ varies (not a spheroid).
  CHECK(m.elements[0].components({0.3, 0.0, 0.0})[0] == Approx(0.75).epsilon(1e-15));
  CHECK(m.elements[0].components({0.3, 0.0, 1.0})[0] == Approx(0.57).epsilon(1e-15));
  double epiLo = 1e300, epiHi = -1e300, endoLo = 1e300, endoHi = -1e300;
  for (const Element& e : m.elements)
    for (int b = 0; b <= 4; ++b)
      for (int a = 0; a <= 4; ++a) {
        const double epi = e.components({a / 4.0, b / 4.0, 0.0})[0];
        const double endo = e.components({a / 4.0, b / 4.0, 1.0})[0];
        epiLo = std::min(epiLo, epi), epiHi = std::max(epiHi, epi);
        endoLo = std::min(endoLo, endo), endoHi = std::max(endoHi, endo);
      }
  CAPTURE(epiLo, epiHi, endoLo, endoHi);
  CHECK(epiHi - epiLo > 0.02);
  CHECK(endoHi - endoLo > 0.02);
  CHECK(endoHi < epiLo);  // the wall never closes
  CHECK(std::abs(0.5 * (epiLo + epiHi) - 0.75) < 0.03);
  CHECK(std::abs(0.5 * (endoLo + endoHi) - 0.57) < 0.03);
}

TEST_CASE("builtin heart: det J > 0 at the Gauss points of every element", "[core]") {
  const Model m = build("heart");
  for (size_t e = 0; e < m.elements.size(); ++e) {
    const double d4 = minJacobianDeterminant(m.elements[e], 4);
    const double d6 = minJacobianDeterminant(m.elements[e], 6);
    CAPTURE(e, d4, d6);
    CHECK(d4 > 0.0);
    CHECK(d6 > 0.0);
  }
  // Also on a grid including the faces (except the collapsed apex face ξ2 = 0).
  double minDet = 1e300;
  for (const Element& e : m.elements)
    for (int k = 0; k <= 4; ++k)
      for (int j = 1; j <= 4; ++j)
        for (int i = 0; i <= 4; ++i)
          minDet = std::min(minDet, e.jacobianDeterminant({i / 4.0, j / 4.0, k / 4.0}));
  CAPTURE(minDet);
  CHECK(minDet > 0.0);
}

TEST_CASE("builtin heart: the apex face ξ2 = 0 collapses to one point per ξ3", "[core]") {
  const Model m = build("heart");
  for (int k = 0; k <= 4; ++k) {
    const double xi3 = k / 4.0;
    const Eigen::Vector3d apex = m.elements[0].worldFromXi({0.0, 0.0, xi3});
    // On the focal axis: y = z = 0.
    CHECK(std::abs(apex[1]) <= 1e-12);
    CHECK(std::abs(apex[2]) <= 1e-12);
    for (int i = 0; i < 4; ++i) {
      const Element& e = m.elements[heartIndex(i, 0)];
      double spread = 0.0, det = 0.0;
      for (int a = 0; a <= 10; ++a) {
        spread =
            std::max(spread, (e.worldFromXi({a / 10.0, 0.0, xi3}) - apex).cwiseAbs().maxCoeff());
        det = std::max(det, std::abs(e.jacobianDeterminant({a / 10.0, 0.0, xi3})));
      }
      CAPTURE(i, xi3, spread, det);
      CHECK(spread <= 1e-12);
      CHECK(det <= 1e-9);  // singular J on the collapsed face
    }
  }
  // The apex point of the epicardium is x = d·cosh(0.75) on the axis.
  CHECK(m.elements[2].worldFromXi({0.7, 0.0, 0.0})[0] ==
        Approx(42.0 * std::cosh(0.75)).epsilon(1e-14));
}

TEST_CASE("builtin heart: shared faces coincide (C0) and J is continuous across them", "[core]") {
  const Model m = build("heart");
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      double dx, dj;
      // Around (including the θ = 2π / 0 seam between i = 3 and i = 0).
      faceMismatch(m.elements[heartIndex(i, j)], m.elements[heartIndex((i + 1) % 4, j)], 0, dx, dj);
      CAPTURE(i, j, dx, dj);
      CHECK(dx <= 1e-12);
      CHECK(dj <= 1e-11);
      if (j < 3) {
        faceMismatch(m.elements[heartIndex(i, j)], m.elements[heartIndex(i, j + 1)], 1, dx, dj);
        CAPTURE(dx, dj);
        CHECK(dx <= 1e-12);
        CHECK(dj <= 1e-11);
      }
    }
}

TEST_CASE("builtin heart: strain grid fields hit the Figure 8 bands and are continuous", "[core]") {
  const Model m = build("heart");
  REQUIRE(m.fields.size() == 4);
  const char* names[4] = {"radial_strain", "circumferential_strain", "longitudinal_strain",
                          "fibre_angle"};
  for (const char* name : names) {
    const Field* f = m.findField(name);
    CAPTURE(name);
    REQUIRE(f != nullptr);
    CHECK(f->components == 1);
    if (f->name == "fibre_angle") {
      // Nodal bicubic-linear Hermite scalar field, converted to Bernstein like the geometry.
      CHECK(f->representation == FieldRepresentation::Bernstein);
      REQUIRE(f->bernstein.size() == 16);
      for (const BernsteinVolume& b : f->bernstein) CHECK(b.degrees() == Degrees{3, 3, 1});
    } else {
      CHECK(f->representation == FieldRepresentation::Grid);
      REQUIRE(f->grid.size() == 16);
      for (const GridSamples& g : f->grid) {
        CHECK(g.n == std::array<int, 3>{11, 11, 6});
        CHECK(g.values.size() == 11u * 11u * 6u);
      }
    }
    // Continuity across element boundaries and at the apex (trilinear on shared lattices).
    double jump = 0.0, apexSpread = 0.0;
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        for (int b = 0; b <= 6; ++b)
          for (int a = 0; a <= 6; ++a) {
            const double u = a / 6.0, v = b / 6.0;
            double p, q;
            f->evaluate(heartIndex(i, j), {1.0, u, v}, &p);
            f->evaluate(heartIndex((i + 1) % 4, j), {0.0, u, v}, &q);
            jump = std::max(jump, std::abs(p - q));
            if (j < 3) {
              f->evaluate(heartIndex(i, j), {u, 1.0, v}, &p);
              f->evaluate(heartIndex(i, j + 1), {u, 0.0, v}, &q);
              jump = std::max(jump, std::abs(p - q));
            } else {
              f->evaluate(heartIndex(i, 0), {u, 0.0, v}, &p);
              f->evaluate(heartIndex(0, 0), {0.0, 0.0, v}, &q);
              apexSpread = std::max(apexSpread, std::abs(p - q));
            }
          }
    CAPTURE(jump, apexSpread);
    CHECK(jump <= 1e-12);
    CHECK(apexSpread <= 1e-12);
  }

  // Ranges (samples are exact values of the grid field; core/builtin.cpp gives the shapes).
  std::vector<double> lo, hi;
  m.findField("radial_strain")->range(lo, hi);
  CAPTURE(lo[0], hi[0]);
  CHECK(lo[0] == Approx(-0.0173).margin(2e-4));  // basal epicardium, the septum
  CHECK(hi[0] == Approx(0.34).margin(1e-12));     // endocardium at the apex
  // The seed's bands: radial strain reaches the green and blue ones, circumferential the red.
  const double bands[3][2] = {{-0.184, -0.130}, {0.017, 0.044}, {0.236, 0.263}};
  auto samplesIn = [&](const char* name, const double* band) {
    int count = 0;
    for (const GridSamples& g : m.findField(name)->grid)
      for (double v : g.values) count += (v >= band[0] && v <= band[1]) ? 1 : 0;
    return count;
  };
  CHECK(samplesIn("radial_strain", bands[0]) == 0);
  CHECK(samplesIn("radial_strain", bands[1]) >= 50);
  CHECK(samplesIn("radial_strain", bands[2]) >= 50);
  CHECK(samplesIn("circumferential_strain", bands[0]) >= 50);
  // Transmural and base-to-apex variation (Moore et al. 2000): radial thickening and
  // circumferential shortening are larger at the endocardium (ξ3 = 1) than at the epicardium
  // and larger at the apex than at the base.
  auto at = [&](const char* name, int element, Eigen::Vector3d xi) {
    double v = 0.0;
    REQUIRE(m.findField(name)->evaluate(element, xi, &v));
    return v;
  };
  for (int i = 0; i < 4; ++i) {
    const int apex = heartIndex(i, 0), base = heartIndex(i, 3);
    CHECK(at("radial_strain", apex, {0.5, 0.5, 1.0}) > at("radial_strain", apex, {0.5, 0.5, 0.0}) + 0.2);
    CHECK(at("radial_strain", apex, {0.5, 0.5, 1.0}) > at("radial_strain", base, {0.5, 0.5, 1.0}));
    CHECK(at("circumferential_strain", apex, {0.5, 0.5, 1.0}) <
          at("circumferential_strain", apex, {0.5, 0.5, 0.0}) - 0.1);
    CHECK(at("circumferential_strain", apex, {0.5, 0.5, 1.0}) <
          at("circumferential_strain", base, {0.5, 0.5, 1.0}));
    CHECK(at("longitudinal_strain", apex, {0.5, 0.5, 0.5}) <
          at("longitudinal_strain", base, {0.5, 0.5, 0.5}));
  }
  // Circumferential strain takes both signs: its zero isosurface cuts the basal epicardium
  // (the seed's Figure 6), and it reaches below the red band at the apex.
  m.findField("circumferential_strain")->range(lo, hi);
  CAPTURE(lo[0], hi[0]);
  CHECK(lo[0] == Approx(-0.30).margin(1e-12));
  CHECK(hi[0] > 0.05);
  const double endo = at("circumferential_strain", heartIndex(1, 3), {0.5, 0.5, 1.0});
  const double epi = at("circumferential_strain", heartIndex(1, 3), {0.5, 0.5, 0.0});
  CAPTURE(endo, epi);
  CHECK(endo < 0.0);
  CHECK(epi > 0.0);
  m.findField("longitudinal_strain")->range(lo, hi);
  CAPTURE(lo[0], hi[0]);
  CHECK(lo[0] == Approx(-0.19).margin(1e-12));
  CHECK(hi[0] < -0.1);
  // Fibre angle: +60° at the endocardium (ξ3 = 1) to −60° at the epicardium at the apex,
  // linear through the wall.
  const Field* angle = m.findField("fibre_angle");
  double a0, a1, am;
  angle->evaluate(1, {0.4, 0.0, 1.0}, &a1);
  angle->evaluate(1, {0.4, 0.0, 0.0}, &a0);
  angle->evaluate(1, {0.4, 0.0, 0.5}, &am);
  CHECK(a1 == Approx(std::numbers::pi / 3).epsilon(1e-14));
  CHECK(a0 == Approx(-std::numbers::pi / 3).epsilon(1e-14));
  CHECK(std::abs(am) <= 1e-14);
}

TEST_CASE("builtin tongue: 64 tricubic Hermite elements of a bent, tapered block", "[core]") {
  const Model m = build("tongue");
  CHECK(m.name == "tongue");
  CHECK(m.source == "builtin:tongue");
  REQUIRE(m.elements.size() == 64);
  CHECK(m.nodeCount == 125);
  for (const Element& e : m.elements) {
    CHECK(e.basis == "c.Hermite*c.Hermite*c.Hermite");
    CHECK(e.coordinates().type == CoordinateSystemType::RectangularCartesian);
    CHECK(e.degrees() == Degrees{3, 3, 3});
  }
  for (size_t e = 0; e < m.elements.size(); ++e) {
    const double d = minJacobianDeterminant(m.elements[e], 4);
    CAPTURE(e, d);
    CHECK(d > 0.0);
  }
  // Sizes: 45 mm wide and 25 mm high at the root (s1 = 0), tapering toward the tip, whose
  // centre line has turned upward by 1 rad after 60 mm of arc.
  const Element& root = m.elements[tongueIndex(0, 0, 0, 4)];
  const Element& rootFar = m.elements[tongueIndex(0, 3, 3, 4)];
  const Eigen::Vector3d r0 = root.worldFromXi({0, 0, 0}), r1 = rootFar.worldFromXi({0, 1, 1});
  CHECK(r1[1] - r0[1] == Approx(45.0).epsilon(1e-14));
  CHECK(r1[2] - r0[2] ==
        Approx(25.0 + 3.0 * (1.0 - 4.0 * 0.25)).epsilon(1e-14));  // dome 0 at the sides
  const Element& tip = m.elements[tongueIndex(3, 0, 0, 4)];
  const Element& tipFar = m.elements[tongueIndex(3, 3, 3, 4)];
  const double tipWidth = tipFar.worldFromXi({1, 1, 1})[1] - tip.worldFromXi({1, 0, 0})[1];
  CHECK(tipWidth == Approx(45.0 * 0.55).epsilon(1e-14));
  // Centre line at the tip (s = (1, ½, ½) is a node of element (3, 1, 1) at ξ = (1, 1, 1)).
  const Eigen::Vector3d c = m.elements[tongueIndex(3, 1, 1, 4)].worldFromXi({1, 1, 1});
  const Eigen::Vector3d n(-std::sin(1.0), 0.0, std::cos(1.0));
  const Eigen::Vector3d expect =
      Eigen::Vector3d(60.0 * std::sin(1.0), 0.0, 60.0 * (1.0 - std::cos(1.0))) + 1.5 * n;
  CAPTURE(c.transpose(), expect.transpose());
  CHECK((c - expect).norm() <= 1e-12);
}

TEST_CASE("builtin tongue: C0 and C1 continuity across shared faces", "[core]") {
  const Model m = build("tongue");
  const int n = 4;
  double worstX = 0.0, worstJ = 0.0;
  for (int c = 0; c < n; ++c)
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a) {
        const int here[3] = {a, b, c};
        for (int axis = 0; axis < 3; ++axis) {
          if (here[axis] == n - 1) continue;
          int next[3] = {a, b, c};
          ++next[axis];
          double dx, dj;
          faceMismatch(m.elements[tongueIndex(a, b, c, n)],
                       m.elements[tongueIndex(next[0], next[1], next[2], n)], axis, dx, dj);
          worstX = std::max(worstX, dx);
          worstJ = std::max(worstJ, dj);
        }
      }
  CAPTURE(worstX, worstJ);
  CHECK(worstX <= 1e-12);  // mm, coordinates up to 60 mm
  CHECK(worstJ <= 1e-12);  // mm per ξ, entries up to 15 mm
}

TEST_CASE("builtin tongue: three nodal tricubic muscle-fibre fields", "[core]") {
  const Model m = build("tongue");
  REQUIRE(m.fields.size() == 3);
  for (const char* name : {"fibre_longitudinal", "fibre_transverse", "fibre_vertical"}) {
    const Field* f = m.findField(name);
    CAPTURE(name);
    REQUIRE(f != nullptr);
    CHECK(f->components == 3);
    CHECK(f->componentNames == std::vector<std::string>{"x", "y", "z"});
    CHECK(f->representation == FieldRepresentation::Bernstein);
    REQUIRE(f->bernstein.size() == 64);
    // Unit-ish everywhere (the analytic directions are unit; cubic interpolation error).
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double worst = 0.0;
    for (int t = 0; t < 640; ++t) {
      Eigen::Vector3d v;
      REQUIRE(f->evaluate(t % 64, {u(rng), u(rng), u(rng)}, v.data()));
      worst = std::max(worst, std::abs(v.norm() - 1.0));
    }
    CAPTURE(worst);
    CHECK(worst <= 1e-4);
  }
  // Longitudinal fibres follow the bend: along +x at the root, turned up by 1 rad at the tip.
  Eigen::Vector3d v;
  m.findField("fibre_longitudinal")->evaluate(tongueIndex(0, 2, 1, 4), {0.0, 0.3, 0.6}, v.data());
  CHECK((v - Eigen::Vector3d(1, 0, 0)).norm() <= 1e-14);
  m.findField("fibre_longitudinal")->evaluate(tongueIndex(3, 2, 1, 4), {1.0, 0.3, 0.6}, v.data());
  CHECK((v - Eigen::Vector3d(std::cos(1.0), 0, std::sin(1.0))).norm() <= 1e-14);
  // The three directions are far from parallel at a sample point.
  Eigen::Vector3d l, tr, ve;
  m.findField("fibre_longitudinal")->evaluate(21, {0.5, 0.5, 0.5}, l.data());
  m.findField("fibre_transverse")->evaluate(21, {0.5, 0.5, 0.5}, tr.data());
  m.findField("fibre_vertical")->evaluate(21, {0.5, 0.5, 0.5}, ve.data());
  CAPTURE(l.transpose(), tr.transpose(), ve.transpose());
  CHECK(std::abs(l.dot(tr)) < 0.3);
  CHECK(std::abs(l.dot(ve)) < 0.3);
  CHECK(std::abs(tr.dot(ve)) < 0.3);
}

TEST_CASE("builtin tongue:N sizes and name parsing", "[core]") {
  const Model m10 = build("tongue:10");
  CHECK(m10.elements.size() == 1000);
  CHECK(m10.name == "tongue:10");
  CHECK(m10.source == "builtin:tongue:10");
  CHECK(m10.nodeCount == 1331);
  double minDet = 1e300;
  for (const Element& e : m10.elements) minDet = std::min(minDet, minJacobianDeterminant(e, 2));
  CAPTURE(minDet);
  CHECK(minDet > 0.0);
  // The same shape: volume independent of N to the interpolation error.
  const double v4 = modelVolume(build("tongue"), 4), v10 = modelVolume(m10, 4);
  CAPTURE(v4, v10);
  CHECK(v10 == Approx(v4).epsilon(1e-4));
  // The same point s = (0.3, 0.6, 0.7): a node of tongue:10 (the analytic map there), inside
  // an element of tongue:4 (its Hermite interpolant), equal to the interpolation error.
  const Model m4 = build("tongue");
  const Eigen::Vector3d p4 = m4.elements[tongueIndex(1, 2, 2, 4)].worldFromXi({0.2, 0.4, 0.8});
  const Eigen::Vector3d p10 = m10.elements[tongueIndex(3, 6, 7, 10)].worldFromXi({0, 0, 0});
  CAPTURE(p4.transpose(), p10.transpose());
  CHECK((p4 - p10).norm() <= 1e-3);  // mm

  CHECK(build("builtin:tongue:2").elements.size() == 8);
  CHECK(build("tongue:1").elements.size() == 1);
  CHECK(build("builtin:heart").elements.size() == 16);
  for (const char* bad : {"tongue:0", "tongue:65", "tongue:abc", "tongue:", "tongue:4x",
                          "tongue:-3", "heart2", "", "builtin:", "liver"}) {
    const Result<Model> r = makeBuiltinModel(bad);
    CAPTURE(bad);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(std::string("'") + bad + "'") != std::string::npos);
  }
  const Result<Model> unknown = makeBuiltinModel("liver");
  REQUIRE_FALSE(unknown.ok());
  CHECK(unknown.error().find("heart") != std::string::npos);
  CHECK(unknown.error().find("tongue:N") != std::string::npos);
  const std::vector<std::string> names = builtinModelNames();
  CHECK(std::find(names.begin(), names.end(), "heart") != names.end());
  CHECK(std::find(names.begin(), names.end(), "tongue") != names.end());
}
