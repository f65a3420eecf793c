// VTK .vtu Lagrange hexahedra: the real gmsh/meshio files of tests/data/vtu, write→read round
// trips (ASCII and binary-zlib, VTK 8 and VTK 9 node numbering), hand-built files for the encodings
// the writer does not produce (appended raw and base64, UInt32 headers, linear hexahedra,
// anisotropic HigherOrderDegrees), and rejection of every kind of bad input with a message that
// names the file.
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

using namespace xiray;

namespace {

std::filesystem::path tempDir() {
  const std::filesystem::path dir =
      std::filesystem::path(XIRAY_BINARY_DIR) / "test_output" / "vtu";
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = tempDir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// A random tricubic Bernstein volume with `components` values.
BernsteinVolume randomVolume(std::mt19937& rng, Degrees degrees, int components) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BernsteinVolume v(degrees, components);
  for (double& c : v.coeffs()) c = u(rng);
  return v;
}

/// Four distorted tricubic rectangular cartesian elements with a tricubic scalar field and a
/// vector field of degrees (1, 2, 2).
Model tricubicModel() {
  std::mt19937 rng(7);
  Model m;
  m.name = "tricubic";
  for (int e = 0; e < 4; ++e) {
    Element element = test::distortedTricubic(rng, 0.15, 1.0 + 0.5 * e);
    m.elements.push_back(element);
  }
  Field scalar;
  scalar.name = "temperature";
  scalar.components = 1;
  Field vector;
  vector.name = "fibre";
  vector.components = 3;
  vector.componentNames = {"x", "y", "z"};
  for (int e = 0; e < 4; ++e) {
    scalar.bernstein.push_back(randomVolume(rng, {3, 3, 3}, 1));
    vector.bernstein.push_back(randomVolume(rng, {1, 2, 2}, 3));
  }
  m.fields = {scalar, vector};
  return m;
}

/// Largest |X_a(ξ) − X_b(ξ)| / diameter and largest field difference over random ξ.
void compareModels(const Model& a, const Model& b, double& geometryError, double& fieldError) {
  REQUIRE(a.elements.size() == b.elements.size());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  geometryError = fieldError = 0.0;
  for (size_t e = 0; e < a.elements.size(); ++e)
    for (int s = 0; s < 50; ++s) {
      const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      const double d = a.elements[e].worldFromXi(xi).norm() + a.elements[e].diameter();
      geometryError = std::max(
          geometryError,
          (a.elements[e].worldFromXi(xi) - b.elements[e].worldFromXi(xi)).norm() / d);
      for (const Field& fa : a.fields) {
        const Field* fb = b.findField(fa.name);
        REQUIRE(fb != nullptr);
        REQUIRE(fb->components == fa.components);
        double va[kMaxComponents], vb[kMaxComponents];
        REQUIRE(fa.evaluate(int(e), xi, va));
        REQUIRE(fb->evaluate(int(e), xi, vb));
        for (int c = 0; c < fa.components; ++c)
          fieldError = std::max(fieldError, std::abs(va[c] - vb[c]) / (1.0 + std::abs(va[c])));
      }
    }
}

std::string slurp(const std::filesystem::path& p) {
  Result<std::string> s = readFile(p);
  REQUIRE(s.ok());
  return *s;
}

}  // namespace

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

