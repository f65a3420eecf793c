// EX Version 3 writer: write → read back → the same geometry and fields at random ξ.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "core/basis_conversion.h"
#include "core/builtin.h"
#include "core/model.h"
#include "formats/ex_reader.h"
#include "formats/ex_writer.h"
#include "tests/core/test_elements.h"

using namespace xiray;

namespace {

std::filesystem::path tempDir() {
  const auto d = std::filesystem::temp_directory_path() / "xiray_ex_writer_test";
  std::filesystem::create_directories(d);
  return d;
}

/// A prolate spheroidal bicubic-linear element (λ Hermite×Hermite×linear with random
/// derivatives; μ, θ in range) like one element of a CMISS heart.
Element prolateBicubicLinear(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::array<Basis1D, 3> bases{Basis1D::CubicHermite, Basis1D::CubicHermite,
                                     Basis1D::LinearLagrange};
  std::vector<double> dofs(4 * 4 * 2 * 3);
  for (int l3 = 0; l3 < 2; ++l3)
    for (int l2 = 0; l2 < 4; ++l2)
      for (int l1 = 0; l1 < 4; ++l1) {
        const int order = (l1 % 2) + (l2 % 2);
        const double n1 = l1 / 2, n2 = l2 / 2;
        double* d = &dofs[((l3 * 4 + l2) * 4 + l1) * 3];
        if (order == 0) {
          d[0] = 0.6 + 0.2 * l3 + 0.02 * u(rng);  // λ
          d[1] = 0.5 + 0.6 * n2 + 0.02 * u(rng);  // μ
          d[2] = 1.5 - 1.2 * n1 + 0.02 * u(rng);  // θ decreasing in ξ1, like CMISS hearts
        } else {
          d[0] = 0.02 * u(rng);
          d[1] = (l2 % 2 == 1 && order == 1) ? 0.6 : 0.01 * u(rng);
          d[2] = (l1 % 2 == 1 && order == 1) ? -1.2 : 0.01 * u(rng);
        }
      }
  Element e({CoordinateSystemType::ProlateSpheroidal, 35.25}, toBernstein(bases, 3, dofs));
  e.basis = basisName(bases);
  return e;
}

void compareModels(const Model& a, const Model& b, int samples, std::mt19937& rng) {
  REQUIRE(a.elements.size() == b.elements.size());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (size_t e = 0; e < a.elements.size(); ++e) {
    CHECK(a.elements[e].coordinates() == b.elements[e].coordinates());
    CHECK(a.elements[e].degrees() == b.elements[e].degrees());
    for (int s = 0; s < samples; ++s) {
      const Eigen::Vector3d xi(u(rng), u(rng), u(rng));
      const Eigen::Vector3d qa = a.elements[e].components(xi), qb = b.elements[e].components(xi);
      const Eigen::Vector3d xa = a.elements[e].worldFromXi(xi), xb = b.elements[e].worldFromXi(xi);
      const double err = std::max((qa - qb).norm() / std::max(1.0, qa.norm()),
                                  (xa - xb).norm() / std::max(1.0, xa.norm()));
      worst = std::max(worst, err);
      CAPTURE(e, xi.transpose(), xa.transpose(), xb.transpose());
      REQUIRE(err < 1e-12);
    }
  }
  for (const Field& fa : a.fields) {
    if (fa.representation != FieldRepresentation::Bernstein) continue;
    const Field* fb = b.findField(fa.name);
    CAPTURE(fa.name);
    REQUIRE(fb != nullptr);
    REQUIRE(fb->components == fa.components);
    for (size_t e = 0; e < a.elements.size(); ++e)
      for (int s = 0; s < samples; ++s) {
        const Eigen::Vector3d xi(u(rng), u(rng), u(rng));
        double va[9], vb[9];
        const bool da = fa.evaluate(static_cast<int>(e), xi, va);
        REQUIRE(fb->evaluate(static_cast<int>(e), xi, vb) == da);
        if (!da) continue;
        for (int c = 0; c < fa.components; ++c) {
          CAPTURE(e, c, va[c], vb[c]);
          REQUIRE(std::abs(va[c] - vb[c]) < 1e-12 * std::max(1.0, std::abs(va[c])));
        }
      }
  }
  std::printf("EX round trip %-12s %zu elements, worst relative geometry error %.2e\n",
              a.name.c_str(), a.elements.size(), worst);
}

Model roundTrip(const Model& m, std::vector<std::string>& skipped) {
  const auto file = tempDir() / (m.name + ".exf");
  const Status s = writeExModel(m, file, &skipped);
  if (!s) FAIL(s.error());
  Result<Model> back = readExModel({file});
  if (!back) FAIL(back.error());
  back.value().name = m.name;
  return std::move(back.value());
}

}  // namespace

