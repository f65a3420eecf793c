#pragma once
/// VTU reader: one <DataArray>. Decodes an array's values in any of the encodings a .vtu file
/// may use — ASCII text, inline base64 (`format="binary"`), appended raw or base64 data — with
/// the file's byte order and header type, optionally in vtkZLibDataCompressor blocks, as
/// doubles or integers of exactly the expected count. Also the element and attribute helpers
/// of the reader, and the error format they share: "FILE:LINE: <ELEMENT Name="...">: what".
///
/// Neighbours: formats/vtu_reader.cpp reads the pieces with it; formats/base64.h decodes the
/// base64 text; formats/vtu.h is the public API.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tinyxml2.h>

#include "core/result.h"
#include "formats/vtu_lagrange.h"

namespace xiray::vtu {

using tinyxml2::XMLElement;

/// Largest point or cell count accepted (keeps every size product far from overflow).
constexpr std::int64_t kMaxCount = std::int64_t(1) << 40;

/// File-wide settings and the appended data block.
struct Context {
  std::string file;
  bool bigEndian = false;
  int headerSize = 4;
  bool zlib = false;
  VtuNodeOrdering ordering = VtuNodeOrdering::Vtk9;
  bool hasAppended = false;
  bool appendedBase64 = false;
  std::string_view appended;
  int appendedLine = 0;
};

/// "FILE:LINE: <ELEMENT Name="...">: what".
Error fail(const Context& ctx, const XMLElement* e, const std::string& what);

/// An attribute's text in double quotes for a message (up to 40 characters, bytes outside
/// printable ASCII as '?'), or "nothing" if it is absent.
std::string quoted(const char* s);

/// Parses a whole attribute as a non-negative integer no larger than kMaxCount; without the
/// attribute, `fallback` or an error.
Result<std::int64_t> countAttribute(const Context& ctx, const XMLElement* e, const char* name,
                                    std::optional<std::int64_t> fallback = std::nullopt);

/// NumberOfComponents (default 1), required to lie in [lo, hi].
Result<int> componentCount(const Context& ctx, const XMLElement* e, int lo, int hi);

/// The child <DataArray Name="name"> of `parent`, or null.
const XMLElement* findArray(const XMLElement* parent, const char* name);

/// The child element `name`, or with `arrayName` the child <DataArray Name="arrayName">; an
/// error naming `parent` if it is missing.
Result<const XMLElement*> requireChild(const Context& ctx, const XMLElement* parent,
                                       const char* name, const char* arrayName = nullptr);

/// One data array read as doubles (`reals`) or integers (`integers`), exactly `count` values.
struct ArrayRequest {
  std::uint64_t count = 0;
  bool integer = false;
  bool allowNaN = false;
  std::string what;  ///< e.g. "1930 points × 3 components"
};

/// Reads the values of the <DataArray> `e` into `reals` (request.integer false) or `integers`.
/// Reals must be finite (NaN allowed with request.allowNaN); integer requests refuse Float
/// types.
Status readArray(const Context& ctx, const XMLElement* e, const ArrayRequest& request,
                 std::vector<double>* reals, std::vector<std::int64_t>* integers);

}  // namespace xiray::vtu
