// VTU reader: readVtuModel and readVtuModelFromBuffer (formats/vtu.h). The file's start and
// its <AppendedData> block are handled before the XML parser, then <VTKFile>'s attributes,
// then each <Piece> in named steps: points, cells, HigherOrderDegrees, elements, point data
// fields, cell data fields. Neighbours: formats/vtu_data_array.h decodes every <DataArray>;
// formats/vtu_lagrange.h numbers a cell's points; formats/vtu_writer.cpp writes what this
// reads.
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <tinyxml2.h>

#include "core/basis_conversion.h"
#include "formats/atomic_file.h"
#include "formats/vtu.h"
#include "formats/vtu_data_array.h"

namespace xiray {

namespace vtu {

namespace {

/// Accumulates pieces into a model.
struct Builder {
  Model model;
  std::map<std::string, int> fieldIndex;
  std::array<Eigen::MatrixXd, 4> lagrange;  ///< bernsteinFromEquispacedLagrange(n), n = 1..3

  Builder() {
    for (int n = 1; n <= 3; ++n) lagrange[n] = bernsteinFromEquispacedLagrange(n);
  }

  /// Per direction, the Bernstein coefficients from the values at a cell's equispaced nodes.
  std::array<Eigen::MatrixXd, 3> matrices(const std::array<int, 3>& order) const {
    return {lagrange[std::size_t(order[0])], lagrange[std::size_t(order[1])],
            lagrange[std::size_t(order[2])]};
  }