TEST_CASE("EX writer round trip: prolate bicubic-linear and tricubic elements", "[formats]") {
  std::mt19937 rng(2026);
  Model m;
  m.name = "synthetic_prolate";
  for (int i = 0; i < 3; ++i) m.elements.push_back(prolateBicubicLinear(rng));
  // A field of mixed degree and a grid field, which EX cannot hold.
  Field f;
  f.name = "fibres";
  f.components = 2;
  f.componentNames = {"fibre angle", "sheet angle"};
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int e = 0; e < 3; ++e) {
    BernsteinVolume v({2, 0, 3}, 2);
    for (double& c : v.coeffs()) c = u(rng);
    f.bernstein.push_back(v);
  }
  m.fields.push_back(f);
  Field g;
  g.name = "strain";
  g.representation = FieldRepresentation::Grid;
  g.grid.resize(3);
  for (auto& s : g.grid) s.values.assign(8, 0.5);
  m.fields.push_back(g);

  std::vector<std::string> skipped;
  const Model back = roundTrip(m, skipped);
  CHECK(skipped == std::vector<std::string>{"strain"});
  CHECK(back.elements[0].basis == "c.Hermite*c.Hermite*l.Lagrange");
  CHECK(back.elements[0].coordinates().focus == 35.25);
  REQUIRE(back.findField("fibres") != nullptr);
  CHECK(back.findField("fibres")->componentNames == f.componentNames);
  CHECK(back.findField("strain") == nullptr);
  compareModels(m, back, 40, rng);

  Model t;
  t.name = "synthetic_tricubic";
  t.elements.push_back(test::distortedTricubic(rng, 0.1, 2.0));
  // A Lagrange-born element of mixed degree.
  BernsteinVolume lv({1, 2, 3}, 3);
  for (int k = 0; k <= 3; ++k)
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 1; ++i) {
        lv.at(i, j, k, 0) = i + 0.05 * u(rng);
        lv.at(i, j, k, 1) = j / 2.0 + 0.05 * u(rng);
        lv.at(i, j, k, 2) = k / 3.0 + 0.05 * u(rng);
      }
  Element le({}, lv);
  le.basis = "l.Lagrange*q.Lagrange*c.Lagrange";
  t.elements.push_back(le);
  skipped.clear();
  const Model tb = roundTrip(t, skipped);
  CHECK(skipped.empty());
  CHECK(tb.elements[0].basis == "c.Hermite*c.Hermite*c.Hermite");
  CHECK(tb.elements[1].basis == "l.Lagrange*q.Lagrange*c.Lagrange");
  compareModels(t, tb, 40, rng);
}

TEST_CASE("EX writer round trip: built-in heart and tongue", "[formats]") {
  std::mt19937 rng(11);
  for (const char* name : {"heart", "tongue"}) {
    Result<Model> m = makeBuiltinModel(name);
    REQUIRE(m.ok());
    m.value().name = name;
    std::vector<std::string> skipped;
    const Model back = roundTrip(m.value(), skipped);
    CAPTURE(name);
    size_t grids = 0;
    for (const Field& f : m.value().fields) grids += f.representation == FieldRepresentation::Grid;
    CHECK(skipped.size() == grids);
    CHECK(back.fields.size() == m.value().fields.size() - grids);
    compareModels(m.value(), back, 8, rng);
    CHECK(std::abs(modelVolume(back) - modelVolume(m.value())) < 1e-10 * modelVolume(m.value()));
  }
}

TEST_CASE("EX writer refuses mixed coordinate systems and writes atomically", "[formats]") {
  std::mt19937 rng(3);
  Model m;
  m.name = "mixed";
  m.elements.push_back(prolateBicubicLinear(rng));
  m.elements.push_back(test::distortedTricubic(rng, 0.05));
  const auto file = tempDir() / "mixed.exf";
  std::filesystem::remove(file);
  const Status s = writeExModel(m, file);
  REQUIRE_FALSE(s.ok());
  CHECK(s.error().find("mixed.exf") != std::string::npos);
  CHECK(s.error().find("element 2") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(file));
}
