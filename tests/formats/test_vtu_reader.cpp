// VTK .vtu Lagrange hexahedra read from hand-built files: the encodings the writer does not
// produce (appended raw and base64, UInt32 headers, linear hexahedra, anisotropic
// HigherOrderDegrees), several pieces, NaN point data, and rejection of every kind of bad input
// with a message that names the file. Round trips are in test_vtu.cpp.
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
using test::tempDir;
using test::tricubicModel;
using test::writeTemp;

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
