#pragma once
/// VTK XML unstructured grids (.vtu) with Lagrange hexahedra (docs/design.md §3: order n goes
/// to Bernstein form through the inverse of the collocation matrix at the equispaced nodes).
///
/// Reading accepts VTK_HEXAHEDRON (12) and VTK_LAGRANGE_HEXAHEDRON (72) cells of order 1..3 per
/// direction (from the cell's point count, or from the HigherOrderDegrees cell array when
/// present), every piece of the file, ASCII, inline base64 (`format="binary"`, header UInt32 or
/// UInt64, optionally vtkZLibDataCompressor blocks) and appended data (`encoding="raw"` or
/// `"base64"`). Geometry becomes rectangular cartesian Elements; point data arrays (1..9
/// components) become Bernstein fields of the cell's degree; other cell data arrays become
/// degree-0 (constant per element) fields. A NaN in point data makes the field undefined on the
/// cells that use that point (the writer writes NaN where a field is undefined); NaN or Inf in
/// the points, Inf in data, and everything else malformed is an error naming the file, the line
/// and XML element, what was expected and what was found.
///
/// Node numbering: files with `version` < 2.2 use the VTK 8 numbering, in which the interior
/// nodes of the ξ3-edges at the corners (1,1) and (0,1) are stored in the opposite order to VTK 9
/// (vtkHigherOrderHexahedron::NodeNumberingMappingFromVTK8To9). Version 2.2 and later use the
/// VTK 9 numbering.
///
/// The code, a file pair per concept: formats/vtu_reader.cpp (the file and its pieces),
/// formats/vtu_data_array.{h,cpp} (decoding one <DataArray>, with formats/base64.h),
/// formats/vtu_writer.cpp (the writer), formats/vtu_lagrange.{h,cpp} (cell types and the node
/// numbering both use).

#include <filesystem>
#include <string>
#include <string_view>

#include "core/model.h"
#include "core/result.h"
#include "formats/vtu_lagrange.h"  // VtuNodeOrdering, lagrangeHexPointIndex

namespace xiray {

/// Reads a .vtu file (see the file comment for what is accepted).
Result<Model> readVtuModel(const std::filesystem::path& path);

/// The same from a buffer holding a whole file; `pathForMessages` names it in errors and becomes
/// the model's source. Used by the fuzzer.
Result<Model> readVtuModelFromBuffer(std::string_view contents,
                                     const std::filesystem::path& pathForMessages);

struct VtuWriteOptions {
  enum class Encoding {
    Ascii,       ///< decimal text, 17 significant digits (round-trips doubles exactly)
    BinaryZlib,  ///< inline base64, UInt64 headers, vtkZLibDataCompressor blocks of 32 KiB
  };
  Encoding encoding = Encoding::Ascii;
  /// Writes `version="1.0"` with the VTK 8 node numbering instead of version 2.2 (for readers
  /// older than VTK 9.1 and for tests of the two numberings).
  bool legacyNodeOrdering = false;
};

/// Writes every element as a VTK_LAGRANGE_HEXAHEDRON of `order` (1..3) in every direction:
/// the points are X(ξ) at the equispaced nodes in world space (exact for rectangular cartesian
/// elements of degree <= order, an interpolation of curvilinear ones), with points duplicated
/// per cell. Every field becomes point data sampled at the same nodes (NaN where a field is not
/// defined on an element); exact for Bernstein fields of degree <= order. Written atomically.
Status writeVtuModel(const Model& model, const std::filesystem::path& path, int order = 3,
                     const VtuWriteOptions& options = {});

/// The text writeVtuModel writes (for tests and tools that write elsewhere).
Result<std::string> vtuModelToString(const Model& model, int order = 3,
                                     const VtuWriteOptions& options = {});

}  // namespace xiray
