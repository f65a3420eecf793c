// EX reader against the real models in tests/data/ex (reference values: tests/data/PROVENANCE.md).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>

#include "core/model.h"
#include "formats/ex_reader.h"

using namespace xiray;

namespace {

std::filesystem::path exDir() { return std::filesystem::path(XIRAY_TEST_DATA_DIR) / "ex"; }

Model readOrFail(const std::vector<std::filesystem::path>& files, const ExReadOptions& o = {}) {
  Result<Model> m = readExModel(files, o);
  if (!m) FAIL(m.error());
  return std::move(m.value());
}

struct Case {
  const char* name;
  std::vector<const char*> files;
  size_t elements;
  size_t nodes;
  double volume;
  int gauss;
};

}  // namespace

TEST_CASE("EX models read with the element and node counts and volumes of PROVENANCE.md",
          "[formats]") {
  const std::vector<Case> cases = {
      {"prolate_heart",
       {"prolate_heart_bicubic_linear_60/prolate_heart.exfile"},
       60,
       99,
       199205.30541176599,
       4},
      // Element file first on purpose: the reader must read nodes before elements.
      {"cap_lv_16",
       {"cap_lv_16/globalhermiteparam.exelem", "cap_lv_16/heartmodel.exnode"},
       16,
       40,
       135576.084132,
       4},
      {"figure8", {"figure8_tricubic_hermite_7/figure8.exfile"}, 7, 24, 31.445204155883715, 3},
      {"cube_tricubic", {"cube_tricubic_lagrange_1/cube_tricubic_deformed.exfile"}, 1, 64, 1.0, 4},
      {"nerve_box", {"nerve_box_ex3_general_maps/nerve_box.exf"}, 2, 3, 0.08, 4},
      {"cylinder_texture",
       {"cylinder_texture_ex2_versions/cylinder_texture.ex2"},
       2,
       8,
       std::numbers::pi * (0.25 - 0.16),
       4},
      {"twohermitecubes",
       {"two_cubes_hermite/twohermitecubes_noscalefactors.exfile"},
       2,
       12,
       2.0,
       4},
      {"two_cubes_nocross", {"two_cubes_hermite/two_cubes_hermite_nocross.ex2"}, 2, 12, 2.0, 4},
  };
  for (const Case& c : cases) {
    std::vector<std::filesystem::path> files;
    for (const char* f : c.files) files.push_back(exDir() / f);
    CAPTURE(c.name);
    const Model m = readOrFail(files);
    CHECK(m.elements.size() == c.elements);
    CHECK(m.nodeCount == c.nodes);
    const double v = modelVolume(m, c.gauss);
    const double rel = std::abs(v - c.volume) / c.volume;
    std::printf("EX volume %-18s %.12f reference %.12f relative error %.2e\n", c.name, v, c.volume,
                rel);
    CAPTURE(v, c.volume);
    // The CAP LV reference is given to 12 significant digits only.
    CHECK(rel < (std::string(c.name) == "cap_lv_16" ? 1e-11 : 1e-9));
  }
}

TEST_CASE("EX prolate heart: bases, fields and the θ wrap", "[formats]") {
  const Model m = readOrFail({exDir() / "prolate_heart_bicubic_linear_60/prolate_heart.exfile"});
  REQUIRE(m.elements.size() == 60);
  CHECK(m.elements[0].basis == "c.Hermite*c.Hermite*l.Lagrange");
  CHECK(m.elements[0].coordinates().type == CoordinateSystemType::ProlateSpheroidal);
  CHECK(m.elements[0].coordinates().focus == 35.25);
  CHECK(m.elements[0].degrees() == Degrees{3, 3, 1});
  const Field* fibres = m.findField("fibres");
  REQUIRE(fibres != nullptr);
  CHECK(fibres->components == 3);
  CHECK(fibres->componentNames ==
        std::vector<std::string>{"fibre angle", "imbrication angle", "sheet angle"});
  // θ wrap (decreasing in xi1): θ never increases along ξ1 in any element, and the step
  // across an element is below π (no element folds the long way round).
  for (size_t e = 0; e < m.elements.size(); ++e) {
    for (double x2 : {0.25, 0.75}) {
      const double t0 = m.elements[e].components({0.0, x2, 0.5})[2];
      const double t1 = m.elements[e].components({1.0, x2, 0.5})[2];
      CAPTURE(e, x2, t0, t1);
      CHECK(t1 < t0);
      CHECK(t0 - t1 < std::numbers::pi);
    }
  }
}

