// VTK .vtu Lagrange hexahedra: the real gmsh/meshio files of tests/data/vtu, and write→read
// round trips (ASCII and binary-zlib, VTK 8 and VTK 9 node numbering). The encodings the writer
// does not produce and bad input are in test_vtu_reader.cpp.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <zlib.h>

#include "core/basis_conversion.h"
#include "core/builtin.h"
#include "core/model.h"
#include "formats/atomic_file.h"
#include "formats/base64.h"
#include "formats/vtu.h"
#include "tests/core/test_elements.h"
#include "tests/formats/vtu_test_util.h"

using namespace xiray;

using test::compareModels;
using test::slurp;
using test::tempDir;
using test::tricubicModel;
using test::writeTemp;

TEST_CASE("VTK Lagrange hexahedron node numbering", "[formats]") {
  // Every (i, j, k) gets a distinct index in 0..(n1+1)(n2+1)(n3+1)-1, for both numberings.
  for (int n1 = 1; n1 <= 3; ++n1)
    for (int n2 = 1; n2 <= 3; ++n2)
      for (int n3 = 1; n3 <= 3; ++n3)
        for (VtuNodeOrdering o : {VtuNodeOrdering::Vtk8, VtuNodeOrdering::Vtk9}) {
          const std::array<int, 3> order{n1, n2, n3};
          const int count = (n1 + 1) * (n2 + 1) * (n3 + 1);
          std::vector<int> seen(size_t(count), 0);
          for (int k = 0; k <= n3; ++k)
            for (int j = 0; j <= n2; ++j)
              for (int i = 0; i <= n1; ++i) {
                const int idx = lagrangeHexPointIndex(i, j, k, order, o);
                REQUIRE(idx >= 0);
                REQUIRE(idx < count);
                ++seen[size_t(idx)];
              }
          for (int s : seen) REQUIRE(s == 1);
        }
  // Values from VTK's documentation of the order-2 hexahedron (VTK 9): corners 0..7, the
  // ξ3-edge at corner (1,1) holds node 18 and the one at corner (0,1) node 19; VTK 8 swaps them.
  const std::array<int, 3> two{2, 2, 2};
  CHECK(lagrangeHexPointIndex(2, 2, 0, two, VtuNodeOrdering::Vtk9) == 2);
  CHECK(lagrangeHexPointIndex(1, 0, 0, two, VtuNodeOrdering::Vtk9) == 8);
  CHECK(lagrangeHexPointIndex(2, 1, 0, two, VtuNodeOrdering::Vtk9) == 9);
  CHECK(lagrangeHexPointIndex(1, 2, 0, two, VtuNodeOrdering::Vtk9) == 10);
  CHECK(lagrangeHexPointIndex(0, 1, 0, two, VtuNodeOrdering::Vtk9) == 11);
  CHECK(lagrangeHexPointIndex(0, 0, 1, two, VtuNodeOrdering::Vtk9) == 16);
  CHECK(lagrangeHexPointIndex(2, 0, 1, two, VtuNodeOrdering::Vtk9) == 17);
  CHECK(lagrangeHexPointIndex(2, 2, 1, two, VtuNodeOrdering::Vtk9) == 18);
  CHECK(lagrangeHexPointIndex(0, 2, 1, two, VtuNodeOrdering::Vtk9) == 19);
  CHECK(lagrangeHexPointIndex(2, 2, 1, two, VtuNodeOrdering::Vtk8) == 19);
  CHECK(lagrangeHexPointIndex(0, 2, 1, two, VtuNodeOrdering::Vtk8) == 18);
  CHECK(lagrangeHexPointIndex(0, 1, 1, two, VtuNodeOrdering::Vtk9) == 20);  // face ξ1 = 0
  CHECK(lagrangeHexPointIndex(1, 1, 1, two, VtuNodeOrdering::Vtk9) == 26);  // body
}

TEST_CASE("gmsh cubed-sphere shells: cell count and volume", "[formats]") {
  struct Case {
    const char* file;
    double volume;
  };
  for (const Case& c : {Case{"shell_cubed_sphere_o2_lagrange.vtu", 2.04361},
                        Case{"shell_cubed_sphere_o3_lagrange.vtu", 2.04426}}) {
    CAPTURE(c.file);
    const std::filesystem::path path = std::filesystem::path(XIRAY_TEST_DATA_DIR) / "vtu" / c.file;
    Result<Model> m = readVtuModel(path);
    if (!m) FAIL(m.error());
    CHECK(m->elements.size() == 192);
    const double volume = modelVolume(*m, 4);
    CAPTURE(volume);
    CHECK(std::abs(volume - c.volume) <= 1e-5 * c.volume);
    for (const Element& e : m->elements) CHECK(minJacobianDeterminant(e, 4) > 0.0);
  }
}