namespace {

/// Little-endian bytes of values of type T.
template <typename T>
std::vector<std::uint8_t> bytesOf(const std::vector<T>& v) {
  std::vector<std::uint8_t> b(v.size() * sizeof(T));
  if (!v.empty()) std::memcpy(b.data(), v.data(), b.size());
  return b;
}

template <typename H>
std::vector<std::uint8_t> withHeader(const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> out = bytesOf(std::vector<H>{H(data.size())});
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

/// vtkZLibDataCompressor blocks (header UInt64) of `data` with the given block size.
std::string zlibBase64(const std::vector<std::uint8_t>& data, size_t blockSize) {
  const size_t blocks = (data.size() + blockSize - 1) / blockSize;
  std::vector<std::uint64_t> header{blocks, blockSize, data.size() % blockSize};
  std::vector<std::uint8_t> payload;
  for (size_t b = 0; b < blocks; ++b) {
    const size_t size = std::min(blockSize, data.size() - b * blockSize);
    uLongf n = compressBound(uLong(size));
    std::vector<std::uint8_t> out(n);
    REQUIRE(compress2(out.data(), &n, data.data() + b * blockSize, uLong(size), 9) == Z_OK);
    header.push_back(n);
    payload.insert(payload.end(), out.begin(), out.begin() + std::ptrdiff_t(n));
  }
  return encodeBase64(bytesOf(header)) + encodeBase64(payload);
}

/// X(ξ) of an anisotropic polynomial map of degrees (1, 2, 3).
Eigen::Vector3d anisotropicMap(const Eigen::Vector3d& xi) {
  return {2.0 * xi[0] + 0.1 * xi[1] * xi[1], 1.0 + xi[1] + 0.2 * xi[2] * xi[2] * xi[2],
          3.0 * xi[2] - 0.3 * xi[0] * xi[1] * xi[1] * xi[2]};
}

}  // namespace

TEST_CASE("VTU appended raw and base64 data, UInt32 headers, linear hexahedra, "
          "HigherOrderDegrees", "[formats]") {
  // One linear hexahedron (the unit cube scaled by (2, 3, 4)) and one Lagrange hexahedron of
  // degrees (1, 2, 3) from HigherOrderDegrees, with a point field f = x + 2y.
  const std::array<int, 3> order{1, 2, 3};
  // VTK_HEXAHEDRON corner order = the Lagrange numbering of order 1.
  std::vector<double> xyz(8 * 3, 0.0);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        const int l = lagrangeHexPointIndex(i, j, k, {1, 1, 1}, VtuNodeOrdering::Vtk9);
        xyz[size_t(l) * 3 + 0] = 2.0 * i;
        xyz[size_t(l) * 3 + 1] = 3.0 * j;
        xyz[size_t(l) * 3 + 2] = 4.0 * k;
      }
  const int second = (order[0] + 1) * (order[1] + 1) * (order[2] + 1);
  xyz.resize(size_t(8 + second) * 3);
  for (int k = 0; k <= order[2]; ++k)
    for (int j = 0; j <= order[1]; ++j)
      for (int i = 0; i <= order[0]; ++i) {
        const int l = lagrangeHexPointIndex(i, j, k, order, VtuNodeOrdering::Vtk9);
        const Eigen::Vector3d x = anisotropicMap({double(i) / order[0], double(j) / order[1],
                                                  double(k) / order[2]});
        for (int a = 0; a < 3; ++a) xyz[size_t(8 + l) * 3 + size_t(a)] = x[a];
      }
  const int points = 8 + second;
  std::vector<double> f;
  for (int p = 0; p < points; ++p) f.push_back(xyz[size_t(p) * 3] + 2.0 * xyz[size_t(p) * 3 + 1]);
  std::vector<std::int64_t> conn;
  for (int p = 0; p < points; ++p) conn.push_back(p);
  const std::vector<std::int32_t> offsets{8, points};
  const std::vector<std::uint8_t> types{12, 72};
  const std::vector<double> degrees{1, 1, 1, 1, 2, 3};