TEST_CASE("EX cylinder_texture: θ runs 0→π then π→2π, u uses the seam version", "[formats]") {
  const Model m = readOrFail({exDir() / "cylinder_texture_ex2_versions/cylinder_texture.ex2"});
  REQUIRE(m.elements.size() == 2);
  CHECK(m.elements[0].coordinates().type == CoordinateSystemType::CylindricalPolar);
  const double pi = std::numbers::pi;
  CHECK(m.elements[0].components({0, 0.5, 0.5})[1] == Approx(0.0).margin(1e-14));
  CHECK(m.elements[0].components({1, 0.5, 0.5})[1] == Approx(pi).epsilon(1e-14));
  CHECK(m.elements[1].components({0, 0.5, 0.5})[1] == Approx(pi).epsilon(1e-14));
  CHECK(m.elements[1].components({1, 0.5, 0.5})[1] == Approx(2 * pi).epsilon(1e-14));
  CHECK(m.elements[1].components({0.5, 0.5, 0.5})[1] == Approx(1.5 * pi).epsilon(1e-14));
  const Field* tex = m.findField("texture_coordinates");
  REQUIRE(tex != nullptr);
  double u[3];
  for (int e = 0; e < 2; ++e)
    for (double x1 : {0.0, 0.3, 1.0}) {
      REQUIRE(tex->evaluate(e, {x1, 0.4, 0.6}, u));
      CAPTURE(e, x1);
      CHECK(u[0] == Approx(0.5 * e + 0.5 * x1).margin(1e-14));
    }
}

TEST_CASE("EX twohermitecubes evaluates to the closed forms of zinc's test", "[formats]") {
  const Model m = readOrFail({exDir() / "two_cubes_hermite/twohermitecubes_noscalefactors.exfile"});
  REQUIRE(m.elements.size() == 2);
  CHECK(m.elements[0].basis == "c.Hermite*c.Hermite*c.Hermite");
  const Field* pressure = m.findField("pressure");
  REQUIRE(pressure != nullptr);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int e = 0; e < 2; ++e)
    for (int s = 0; s < 50; ++s) {
      const Eigen::Vector3d xi(u(rng), u(rng), u(rng));
      const Eigen::Vector3d x = m.elements[e].worldFromXi(xi);
      CAPTURE(e, xi.transpose(), x.transpose());
      CHECK(std::abs(x[0] - (e + xi[0])) < 1e-12);
      CHECK(std::abs(x[1] - xi[1]) < 1e-12);
      CHECK(std::abs(x[2] - xi[2]) < 1e-12);
      double p = 0;
      REQUIRE(pressure->evaluate(e, xi, &p));
      CHECK(std::abs(p - (80000 + 10000 * e + 10000 * xi[0])) < 1e-12 * 1e5);
    }
}

TEST_CASE("EX cube_tricubic_deformed: deformed field as geometry", "[formats]") {
  const auto file = exDir() / "cube_tricubic_lagrange_1/cube_tricubic_deformed.exfile";
  const Model m = readOrFail({file});
  REQUIRE(m.findField("deformed") != nullptr);
  REQUIRE(m.findField("temperature") != nullptr);
  CHECK(m.elements[0].basis == "c.Lagrange*c.Lagrange*c.Lagrange");
  CHECK(m.findField("temperature")->bernstein[0].degrees() == Degrees{1, 1, 1});
  ExReadOptions o;
  o.geometryField = "deformed";
  const Model d = readOrFail({file}, o);
  const double v = modelVolume(d, 4);
  const double ref = 1.3298844582623588;
  std::printf("EX volume %-18s %.12f reference %.12f relative error %.2e\n", "cube_deformed", v,
              ref, std::abs(v - ref) / ref);
  CHECK(std::abs(v - ref) / ref < 1e-9);
  REQUIRE(d.findField("coordinates") != nullptr);
  CHECK(d.findField("deformed") == nullptr);
}

TEST_CASE("EX reader accepts gzip-compressed files", "[formats]") {
  const auto dir = std::filesystem::temp_directory_path() / "xiray_ex_gzip";
  std::filesystem::create_directories(dir);
  const auto src = exDir() / "figure8_tricubic_hermite_7/figure8.exfile";
  const auto gz = dir / "figure8.exfile.gz";
  const std::string cmd = "gzip -c '" + src.string() + "' > '" + gz.string() + "'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const Model a = readOrFail({src}), b = readOrFail({gz});
  REQUIRE(a.elements.size() == b.elements.size());
  CHECK(modelVolume(a, 3) == modelVolume(b, 3));
  // A gzip-compressed legacy pair, element file first.
  for (const char* f : {"globalhermiteparam.exelem", "heartmodel.exnode"}) {
    const std::string c = "gzip -c '" + (exDir() / "cap_lv_16" / f).string() + "' > '" +
                          (dir / (std::string(f) + ".gz")).string() + "'";
    REQUIRE(std::system(c.c_str()) == 0);
  }
  const Model cap =
      readOrFail({dir / "globalhermiteparam.exelem.gz", dir / "heartmodel.exnode.gz"});
  CHECK(cap.elements.size() == 16);
  CHECK(cap.nodeCount == 40);
  CHECK(std::abs(modelVolume(cap) - 135576.084132) < 1e-6);
  // A corrupt gzip stream is an error naming the file.
  std::string bytes;
  {
    std::ifstream in(gz, std::ios::binary);
    bytes.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  const auto bad = dir / "corrupt.exfile.gz";
  std::ofstream(bad, std::ios::binary) << bytes.substr(0, bytes.size() / 2) << "garbage";
  const Result<Model> broken = readExModel({bad});
  REQUIRE_FALSE(broken.ok());
  CHECK(broken.error().find("corrupt.exfile.gz") != std::string::npos);
  std::filesystem::remove_all(dir);
}