  Result<Field*> field(const Context& ctx, const XMLElement* e, const std::string& name,
                       int components) {
    auto it = fieldIndex.find(name);
    if (it == fieldIndex.end()) {
      Field f;
      f.name = name;
      f.components = components;
      for (int c = 0; c < components; ++c) {
        const std::string key = "ComponentName" + std::to_string(c);
        if (const char* cn = e->Attribute(key.c_str())) f.componentNames.push_back(cn);
      }
      if (int(f.componentNames.size()) != components) f.componentNames.clear();
      it = fieldIndex.emplace(name, int(model.fields.size())).first;
      model.fields.push_back(std::move(f));
    }
    Field& f = model.fields[std::size_t(it->second)];
    if (f.components != components)
      return fail(ctx, e, "array \"" + name + "\" has " + std::to_string(components) +
                              " components here, " + std::to_string(f.components) +
                              " in an earlier piece");
    f.bernstein.resize(model.elements.size());
    return &f;
  }
};

/// One <Piece> as it is read: its arrays, and each cell's degrees once its element is made.
struct Piece {
  std::uint64_t points = 0, cells = 0;
  const XMLElement* pointsArray = nullptr;
  std::vector<double> xyz;
  const XMLElement* typesArray = nullptr;
  std::vector<std::int64_t> offsets, types, conn;
  const XMLElement* cellData = nullptr;
  const XMLElement* degreesArray = nullptr;  ///< null: degrees from the point counts
  std::vector<double> degrees;
  std::vector<std::array<int, 3>> orders;
  std::size_t firstElement = 0;  ///< index in the model of the piece's first cell
};

/// <Points>: one Float array of 3 components per point.
Status readPoints(const Context& ctx, const XMLElement* piece, Piece& p) {
  Result<const XMLElement*> pointsElement = requireChild(ctx, piece, "Points");
  if (!pointsElement) return Error{pointsElement.error()};
  Result<const XMLElement*> pointsArray = requireChild(ctx, *pointsElement, "DataArray");
  if (!pointsArray) return Error{pointsArray.error()};
  p.pointsArray = *pointsArray;
  if (Result<int> c = componentCount(ctx, p.pointsArray, 3, 3); !c) return Error{c.error()};
  return readArray(ctx, p.pointsArray,
                   {p.points * 3, false, false, std::to_string(p.points) + " points × 3"}, &p.xyz,
                   nullptr);
}

/// <Cells>: offsets (each cell 0..64 points after the previous), types, and connectivity (the
/// last offset's worth of point indices).
Status readCells(const Context& ctx, const XMLElement* piece, Piece& p) {
  const std::uint64_t cells = p.cells;
  Result<const XMLElement*> cellsElement = requireChild(ctx, piece, "Cells");
  if (!cellsElement) return Error{cellsElement.error()};
  Result<const XMLElement*> offsetsArray = requireChild(ctx, *cellsElement, nullptr, "offsets");
  if (!offsetsArray) return Error{offsetsArray.error()};
  Result<const XMLElement*> typesArray = requireChild(ctx, *cellsElement, nullptr, "types");
  if (!typesArray) return Error{typesArray.error()};
  p.typesArray = *typesArray;
  Result<const XMLElement*> connArray = requireChild(ctx, *cellsElement, nullptr, "connectivity");
  if (!connArray) return Error{connArray.error()};
  const std::string perCell = "one per cell (" + std::to_string(cells) + ")";
  if (Status s = readArray(ctx, *offsetsArray, {cells, true, false, perCell}, nullptr, &p.offsets);
      !s)
    return s;
  std::int64_t previous = 0;
  for (std::uint64_t c = 0; c < cells; ++c) {
    const std::int64_t size = p.offsets[c] - previous;
    if (p.offsets[c] < previous || size > 64)
      return fail(ctx, *offsetsArray,
                  "cell " + std::to_string(c) + " has " + std::to_string(size) +
                      " points (offset " + std::to_string(p.offsets[c]) + " after " +
                      std::to_string(previous) + "); expected 8..64 for a hexahedron");
    previous = p.offsets[c];
  }
  if (Status s = readArray(ctx, p.typesArray, {cells, true, false, perCell}, nullptr, &p.types);
      !s)
    return s;
  const std::uint64_t connCount = cells ? std::uint64_t(p.offsets.back()) : 0;
  if (Status s = readArray(ctx, *connArray, {connCount, true, false, "the last offset"}, nullptr,
                           &p.conn);
      !s)
    return s;
  for (std::uint64_t n = 0; n < connCount; ++n)
    if (p.conn[n] < 0 || std::uint64_t(p.conn[n]) >= p.points)
      return fail(ctx, *connArray, "value " + std::to_string(n) + " = " +
                                       std::to_string(p.conn[n]) +
                                       " is not a point index (expected 0.." +
                                       std::to_string(std::int64_t(p.points) - 1) + ")");
  return Ok{};
}

/// The HigherOrderDegrees array of <CellData> (the one its HigherOrderDegrees attribute names,
/// else one of that name), 3 per cell, if there is one.
Status readDegrees(const Context& ctx, const XMLElement* piece, Piece& p) {
  p.cellData = piece->FirstChildElement("CellData");
  if (!p.cellData) return Ok{};
  const char* degreesName = p.cellData->Attribute("HigherOrderDegrees");
  p.degreesArray = findArray(p.cellData, degreesName ? degreesName : "HigherOrderDegrees");
  if (degreesName && !p.degreesArray)
    return fail(ctx, p.cellData, std::string("missing <DataArray Name=\"") + degreesName +
                                     "\"> named by HigherOrderDegrees");
  if (!p.degreesArray) return Ok{};
  if (Result<int> c = componentCount(ctx, p.degreesArray, 3, 3); !c) return Error{c.error()};
  return readArray(ctx, p.degreesArray, {p.cells * 3, false, false, "3 per cell"}, &p.degrees,
                   nullptr);
}

/// The degrees of cell `c` of `count` points: 1 for a VTK_HEXAHEDRON; for a Lagrange
/// hexahedron from HigherOrderDegrees, else from its point count (8, 27 or 64).
Result<std::array<int, 3>> cellOrder(const Context& ctx, const Piece& p, std::uint64_t c,
                                     std::int64_t count) {
  std::array<int, 3> order{1, 1, 1};
  if (p.types[c] == kVtkHexahedron) {
    if (count != 8)
      return fail(ctx, p.typesArray, "cell " + std::to_string(c) +
                                         ": a VTK_HEXAHEDRON has 8 points, found " +
                                         std::to_string(count));
    return order;
  }
  if (p.types[c] != kVtkLagrangeHexahedron)
    return fail(ctx, p.typesArray,
                "cell " + std::to_string(c) + ": unsupported cell type " +
                    std::to_string(p.types[c]) +
                    " (expected 12 VTK_HEXAHEDRON or 72 VTK_LAGRANGE_HEXAHEDRON)");
  if (p.degreesArray) {
    for (int a = 0; a < 3; ++a) {
      const double d = p.degrees[c * 3 + std::size_t(a)];
      if (!(d >= 1 && d <= 3) || d != std::floor(d))
        return fail(ctx, p.degreesArray, "cell " + std::to_string(c) + ": degree " +
                                             std::to_string(d) + " in direction " +
                                             std::to_string(a + 1) + ", expected 1, 2 or 3");
      order[std::size_t(a)] = int(d);
    }
    const std::int64_t expect = std::int64_t(order[0] + 1) * (order[1] + 1) * (order[2] + 1);
    if (expect != count)
      return fail(ctx, p.degreesArray,
                  "cell " + std::to_string(c) + ": degrees (" + std::to_string(order[0]) + "," +
                      std::to_string(order[1]) + "," + std::to_string(order[2]) + ") need " +
                      std::to_string(expect) + " points, the cell has " + std::to_string(count));
    return order;
  }
  int n = 0;
  while (n < 4 && (n + 1) * (n + 1) * (n + 1) < count) ++n;
  if (n < 1 || n > 3 || (n + 1) * (n + 1) * (n + 1) != count)
    return fail(ctx, p.typesArray,
                "cell " + std::to_string(c) + ": a Lagrange hexahedron of order 1..3 has " +
                    "8, 27 or 64 points (or HigherOrderDegrees), found " + std::to_string(count));
  return std::array<int, 3>{n, n, n};
}

/// Calls visit(dof, point) for each node (i, j, k) of a cell of `order` whose connectivity
/// starts at `start`, in the Bernstein dof order ((k·n2 + j)·n1 + i), until visit returns false.
template <typename Visit>
void forEachCellPoint(const Context& ctx, const Piece& p, const std::array<int, 3>& order,
                      std::int64_t start, Visit visit) {
  const int n1 = order[0] + 1, n2 = order[1] + 1, n3 = order[2] + 1;
  for (int k = 0; k < n3; ++k)
    for (int j = 0; j < n2; ++j)
      for (int i = 0; i < n1; ++i) {
        const int local = lagrangeHexPointIndex(i, j, k, order, ctx.ordering);
        if (!visit((k * n2 + j) * n1 + i, p.conn[std::size_t(start + local)])) return;
      }
}

/// (p1+1)(p2+1)(p3+1)·components zeros.
std::size_t dofCount(const std::array<int, 3>& order, int components) {
  return std::size_t((order[0] + 1) * (order[1] + 1) * (order[2] + 1) * components);
}

/// One rectangular cartesian Element per cell, its Bernstein geometry from the points at its
/// nodes (which must be finite).
Status addElements(const Context& ctx, Piece& p, Builder& b) {
  p.firstElement = b.model.elements.size();
  p.orders.resize(p.cells);
  std::vector<double> dofs;
  std::int64_t start = 0;
  for (std::uint64_t c = 0; c < p.cells; ++c) {
    Result<std::array<int, 3>> order = cellOrder(ctx, p, c, p.offsets[c] - start);
    if (!order) return Error{order.error()};
    p.orders[c] = *order;
    dofs.assign(dofCount(*order, 3), 0.0);
    std::optional<Error> bad;
    forEachCellPoint(ctx, p, *order, start, [&](int dof, std::int64_t point) {
      for (int a = 0; a < 3; ++a) {
        const double v = p.xyz[std::size_t(point) * 3 + std::size_t(a)];
        if (!std::isfinite(v)) {
          bad = fail(ctx, p.pointsArray, "point " + std::to_string(point) + " component " +
                                             std::to_string(a) + " is " +
                                             (std::isnan(v) ? "NaN" : "infinite"));
          return false;
        }
        dofs[std::size_t(dof * 3 + a)] = v;
      }
      return true;
    });
    if (bad) return *bad;
    Element element(CoordinateSystem{}, toBernstein(b.matrices(*order), 3, dofs));
    static constexpr Basis1D kBases[4] = {Basis1D::LinearLagrange, Basis1D::LinearLagrange,
                                          Basis1D::QuadraticLagrange, Basis1D::CubicLagrange};
    element.basis = basisName({kBases[(*order)[0]], kBases[(*order)[1]], kBases[(*order)[2]]});
    b.model.elements.push_back(std::move(element));
    start = p.offsets[c];
  }
  return Ok{};
}

/// A field's <DataArray> of point or cell data: its name, 1..kMaxComponents components and
/// `tuples` tuples of values (NaN allowed: the field is undefined there); `what` is "points"
/// or "cells". The model field it feeds, sized to the elements so far.
Result<Field*> readFieldArray(const Context& ctx, const XMLElement* a, std::uint64_t tuples,
                              const char* what, Builder& b, std::vector<double>& values) {
  const char* name = a->Attribute("Name");
  if (!name || !*name) return fail(ctx, a, "missing attribute Name (the field's name)");
  Result<int> components = componentCount(ctx, a, 1, kMaxComponents);
  if (!components) return Error{components.error()};
  if (Status s = readArray(ctx, a,
                           {tuples * std::uint64_t(*components), false, true,
                            std::to_string(tuples) + " " + what + " × " +
                                std::to_string(*components) + " components"},
                           &values, nullptr);
      !s)
    return Error{s.error()};
  Result<Field*> field = b.field(ctx, a, name, *components);
  if (!field) return Error{field.error()};
  (*field)->bernstein.resize(b.model.elements.size());
  return field;
}

/// <PointData>: Bernstein fields of each cell's degrees, undefined on a cell with a NaN at one
/// of its points.
Status addPointData(const Context& ctx, const XMLElement* piece, const Piece& p, Builder& b) {
  const XMLElement* pointData = piece->FirstChildElement("PointData");
  if (!pointData) return Ok{};
  std::vector<double> dofs;
  for (const XMLElement* a = pointData->FirstChildElement("DataArray"); a;
       a = a->NextSiblingElement("DataArray")) {
    std::vector<double> values;
    Result<Field*> field = readFieldArray(ctx, a, p.points, "points", b, values);
    if (!field) return Error{field.error()};
    Field& f = **field;
    const int nc = f.components;
    std::int64_t start = 0;
    for (std::uint64_t c = 0; c < p.cells; ++c) {
      const std::array<int, 3>& order = p.orders[c];
      dofs.assign(dofCount(order, nc), 0.0);
      bool defined = true;
      forEachCellPoint(ctx, p, order, start, [&](int dof, std::int64_t point) {
        for (int q = 0; q < nc; ++q) {
          const double v = values[std::size_t(point) * std::size_t(nc) + std::size_t(q)];
          if (std::isnan(v)) defined = false;
          dofs[std::size_t(dof * nc + q)] = v;
        }
        return defined;
      });
      if (defined) f.bernstein[p.firstElement + c] = toBernstein(b.matrices(order), nc, dofs);
      start = p.offsets[c];
    }
  }
  return Ok{};
}

/// The other arrays of <CellData>: constant (degree 0) fields, undefined on a cell with a NaN.
Status addCellData(const Context& ctx, const Piece& p, Builder& b) {
  if (!p.cellData) return Ok{};
  for (const XMLElement* a = p.cellData->FirstChildElement("DataArray"); a;
       a = a->NextSiblingElement("DataArray")) {
    if (a == p.degreesArray) continue;
    std::vector<double> values;
    Result<Field*> field = readFieldArray(ctx, a, p.cells, "cells", b, values);
    if (!field) return Error{field.error()};
    Field& f = **field;
    const std::size_t nc = std::size_t(f.components);
    for (std::uint64_t c = 0; c < p.cells; ++c) {
      std::vector<double> v(values.begin() + std::ptrdiff_t(c * nc),
                            values.begin() + std::ptrdiff_t((c + 1) * nc));
      bool defined = true;
      for (double x : v) defined = defined && !std::isnan(x);
      if (defined) f.bernstein[p.firstElement + c] = BernsteinVolume({0, 0, 0}, int(nc), v);
    }
  }
  return Ok{};
}

Status readPiece(const Context& ctx, const XMLElement* piece, Builder& b) {
  Result<std::int64_t> np = countAttribute(ctx, piece, "NumberOfPoints");
  if (!np) return Error{np.error()};
  Result<std::int64_t> nc = countAttribute(ctx, piece, "NumberOfCells");
  if (!nc) return Error{nc.error()};
  Piece p;
  p.points = std::uint64_t(*np);
  p.cells = std::uint64_t(*nc);
  if (Status s = readPoints(ctx, piece, p); !s) return s;
  if (Status s = readCells(ctx, piece, p); !s) return s;
  if (Status s = readDegrees(ctx, piece, p); !s) return s;
  if (Status s = addElements(ctx, p, b); !s) return s;
  if (Status s = addPointData(ctx, piece, p, b); !s) return s;
  if (Status s = addCellData(ctx, p, b); !s) return s;
  b.model.nodeCount += std::size_t(p.points);
  return Ok{};
}

int lineOf(std::string_view text, std::size_t pos) {
  int line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

/// Before the XML parser: after any whitespace the file must start with '<'.
Status checkStart(const Context& ctx, std::string_view contents) {
  std::size_t firstByte = 0;
  while (firstByte < contents.size() &&
         (contents[firstByte] == ' ' || contents[firstByte] == '\n' ||
          contents[firstByte] == '\r' || contents[firstByte] == '\t'))
    ++firstByte;
  if (firstByte == contents.size())
    return Error{ctx.file + ": empty file (expected a VTK XML UnstructuredGrid)"};
  if (contents[firstByte] != '<') {
    static const char hex[] = "0123456789abcdef";
    const unsigned char u = static_cast<unsigned char>(contents[firstByte]);
    return Error{ctx.file + ": not an XML file (expected '<', found byte 0x" + hex[u >> 4] +
                 hex[u & 15] + " at offset " + std::to_string(firstByte) + ")"};
  }
  return Ok{};
}

/// The appended data block may hold raw bytes, which are not XML: it is cut out before parsing
/// (into ctx.appended) and `xml` holds the rest. The text to parse: `xml`, or `contents` if the
/// file has no <AppendedData>.
Result<std::string_view> cutAppendedData(std::string_view contents, Context& ctx,
                                         std::string& xml) {
  const std::size_t appendedTag = contents.find("<AppendedData");
  if (appendedTag == std::string_view::npos) return contents;
  const std::size_t tagEnd = contents.find('>', appendedTag);
  const std::size_t underscore =
      tagEnd == std::string_view::npos ? tagEnd : contents.find('_', tagEnd);
  const std::size_t close = contents.rfind("</AppendedData>");
  if (underscore == std::string_view::npos || close == std::string_view::npos ||
      close < underscore)
    return Error{ctx.file + ":" + std::to_string(lineOf(contents, appendedTag)) +
                 ": <AppendedData>: truncated (expected '_', the data and </AppendedData>)"};
  ctx.hasAppended = true;
  ctx.appended = contents.substr(underscore + 1, close - underscore - 1);
  ctx.appendedLine = lineOf(contents, appendedTag);
  xml.reserve(tagEnd + 1 + (contents.size() - close));
  xml.append(contents.substr(0, tagEnd + 1));
  xml.append(contents.substr(close));
  return std::string_view(xml);
}

/// <VTKFile version="MAJOR.MINOR">: the node numbering (VTK 8 before 2.2 and without a version).
Status readVersion(const XMLElement* root, Context& ctx) {
  const char* version = root->Attribute("version");
  if (!version) {
    ctx.ordering = VtuNodeOrdering::Vtk8;
    return Ok{};
  }
  int major = 0, minor = 0;
  const char* end = version + std::strlen(version);
  const auto [dot, ec] = std::from_chars(version, end, major);
  bool good = ec == std::errc();
  if (good && dot < end && *dot == '.') {
    const auto [p2, ec2] = std::from_chars(dot + 1, end, minor);
    good = ec2 == std::errc() && p2 == end;
  } else {
    good = good && dot == end;
  }
  if (!good)
    return fail(ctx, root, "attribute version: expected MAJOR.MINOR, found " + quoted(version));
  ctx.ordering =
      (major > 2 || (major == 2 && minor >= 2)) ? VtuNodeOrdering::Vtk9 : VtuNodeOrdering::Vtk8;
  return Ok{};
}

/// <VTKFile>'s type, version, byte_order, header_type and compressor, and the encoding of its
/// <AppendedData>, into `ctx`.
Status readFileAttributes(const XMLElement* root, Context& ctx) {
  const char* type = root->Attribute("type");
  if (!type || std::strcmp(type, "UnstructuredGrid") != 0)
    return fail(ctx, root, "attribute type: expected \"UnstructuredGrid\", found " + quoted(type));
  if (Status s = readVersion(root, ctx); !s) return s;
  if (const char* order = root->Attribute("byte_order")) {
    if (std::strcmp(order, "BigEndian") == 0)
      ctx.bigEndian = true;
    else if (std::strcmp(order, "LittleEndian") != 0)
      return fail(ctx, root,
                  "attribute byte_order: expected \"LittleEndian\" or \"BigEndian\", found " +
                      quoted(order));
  }
  if (const char* header = root->Attribute("header_type")) {
    if (std::strcmp(header, "UInt64") == 0)
      ctx.headerSize = 8;
    else if (std::strcmp(header, "UInt32") != 0)
      return fail(ctx, root, "attribute header_type: expected \"UInt32\" or \"UInt64\", found " +
                                 quoted(header));
  }
  if (const char* compressor = root->Attribute("compressor"); compressor && *compressor) {
    if (std::strcmp(compressor, "vtkZLibDataCompressor") != 0)
      return fail(ctx, root,
                  "attribute compressor: expected \"vtkZLibDataCompressor\" (or none), found " +
                      quoted(compressor));
    ctx.zlib = true;
  }
  if (!ctx.hasAppended) return Ok{};
  const XMLElement* appended = root->FirstChildElement("AppendedData");
  if (!appended)
    return Error{ctx.file + ":" + std::to_string(ctx.appendedLine) +
                 ": <AppendedData> is not a child of <VTKFile>"};
  const char* encoding = appended->Attribute("encoding");
  if (encoding && std::strcmp(encoding, "base64") == 0)
    ctx.appendedBase64 = true;
  else if (!encoding || std::strcmp(encoding, "raw") != 0)
    return fail(ctx, appended,
                "attribute encoding: expected \"raw\" or \"base64\", found " + quoted(encoding));
  return Ok{};
}

}  // namespace

}  // namespace vtu

Result<Model> readVtuModelFromBuffer(std::string_view contents,
                                     const std::filesystem::path& pathForMessages) {
  using namespace vtu;
  Context ctx;
  ctx.file = pathForMessages.string();
  if (Status s = checkStart(ctx, contents); !s) return Error{s.error()};
  std::string xml;
  Result<std::string_view> xmlText = cutAppendedData(contents, ctx, xml);
  if (!xmlText) return Error{xmlText.error()};

  tinyxml2::XMLDocument doc;
  if (doc.Parse(xmlText->data(), xmlText->size()) != tinyxml2::XML_SUCCESS)
    return Error{ctx.file + ":" + std::to_string(doc.ErrorLineNum()) +
                 ": not a well-formed XML file (truncated?): " + doc.ErrorStr()};
  const XMLElement* root = doc.RootElement();
  if (!root || std::strcmp(root->Name(), "VTKFile") != 0)
    return Error{ctx.file + ": expected the root element <VTKFile>, found " +
                 (root ? "<" + std::string(root->Name()) + ">" : std::string("none"))};
  if (Status s = readFileAttributes(root, ctx); !s) return Error{s.error()};

  const XMLElement* grid = root->FirstChildElement("UnstructuredGrid");
  if (!grid) return fail(ctx, root, "missing <UnstructuredGrid>");
  const XMLElement* piece = grid->FirstChildElement("Piece");
  if (!piece) return fail(ctx, grid, "missing <Piece>");
  Builder b;
  for (; piece; piece = piece->NextSiblingElement("Piece"))
    if (Status s = readPiece(ctx, piece, b); !s) return Error{s.error()};
  for (Field& f : b.model.fields) f.bernstein.resize(b.model.elements.size());
  if (b.model.elements.empty())
    return fail(ctx, grid, "no cells (expected at least one hexahedron)");
  b.model.name = pathForMessages.stem().string();
  b.model.source = ctx.file;
  return std::move(b.model);
}

Result<Model> readVtuModel(const std::filesystem::path& path) {
  Result<std::string> contents = readFile(path);
  if (!contents) return Error{contents.error()};
  return readVtuModelFromBuffer(*contents, path);
}

}  // namespace xiray
