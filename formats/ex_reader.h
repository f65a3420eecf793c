#pragma once
/// Reader for CMISS / OpenCMISS / cmlibs Zinc "EX" models (docs/ex-format.md): the
/// legacy dialect (.exnode/.exelem/.exfile), EX Version 2 (.ex2) and Version 3 (.exf), plain
/// or gzip-compressed (detected by the magic bytes, not the extension).
///
/// Every 3-D element becomes an xiray::Element whose Bernstein geometry is built exactly from
/// the element's parameters (node values × scale factors, multi-term maps, versions, θ wrap)
/// through core/basis_conversion.h. Components of one field with different bases are raised
/// to a common per-direction degree (degree elevation is exact). Every other field becomes an
/// xiray::Field in Bernstein form per element (grid-based components become grid fields).
/// 1-D and 2-D meshes are parsed and ignored.

#include <filesystem>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/result.h"

namespace xiray {

struct ExReadOptions {
  /// Field used as the geometry. Empty: "coordinates" if present, else the first field of
  /// CM type "coordinate" with 3 components.
  std::string geometryField;
  /// Accept elements whose det J at a 4³ Gauss point is ≤ 0 (inverted, folded or left-handed
  /// elements). Off: such an element is an error naming it.
  bool allowInvertedElements = false;
};

/// Reads one EX model from one or several files (e.g. an .exnode and an .exelem; all files
/// are read before any element is assembled, so the order of nodes and elements does not
/// matter). Node and element identifiers are per region. A node or element defined again is
/// merged into the earlier definition as in Zinc: the later block's fields replace those
/// fields' values, the others are kept. Errors name the file, the line, what was expected and
/// what was found.
Result<Model> readExModel(const std::vector<std::filesystem::path>& files,
                          const ExReadOptions& options = {});

/// Reads a file's bytes, decompressing gzip (magic bytes 1f 8b) with zlib. The error names
/// the file and the reason.
Result<std::string> readMaybeGzipFile(const std::filesystem::path& file);

}  // namespace xiray
