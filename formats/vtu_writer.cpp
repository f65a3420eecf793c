// VTU writer: writeVtuModel and vtuModelToString (formats/vtu.h). Every element becomes a
// VTK_LAGRANGE_HEXAHEDRON of one order, its points sampled at the equispaced nodes (duplicated
// per cell); every field becomes point data at the same nodes. ArrayWriter writes one
// <DataArray> as ASCII or as base64 zlib blocks (formats/base64.h). Neighbours:
// formats/vtu_lagrange.h places the nodes; formats/vtu_reader.cpp reads what this writes.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <zlib.h>

#include "formats/atomic_file.h"
#include "formats/base64.h"
#include "formats/vtu.h"

namespace xiray {

namespace {

/// Text safe inside a double-quoted XML attribute.
std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void appendLittleEndian(std::vector<std::uint8_t>& out, std::uint64_t v, int size) {
  for (int b = 0; b < size; ++b) out.push_back(std::uint8_t(v >> (8 * b)));
}

class ArrayWriter {
 public:
  explicit ArrayWriter(const VtuWriteOptions& options) : options_(options) {}

  void reals(std::string& out, const std::string& attributes, std::span<const double> values) {
    std::vector<std::uint8_t> bytes;
    if (options_.encoding == VtuWriteOptions::Encoding::BinaryZlib) {
      bytes.reserve(values.size() * 8);
      for (double v : values) appendLittleEndian(bytes, std::bit_cast<std::uint64_t>(v), 8);
    }
    open(out, "Float64", attributes);
    if (options_.encoding == VtuWriteOptions::Encoding::Ascii) {
      char buffer[64];
      for (std::size_t n = 0; n < values.size(); ++n) {
        const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, values[n]);
        XIRAY_CHECK(ec == std::errc());
        out.append(buffer, end);
        out += (n % 9 == 8 || n + 1 == values.size()) ? '\n' : ' ';
      }
    } else {
      binary(out, bytes);
    }
    out += "        </DataArray>\n";
  }

  void integers(std::string& out, const char* type, int size, const std::string& attributes,
                std::span<const std::int64_t> values) {
    open(out, type, attributes);
    if (options_.encoding == VtuWriteOptions::Encoding::Ascii) {
      for (std::size_t n = 0; n < values.size(); ++n) {
        out += std::to_string(values[n]);
        out += (n % 16 == 15 || n + 1 == values.size()) ? '\n' : ' ';
      }
    } else {
      std::vector<std::uint8_t> bytes;
      bytes.reserve(values.size() * std::size_t(size));
      for (std::int64_t v : values) appendLittleEndian(bytes, std::uint64_t(v), size);
      binary(out, bytes);
    }
    out += "        </DataArray>\n";
  }

 private:
  void open(std::string& out, const char* type, const std::string& attributes) {
    out += "        <DataArray type=\"";
    out += type;
    out += "\" ";
    out += attributes;
    out += options_.encoding == VtuWriteOptions::Encoding::Ascii ? " format=\"ascii\">\n"
                                                                 : " format=\"binary\">\n";
  }

  /// vtkZLibDataCompressor layout: UInt64 header [blocks, block size, last block size,
  /// compressed sizes…] base64-encoded on its own, then the compressed blocks.
  void binary(std::string& out, const std::vector<std::uint8_t>& bytes) {
    constexpr std::size_t kBlock = 32768;
    const std::size_t blocks = (bytes.size() + kBlock - 1) / kBlock;
    std::vector<std::uint8_t> header, data, block;
    appendLittleEndian(header, blocks, 8);
    appendLittleEndian(header, kBlock, 8);
    appendLittleEndian(header, bytes.size() % kBlock, 8);
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t size = std::min(kBlock, bytes.size() - b * kBlock);
      uLongf compressedSize = compressBound(uLong(size));
      block.resize(compressedSize);
      const int rc = compress2(block.data(), &compressedSize, bytes.data() + b * kBlock,
                               uLong(size), 6);
      XIRAY_CHECK(rc == Z_OK);
      appendLittleEndian(header, compressedSize, 8);
      data.insert(data.end(), block.begin(), block.begin() + std::ptrdiff_t(compressedSize));
    }
    out += "          ";
    out += encodeBase64(header);
    out += encodeBase64(data);
    out += "\n";
  }

  VtuWriteOptions options_;
};

/// ξ of each point of a cell of `order` in every direction, in the cell's point order.
std::vector<Eigen::Vector3d> cellPointXi(int order, VtuNodeOrdering ordering) {
  const std::array<int, 3> orders{order, order, order};
  const int n = order + 1;
  std::vector<Eigen::Vector3d> localXi(static_cast<std::size_t>(n * n * n));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        localXi[std::size_t(lagrangeHexPointIndex(i, j, k, orders, ordering))] =
            Eigen::Vector3d(i, j, k) / double(order);
  return localXi;
}