  const std::vector<std::vector<std::uint8_t>> arrays{
      bytesOf(f), bytesOf(degrees), bytesOf(xyz), bytesOf(conn), bytesOf(offsets), bytesOf(types)};
  auto document = [&](const std::string& header, const std::vector<size_t>& offsetsInBlock,
                      const std::string& encoding, const std::string& block) {
    auto da = [&](const char* type, const char* name, int components, size_t a) {
      return std::string("<DataArray type=\"") + type + "\" Name=\"" + name +
             "\" NumberOfComponents=\"" + std::to_string(components) +
             "\" format=\"appended\" offset=\"" + std::to_string(offsetsInBlock[a]) + "\"/>\n";
    };
    return "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"2.2\" "
           "byte_order=\"LittleEndian\" " + header + ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" +
           std::to_string(points) + "\" NumberOfCells=\"2\">\n<PointData>\n" +
           da("Float64", "f", 1, 0) + "</PointData>\n<CellData HigherOrderDegrees=\"deg\">\n" +
           da("Float64", "deg", 3, 1) + "</CellData>\n<Points>\n" + da("Float64", "P", 3, 2) +
           "</Points>\n<Cells>\n" + da("Int64", "connectivity", 1, 3) +
           da("Int32", "offsets", 1, 4) + da("UInt8", "types", 1, 5) +
           "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"" + encoding +
           "\">\n   _" + block + "\n</AppendedData>\n</VTKFile>\n";
  };
  // Raw, UInt32 headers, no compression.
  std::string raw;
  std::vector<size_t> rawOffsets;
  for (const auto& a : arrays) {
    rawOffsets.push_back(raw.size());
    const std::vector<std::uint8_t> b = withHeader<std::uint32_t>(a);
    raw.append(b.begin(), b.end());
  }
  // Base64, UInt64 headers, zlib blocks of 64 bytes (several blocks per array).
  std::string b64;
  std::vector<size_t> b64Offsets;
  for (const auto& a : arrays) {
    b64Offsets.push_back(b64.size());
    b64 += zlibBase64(a, 64);
  }
  struct Variant {
    const char* name;
    std::string text;
  };
  for (const Variant& v :
       {Variant{"appended_raw.vtu", document("header_type=\"UInt32\"", rawOffsets, "raw", raw)},
        Variant{"appended_b64_zlib.vtu",
                document("header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\"",
                         b64Offsets, "base64", b64)}}) {
    CAPTURE(v.name);
    Result<Model> m = readVtuModel(writeTemp(v.name, v.text));
    if (!m) FAIL(m.error());
    REQUIRE(m->elements.size() == 2);
    CHECK(m->elements[0].degrees() == Degrees{1, 1, 1});
    CHECK(m->elements[1].degrees() == Degrees{1, 2, 3});
    CHECK(std::abs(elementVolume(m->elements[0]) - 24.0) < 1e-12);
    const Field* field = m->findField("f");
    REQUIRE(field != nullptr);
    CHECK(m->findField("deg") == nullptr);  // the degrees array is not a field
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double worst = 0.0;
    for (int s = 0; s < 100; ++s) {
      const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      const int e = s % 2;
      const Eigen::Vector3d expect =
          e == 0 ? Eigen::Vector3d(2 * xi[0], 3 * xi[1], 4 * xi[2]) : anisotropicMap(xi);
      const Eigen::Vector3d got = m->elements[size_t(e)].worldFromXi(xi);
      worst = std::max(worst, (got - expect).norm());
      double value = 0.0;
      REQUIRE(field->evaluate(e, xi, &value));
      worst = std::max(worst, std::abs(value - (expect[0] + 2 * expect[1])));
    }
    CAPTURE(worst);
    CHECK(worst < 1e-13);
  }
}

TEST_CASE("VTU files with several pieces", "[formats]") {
  Model two = tricubicModel();
  two.elements.resize(2);
  for (Field& f : two.fields) f.bernstein.resize(2);
  Result<std::string> text = vtuModelToString(two, 3, {});
  REQUIRE(text.ok());
  // Repeat the piece: the model holds both copies, fields included.
  const size_t begin = text->find("    <Piece");
  const size_t end = text->find("    </Piece>\n") + 13;
  REQUIRE(begin != std::string::npos);
  std::string doubled = *text;
  doubled.insert(end, text->substr(begin, end - begin));
  Result<Model> m = readVtuModelFromBuffer(doubled, "pieces.vtu");
  if (!m) FAIL(m.error());
  REQUIRE(m->elements.size() == 4);
  CHECK(m->nodeCount == 2 * 2 * 64);
  Model expect = two;
  expect.elements.insert(expect.elements.end(), two.elements.begin(), two.elements.end());
  for (size_t f = 0; f < expect.fields.size(); ++f)
    expect.fields[f].bernstein.insert(expect.fields[f].bernstein.end(),
                                      two.fields[f].bernstein.begin(),
                                      two.fields[f].bernstein.end());
  double geometryError = 0, fieldError = 0;
  compareModels(expect, *m, geometryError, fieldError);
  CAPTURE(geometryError, fieldError);
  CHECK(geometryError < 1e-12);
  CHECK(fieldError < 1e-12);
}

