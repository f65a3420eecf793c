// Exact refinement (core/refine.h): sub-elements reproduce their parent's geometry and fields.
#include <catch2/catch.hpp>

#include <random>

#include "core/builtin.h"
#include "core/refine.h"

using namespace xiray;

TEST_CASE("Bernstein restriction reproduces the polynomial on the sub-interval", "[refine]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), t(0.0, 1.0);
  for (int p = 0; p <= kMaxDegree; ++p) {
    Eigen::VectorXd c(p + 1);
    for (int i = 0; i <= p; ++i) c[i] = u(rng);
    const double a = 0.2, b = 0.65;
    const Eigen::VectorXd restricted = bernsteinRestriction(p, a, b) * c;
    for (int n = 0; n < 20; ++n) {
      const double s = t(rng);
      double bs[kMaxDegree + 1], bp[kMaxDegree + 1];
      bernstein(p, s, bs);
      bernstein(p, a + (b - a) * s, bp);
      double child = 0.0, parent = 0.0;
      for (int i = 0; i <= p; ++i) {
        child += bs[i] * restricted[i];
        parent += bp[i] * c[i];
      }
      REQUIRE(child == Approx(parent).margin(1e-13));
    }
  }
}

TEST_CASE("Refined heart and tongue: same geometry, fields and volume", "[refine]") {
  for (const char* name : {"heart", "tongue"}) {
    INFO(name);
    Result<Model> model = makeBuiltinModel(name);
    REQUIRE(model);
    const std::array<int, 3> splits{2, 1, 3};
    Result<Model> refined = refineModel(*model, splits);
    REQUIRE(refined);
    REQUIRE(refined->elements.size() == model->elements.size() * 6);
    REQUIRE(refined->fields.size() == model->fields.size());
    // Gauss quadrature of a non-polynomial det J (prolate) is not exact: 8 points per
    // direction make its error small beside the 1e-8 asserted.
    REQUIRE(modelVolume(*refined, 8) == Approx(modelVolume(*model, 8)).epsilon(1e-8));
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double tolerance = 1e-10 * model->bounds().diagonal();
    for (size_t e = 0; e < model->elements.size(); ++e)
      for (int child = 0; child < 6; ++child) {
        // Sub-cube (i, j, k) of a 2×1×3 split, ξ1 fastest.
        const int i = child % 2, k = child / 2;
        const Element& sub = refined->elements[e * 6 + child];
        REQUIRE(sub.basis == model->elements[e].basis);
        for (int n = 0; n < 8; ++n) {
          const Eigen::Vector3d local{unit(rng), unit(rng), unit(rng)};
          const Eigen::Vector3d xi{(i + local[0]) / 2.0, local[1], (k + local[2]) / 3.0};
          REQUIRE((sub.worldFromXi(local) - model->elements[e].worldFromXi(xi)).norm() <=
                  tolerance);
          for (size_t f = 0; f < model->fields.size(); ++f) {
            const Field& field = model->fields[f];
            double a[kMaxComponents], b[kMaxComponents];
            REQUIRE(field.evaluate(static_cast<int>(e), xi, a));
            REQUIRE(refined->fields[f].evaluate(static_cast<int>(e * 6 + child), local, b));
            for (int c = 0; c < field.components; ++c) REQUIRE(b[c] == Approx(a[c]).margin(1e-9));
          }
        }
      }
  }
}

TEST_CASE("Raising the heart's geometry to tricubic keeps every point", "[refine]") {
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart);
  REQUIRE(heart->elements[0].degrees() == Degrees{3, 3, 1});
  Result<Model> cubic = refineModel(*heart, {1, 2, 1}, 3);
  REQUIRE(cubic);
  REQUIRE(cubic->elements.size() == 32);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (size_t e = 0; e < heart->elements.size(); ++e)
    for (int half = 0; half < 2; ++half) {
      const Element& sub = cubic->elements[e * 2 + half];
      REQUIRE(sub.degrees() == Degrees{3, 3, 3});
      REQUIRE(sub.basis == "c.Hermite*c.Hermite*c.Lagrange");
      for (int n = 0; n < 8; ++n) {
        const Eigen::Vector3d local{unit(rng), unit(rng), unit(rng)};
        const Eigen::Vector3d xi{local[0], (half + local[1]) / 2.0, local[2]};
        REQUIRE((sub.worldFromXi(local) - heart->elements[e].worldFromXi(xi)).norm() <=
                1e-10 * heart->bounds().diagonal());
      }
    }
  REQUIRE_FALSE(refineModel(*heart, {1, 1, 1}, 4));
}

TEST_CASE("Refinement splits are parsed and checked", "[refine]") {
  REQUIRE(*parseRefineSplits("2") == std::array<int, 3>{2, 2, 2});
  REQUIRE(*parseRefineSplits("1,2,3") == std::array<int, 3>{1, 2, 3});
  for (const char* bad : {"", "0", "2,2", "17", "x", "2,,2", "1,2,3,4"}) {
    INFO(bad);
    REQUIRE_FALSE(parseRefineSplits(bad));
  }
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart);
  REQUIRE_FALSE(refineModel(*heart, {1, 0, 1}));
}