/// X(ξ) of every element at `localXi`: 3 per point, the cells' points one after the other.
std::vector<double> worldPoints(const Model& model, const std::vector<Eigen::Vector3d>& localXi) {
  const std::size_t perCell = localXi.size();
  std::vector<double> xyz(model.elements.size() * perCell * 3);
  for (std::size_t e = 0; e < model.elements.size(); ++e)
    for (std::size_t l = 0; l < perCell; ++l) {
      const Eigen::Vector3d x = model.elements[e].worldFromXi(localXi[l]);
      for (int a = 0; a < 3; ++a) xyz[(e * perCell + l) * 3 + std::size_t(a)] = x[a];
    }
  return xyz;
}

/// <PointData>: every field of 1..kMaxComponents components sampled at `localXi` of every
/// element, NaN where it is not defined.
void writePointData(const Model& model, const std::vector<Eigen::Vector3d>& localXi,
                    ArrayWriter& writer, std::string& out) {
  const std::size_t cells = model.elements.size(), perCell = localXi.size();
  const std::size_t points = cells * perCell;
  out += "      <PointData>\n";
  std::vector<double> values;
  double value[kMaxComponents];
  for (const Field& f : model.fields) {
    if (f.components < 1 || f.components > kMaxComponents) continue;
    const std::size_t nc = std::size_t(f.components);
    values.assign(points * nc, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t e = 0; e < cells; ++e)
      for (std::size_t l = 0; l < perCell; ++l)
        if (f.evaluate(int(e), localXi[l], value))
          for (std::size_t c = 0; c < nc; ++c) values[(e * perCell + l) * nc + c] = value[c];
    std::string attributes = "Name=\"" + xmlEscape(f.name) + "\" NumberOfComponents=\"" +
                             std::to_string(f.components) + "\"";
    if (int(f.componentNames.size()) == f.components)
      for (int c = 0; c < f.components; ++c)
        attributes += " ComponentName" + std::to_string(c) + "=\"" +
                      xmlEscape(f.componentNames[std::size_t(c)]) + "\"";
    writer.reals(out, attributes, values);
  }
  out += "      </PointData>\n";
}

}  // namespace

Result<std::string> vtuModelToString(const Model& model, int order,
                                     const VtuWriteOptions& options) {
  if (order < 1 || order > 3)
    return Error{"VTU writer: order must be 1, 2 or 3, found " + std::to_string(order)};
  if (model.elements.empty())
    return Error{"VTU writer: model '" + model.name + "' has no elements"};
  const std::vector<Eigen::Vector3d> localXi = cellPointXi(
      order, options.legacyNodeOrdering ? VtuNodeOrdering::Vtk8 : VtuNodeOrdering::Vtk9);
  const std::size_t perCell = localXi.size();
  const std::size_t cells = model.elements.size();
  const std::size_t points = cells * perCell;

  std::string out;
  out += "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"UnstructuredGrid\" version=\"";
  out += options.legacyNodeOrdering ? "1.0" : "2.2";
  out += "\" byte_order=\"LittleEndian\" header_type=\"UInt64\"";
  if (options.encoding == VtuWriteOptions::Encoding::BinaryZlib)
    out += " compressor=\"vtkZLibDataCompressor\"";
  out += ">\n  <UnstructuredGrid>\n";
  out += "    <Piece NumberOfPoints=\"" + std::to_string(points) + "\" NumberOfCells=\"" +
         std::to_string(cells) + "\">\n";
  ArrayWriter writer(options);
  writePointData(model, localXi, writer, out);

  out += "      <CellData HigherOrderDegrees=\"HigherOrderDegrees\">\n";
  std::vector<std::int64_t> integers(cells * 3, order);
  writer.integers(out, "Int32", 4, "Name=\"HigherOrderDegrees\" NumberOfComponents=\"3\"",
                  integers);
  out += "      </CellData>\n";

  out += "      <Points>\n";
  writer.reals(out, "Name=\"Points\" NumberOfComponents=\"3\"", worldPoints(model, localXi));
  out += "      </Points>\n      <Cells>\n";
  integers.resize(points);
  for (std::size_t p = 0; p < points; ++p) integers[p] = std::int64_t(p);
  writer.integers(out, "Int64", 8, "Name=\"connectivity\"", integers);
  integers.resize(cells);
  for (std::size_t c = 0; c < cells; ++c) integers[c] = std::int64_t((c + 1) * perCell);
  writer.integers(out, "Int64", 8, "Name=\"offsets\"", integers);
  integers.assign(cells, kVtkLagrangeHexahedron);
  writer.integers(out, "UInt8", 1, "Name=\"types\"", integers);
  out += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return out;
}

Status writeVtuModel(const Model& model, const std::filesystem::path& path, int order,
                     const VtuWriteOptions& options) {
  Result<std::string> text = vtuModelToString(model, order, options);
  if (!text) return Error{path.string() + ": " + text.error()};
  return writeFileAtomically(path, *text);
}

}  // namespace xiray