TEST_CASE("VTU point data NaN makes a field undefined on the cells that use the point",
          "[formats]") {
  Model m = tricubicModel();
  m.fields[0].bernstein[2] = BernsteinVolume();  // undefined on element 2
  const std::filesystem::path path = tempDir() / "partial_field.vtu";
  REQUIRE(writeVtuModel(m, path).ok());
  Result<Model> back = readVtuModel(path);
  REQUIRE(back.ok());
  const Field* f = back->findField("temperature");
  REQUIRE(f != nullptr);
  CHECK(f->definedOn(0));
  CHECK(f->definedOn(1));
  CHECK_FALSE(f->definedOn(2));
  CHECK(f->definedOn(3));
}

TEST_CASE("VTU reader refuses bad input with a message naming the file", "[formats]") {
  Model small = tricubicModel();
  small.elements.resize(2);
  for (Field& f : small.fields) f.bernstein.resize(2);
  Result<std::string> asciiText = vtuModelToString(small, 2, {});
  Result<std::string> zlibText =
      vtuModelToString(small, 2, {VtuWriteOptions::Encoding::BinaryZlib, false});
  REQUIRE(asciiText.ok());
  REQUIRE(zlibText.ok());
  const std::string ascii = *asciiText, zlib = *zlibText;

  auto lineOf = [](const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    REQUIRE(at != std::string::npos);
    return 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'));
  };
  // Replaces the first value after the opening tag of the array named `name`.
  auto replaceFirstValue = [](std::string text, const std::string& name, const std::string& v) {
    const size_t tag = text.find("Name=\"" + name + "\"");
    REQUIRE(tag != std::string::npos);
    const size_t start = text.find('\n', tag) + 1;
    size_t p = start;
    while (text[p] == ' ') ++p;
    const size_t end = text.find_first_of(" \n", p);
    text.replace(p, end - p, v);
    return text;
  };
  struct Bad {
    const char* name;
    std::string text;
    std::string expect;  // part of the message
    int line;            // expected line number in the message, 0 = not checked
  };
  std::string missing = ascii;
  missing.replace(missing.find("Name=\"connectivity\""), 19, "Name=\"conn\"");
  std::string fewer = ascii;
  {
    const size_t tag = fewer.find("Name=\"Points\"");
    const size_t start = fewer.find('\n', tag) + 1;
    const size_t end = fewer.find_first_of(" \n", start);
    fewer.erase(start, end - start + 1);
  }
  std::string badType = ascii;
  {
    const size_t tag = badType.find("Name=\"types\"");
    const size_t v = badType.find("72", tag);
    badType.replace(v, 2, "99");
  }
  std::string badBase64 = zlib;
  {
    const size_t tag = badBase64.find("Name=\"Points\"");
    const size_t start = badBase64.find('\n', tag) + 1 + 10 + 40;
    badBase64[start] = '!';
  }
  std::string badZlib = zlib;
  {
    const size_t tag = badZlib.find("Name=\"Points\"");
    const size_t start = badZlib.find('\n', tag) + 1 + 10;
    // Past the 32-byte header (44 base64 characters): corrupt the zlib stream.
    for (size_t p = start + 60; p < start + 80; ++p) badZlib[p] = badZlib[p] == 'A' ? 'B' : 'A';
  }
  std::string badHeader = zlib;
  {
    // The first header word (number of blocks) of the Points array: 1 → 5.
    const size_t tag = badHeader.find("Name=\"Points\"");
    const size_t start = badHeader.find('\n', tag) + 1 + 10;
    REQUIRE(badHeader.substr(start, 2) == "AQ");
    badHeader[start] = 'B';
  }
  const std::vector<Bad> cases{
      {"empty.vtu", "", "empty file", 0},
      {"spaces.vtu", "  \n\t ", "empty file", 0},
      {"binary.vtu", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), "not an XML file", 0},
      {"truncated.vtu", ascii.substr(0, ascii.size() / 2), "not a well-formed XML", 0},
      {"not_vtk.vtu", "<?xml version=\"1.0\"?>\n<svg/>\n", "<VTKFile>", 0},
      {"polydata.vtu", "<VTKFile type=\"PolyData\" version=\"2.2\"/>", "UnstructuredGrid", 1},
      {"missing_array.vtu", missing, "missing <DataArray Name=\"connectivity\">",
       lineOf(missing, "<Cells>")},
      {"fewer_values.vtu", fewer, "found " , lineOf(fewer, "Name=\"Points\"")},
      {"unknown_cell.vtu", badType, "unsupported cell type 99", lineOf(badType, "Name=\"types\"")},
      {"index_range.vtu", replaceFirstValue(ascii, "connectivity", "999999"),
       "999999 is not a point index", lineOf(ascii, "Name=\"connectivity\"")},
      {"negative_index.vtu", replaceFirstValue(ascii, "connectivity", "-1"),
       "-1 is not a point index", 0},
      {"nan_point.vtu", replaceFirstValue(ascii, "Points", "nan"), "is NaN",
       lineOf(ascii, "Name=\"Points\"")},
      {"inf_point.vtu", replaceFirstValue(ascii, "Points", "-inf"), "is infinite", 0},
      {"inf_field.vtu", replaceFirstValue(ascii, "temperature", "inf"), "is infinite",
       lineOf(ascii, "Name=\"temperature\"")},
      {"garbage_number.vtu", replaceFirstValue(ascii, "Points", "1.0x"), "\"1.0x\"", 0},
      {"float_index.vtu", replaceFirstValue(ascii, "connectivity", "1.5"), "\"1.5\"", 0},
      {"bad_base64.vtu", badBase64, "invalid base64 character '!'",
       lineOf(badBase64, "Name=\"Points\"")},
      {"bad_zlib.vtu", badZlib, "zlib", lineOf(badZlib, "Name=\"Points\"")},
      {"bad_zlib_header.vtu", badHeader, "zlib header", 0},
      {"truncated_base64.vtu",
       [&] {
         std::string t = zlib;
         const size_t tag = t.find("Name=\"Points\"");
         const size_t start = t.find('\n', tag) + 1 + 10;
         const size_t end = t.find('\n', start);
         t.erase(start + (end - start) / 2, (end - start) / 2);
         return t;
       }(),
       "Name=\"Points\"", 0},
      {"bad_compressor.vtu", [&] {
         std::string t = zlib;
         t.replace(t.find("vtkZLibDataCompressor"), 21, "vtkLZ4DataCompressor");
         return t;
       }(), "vtkLZ4DataCompressor", 2},
      {"bad_order.vtu", [&] {
         std::string t = ascii;
         const size_t tag = t.find("Name=\"HigherOrderDegrees\"");
         const size_t v = t.find("\n2 ", tag);
         t.replace(v + 1, 1, "4");
         return t;
       }(), "expected 1, 2 or 3", 0},
      {"no_cells.vtu",
       "<VTKFile type=\"UnstructuredGrid\" version=\"2.2\"><UnstructuredGrid><Piece "
       "NumberOfPoints=\"0\" NumberOfCells=\"0\"><Points><DataArray type=\"Float64\" "
       "NumberOfComponents=\"3\" format=\"ascii\"></DataArray></Points><Cells><DataArray "
       "type=\"Int64\" Name=\"connectivity\"/><DataArray type=\"Int64\" Name=\"offsets\"/>"
       "<DataArray type=\"UInt8\" Name=\"types\"/></Cells></Piece></UnstructuredGrid></VTKFile>",
       "no cells", 1},
      {"huge_count.vtu", [&] {
         std::string t = ascii;
         const size_t at = t.find("NumberOfPoints=\"");
         const size_t end = t.find('"', at + 16);
         t.replace(at + 16, end - at - 16, "999999999999");
         return t;
       }(), "expected 2999999999997 values", 0},
  };
  for (const Bad& bad : cases) {
    CAPTURE(bad.name);
    const std::filesystem::path path = writeTemp(bad.name, bad.text);
    Result<Model> m = readVtuModel(path);
    REQUIRE_FALSE(m.ok());
    CAPTURE(m.error());
    CHECK(m.error().find(path.string()) != std::string::npos);
    CHECK(m.error().find(bad.expect) != std::string::npos);
    if (bad.line > 0)
      CHECK(m.error().find(path.string() + ":" + std::to_string(bad.line) + ":") !=
            std::string::npos);
  }
  Result<Model> none = readVtuModel(tempDir() / "does_not_exist.vtu");
  REQUIRE_FALSE(none.ok());
  CHECK(none.error().find("does_not_exist.vtu") != std::string::npos);
}