TEST_CASE("VTU round trip of tricubic elements and fields, ASCII and binary", "[formats]") {
  const Model original = tricubicModel();
  for (auto encoding : {VtuWriteOptions::Encoding::Ascii, VtuWriteOptions::Encoding::BinaryZlib}) {
    const bool ascii = encoding == VtuWriteOptions::Encoding::Ascii;
    CAPTURE(ascii);
    const std::filesystem::path path = tempDir() / (ascii ? "tricubic_ascii.vtu" : "tricubic_zlib.vtu");
    REQUIRE(writeVtuModel(original, path, 3, {encoding, false}).ok());
    Result<Model> back = readVtuModel(path);
    if (!back) FAIL(back.error());
    CHECK(back->elements.size() == 4);
    CHECK(back->elements[0].degrees() == Degrees{3, 3, 3});
    CHECK(back->findField("fibre")->componentNames == std::vector<std::string>{"x", "y", "z"});
    double geometryError = 0, fieldError = 0;
    compareModels(original, *back, geometryError, fieldError);
    CAPTURE(geometryError, fieldError);
    CHECK(geometryError < 1e-12);
    CHECK(fieldError < 1e-12);
    const std::string text = slurp(path);
    CHECK(text.find(ascii ? "format=\"ascii\"" : "compressor=\"vtkZLibDataCompressor\"") !=
          std::string::npos);
  }
  // Order 2 cannot hold a cubic exactly: the round trip must differ (the test can fail).
  const std::filesystem::path path = tempDir() / "tricubic_o2.vtu";
  REQUIRE(writeVtuModel(original, path, 2).ok());
  Result<Model> back = readVtuModel(path);
  REQUIRE(back.ok());
  double geometryError = 0, fieldError = 0;
  compareModels(original, *back, geometryError, fieldError);
  CAPTURE(geometryError, fieldError);
  CHECK(geometryError > 1e-6);
}

TEST_CASE("VTU round trip of the built-in tongue", "[formats]") {
  Result<Model> tongue = makeBuiltinModel("tongue");
  if (!tongue) FAIL(tongue.error());
  const std::filesystem::path path = tempDir() / "tongue.vtu";
  REQUIRE(writeVtuModel(*tongue, path, 3, {VtuWriteOptions::Encoding::BinaryZlib, false}).ok());
  Result<Model> back = readVtuModel(path);
  if (!back) FAIL(back.error());
  CHECK(back->elements.size() == tongue->elements.size());
  CHECK(back->fields.size() == tongue->fields.size());
  double geometryError = 0, fieldError = 0;
  compareModels(*tongue, *back, geometryError, fieldError);
  CAPTURE(geometryError, fieldError);
  CHECK(geometryError < 1e-12);
  CHECK(fieldError < 1e-12);
  CHECK(std::abs(modelVolume(*back) - modelVolume(*tongue)) < 1e-12 * modelVolume(*tongue));
}

TEST_CASE("VTU writer approximates the prolate spheroidal built-in heart", "[formats]") {
  // Curvilinear elements are sampled in world space, so the VTU is an interpolation whose
  // accuracy grows with the order (order 1 loses 40 % of the volume, order 3 is within 0.2 %).
  Result<Model> heart = makeBuiltinModel("heart");
  if (!heart) FAIL(heart.error());
  const double exact = modelVolume(*heart);
  double previousError = 1e300;
  for (int order : {1, 2, 3}) {
    CAPTURE(order);
    Result<std::string> text = vtuModelToString(*heart, order, {});
    REQUIRE(text.ok());
    Result<Model> back = readVtuModelFromBuffer(*text, "heart.vtu");
    if (!back) FAIL(back.error());
    CHECK(back->elements.size() == heart->elements.size());
    CHECK(back->fields.size() == heart->fields.size());
    const double error = std::abs(modelVolume(*back) - exact) / exact;
    CAPTURE(error);
    CHECK(error < previousError);
    if (order == 3) CHECK(error < 5e-3);
    previousError = error;
  }
}

TEST_CASE("VTU VTK 8 (version 1.0) and VTK 9 (version 2.2) node numberings", "[formats]") {
  Model one = tricubicModel();
  one.elements.resize(1);
  for (Field& f : one.fields) f.bernstein.resize(1);
  for (int order : {2, 3}) {
    CAPTURE(order);
    const std::filesystem::path oldPath = tempDir() / ("ordering_v1_o" + std::to_string(order) + ".vtu");
    const std::filesystem::path newPath = tempDir() / ("ordering_v22_o" + std::to_string(order) + ".vtu");
    REQUIRE(writeVtuModel(one, oldPath, order, {VtuWriteOptions::Encoding::Ascii, true}).ok());
    REQUIRE(writeVtuModel(one, newPath, order, {VtuWriteOptions::Encoding::Ascii, false}).ok());
    const std::string oldText = slurp(oldPath), newText = slurp(newPath);
    const std::string oldTag = "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\"";
    const std::string newTag = "<VTKFile type=\"UnstructuredGrid\" version=\"2.2\"";
    REQUIRE(oldText.find(oldTag) != std::string::npos);
    CHECK(newText.find(newTag) != std::string::npos);
    CHECK(oldText != newText);  // the point lists differ
    Result<Model> a = readVtuModel(oldPath), b = readVtuModel(newPath);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    double geometryError = 0, fieldError = 0;
    compareModels(*a, *b, geometryError, fieldError);
    CAPTURE(geometryError, fieldError);
    CHECK(geometryError < 1e-13);
    CHECK(fieldError < 1e-13);
    // The same old file read with the new numbering is a different element.
    std::string relabelled = oldText;
    relabelled.replace(relabelled.find(oldTag), oldTag.size(), newTag);
    Result<Model> wrong = readVtuModel(writeTemp("ordering_relabelled.vtu", relabelled));
    REQUIRE(wrong.ok());
    compareModels(*a, *wrong, geometryError, fieldError);
    CAPTURE(geometryError);
    CHECK(geometryError > 1e-4);
  }
}
