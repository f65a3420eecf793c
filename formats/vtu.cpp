#include "formats/vtu.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <tinyxml2.h>
#include <zlib.h>

#include "core/basis_conversion.h"
#include "formats/atomic_file.h"
#include "formats/base64.h"

namespace xiray {

using tinyxml2::XMLElement;

int lagrangeHexPointIndex(int i, int j, int k, const std::array<int, 3>& order,
                          VtuNodeOrdering ordering) {
  const bool ib = i == 0 || i == order[0];
  const bool jb = j == 0 || j == order[1];
  const bool kb = k == 0 || k == order[2];
  const int boundaries = int(ib) + int(jb) + int(kb);
  const int e0 = order[0] - 1, e1 = order[1] - 1, e2 = order[2] - 1;  // edge-interior counts
  if (boundaries == 3) return (i ? (j ? 2 : 1) : (j ? 3 : 0)) + (k ? 4 : 0);
  int offset = 8;
  if (boundaries == 2) {
    if (!ib) return offset + (i - 1) + (j ? e0 + e1 : 0) + (k ? 2 * (e0 + e1) : 0);
    if (!jb) return offset + (j - 1) + (i ? e0 : 2 * e0 + e1) + (k ? 2 * (e0 + e1) : 0);
    // A ξ3-edge. VTK 9 orders them by the corners (0,0), (1,0), (1,1), (0,1); VTK 8 by
    // (0,0), (1,0), (0,1), (1,1).
    offset += 4 * (e0 + e1);
    const int edge = ordering == VtuNodeOrdering::Vtk9 ? (i ? (j ? 2 : 1) : (j ? 3 : 0))
                                                       : (i ? (j ? 3 : 1) : (j ? 2 : 0));
    return offset + (k - 1) + e2 * edge;
  }
  offset += 4 * (e0 + e1 + e2);
  if (boundaries == 1) {
    if (ib) return offset + (j - 1) + e1 * (k - 1) + (i ? e1 * e2 : 0);
    offset += 2 * e1 * e2;
    if (jb) return offset + (i - 1) + e0 * (k - 1) + (j ? e2 * e0 : 0);
    offset += 2 * e2 * e0;
    return offset + (i - 1) + e0 * (j - 1) + (k ? e0 * e1 : 0);
  }
  offset += 2 * (e1 * e2 + e2 * e0 + e0 * e1);
  return offset + (i - 1) + e0 * ((j - 1) + e1 * (k - 1));
}

namespace {

constexpr int kHexahedron = 12;
constexpr int kLagrangeHexahedron = 72;
/// Largest point or cell count accepted (keeps every size product far from overflow).
constexpr std::int64_t kMaxCount = std::int64_t(1) << 40;
/// zlib cannot expand data by more than about 1032:1; a block header claiming more is corrupt.
constexpr std::uint64_t kMaxZlibRatio = 1100;

enum class ScalarKind { Signed, Unsigned, Float };

struct ScalarType {
  const char* name;
  ScalarKind kind;
  int size;
};

constexpr ScalarType kScalarTypes[] = {
    {"Int8", ScalarKind::Signed, 1},     {"UInt8", ScalarKind::Unsigned, 1},
    {"Int16", ScalarKind::Signed, 2},    {"UInt16", ScalarKind::Unsigned, 2},
    {"Int32", ScalarKind::Signed, 4},    {"UInt32", ScalarKind::Unsigned, 4},
    {"Int64", ScalarKind::Signed, 8},    {"UInt64", ScalarKind::Unsigned, 8},
    {"Float32", ScalarKind::Float, 4},   {"Float64", ScalarKind::Float, 8},
};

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

std::string describe(const XMLElement* e) {
  std::string s = "<";
  s += e->Name();
  if (const char* name = e->Attribute("Name")) {
    s += " Name=\"";
    s += name;
    s += "\"";
  }
  return s + ">";
}

Error fail(const Context& ctx, const XMLElement* e, const std::string& what) {
  return Error{ctx.file + ":" + std::to_string(e->GetLineNum()) + ": " + describe(e) + ": " +
               what};
}

/// Up to 40 characters of [begin, end) with bytes outside printable ASCII shown as '?'.
std::string excerpt(const char* begin, const char* end) {
  std::string out;
  for (const char* p = begin; p < end && out.size() < 40; ++p)
    out += (*p >= 0x20 && *p < 0x7f) ? *p : '?';
  return out;
}

std::string quoted(const char* s) {
  return s ? "\"" + excerpt(s, s + std::strlen(s)) + "\"" : "nothing";
}

/// Parses a whole attribute as a non-negative integer no larger than kMaxCount.
Result<std::int64_t> countAttribute(const Context& ctx, const XMLElement* e, const char* name,
                                    std::optional<std::int64_t> fallback = std::nullopt) {
  const char* text = e->Attribute(name);
  if (!text) {
    if (fallback) return *fallback;
    return fail(ctx, e, std::string("missing attribute ") + name + " (expected a count)");
  }
  std::int64_t v = 0;
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, v);
  if (ec != std::errc() || ptr != end || v < 0 || v > kMaxCount)
    return fail(ctx, e, std::string("attribute ") + name + ": expected an integer in [0, 2^40], found " +
                            quoted(text));
  return v;
}

/// Reads bytes of one data array from inline base64, appended raw or appended base64 data.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual bool read(std::size_t count, std::vector<std::uint8_t>& out) = 0;
  virtual std::size_t remainingBound() const = 0;
  virtual std::string error() const = 0;
};

class RawSource final : public ByteSource {
 public:
  explicit RawSource(std::string_view data) : data_(data) {}
  bool read(std::size_t count, std::vector<std::uint8_t>& out) override {
    if (count > data_.size() - pos_) {
      error_ = "appended raw data ends after " + std::to_string(data_.size() - pos_) +
               " bytes, " + std::to_string(count) + " expected";
      return false;
    }
    out.insert(out.end(), data_.begin() + std::ptrdiff_t(pos_),
               data_.begin() + std::ptrdiff_t(pos_ + count));
    pos_ += count;
    return true;
  }
  std::size_t remainingBound() const override { return data_.size() - pos_; }
  std::string error() const override { return error_; }

 private:
  std::string_view data_;
  std::size_t pos_ = 0;
  std::string error_;
};

class Base64Source final : public ByteSource {
 public:
  explicit Base64Source(std::string_view text) : decoder_(text) {}
  bool read(std::size_t count, std::vector<std::uint8_t>& out) override {
    return decoder_.read(count, out);
  }
  std::size_t remainingBound() const override { return decoder_.remainingBound(); }
  std::string error() const override { return decoder_.error(); }

 private:
  Base64Decoder decoder_;
};

std::uint64_t readUnsigned(const std::uint8_t* p, int size, bool bigEndian) {
  std::uint64_t v = 0;
  for (int b = 0; b < size; ++b) {
    const int shift = bigEndian ? 8 * (size - 1 - b) : 8 * b;
    v |= std::uint64_t(p[b]) << shift;
  }
  return v;
}

/// Decoded bytes of an array of `expectedBytes` (header checked, zlib blocks inflated).
Status readEncoded(const Context& ctx, const XMLElement* e, ByteSource& source,
                   std::uint64_t expectedBytes, const std::string& what,
                   std::vector<std::uint8_t>& bytes) {
  const int hs = ctx.headerSize;
  std::vector<std::uint8_t> header;
  auto readHeader = [&](std::size_t words, std::vector<std::uint64_t>& values) -> Status {
    header.clear();
    if (words > source.remainingBound() / std::size_t(hs) + 1 ||
        !source.read(words * std::size_t(hs), header))
      return fail(ctx, e, "cannot read the binary header (" + std::to_string(words) + " " +
                              (hs == 4 ? "UInt32" : "UInt64") + " words): " +
                              (source.error().empty() ? "the data end early" : source.error()));
    values.resize(words);
    for (std::size_t w = 0; w < words; ++w)
      values[w] = readUnsigned(header.data() + w * std::size_t(hs), hs, ctx.bigEndian);
    return Ok{};
  };
  std::vector<std::uint64_t> h;
  if (!ctx.zlib) {
    if (Status s = readHeader(1, h); !s) return s;
    if (h[0] != expectedBytes)
      return fail(ctx, e, "binary header gives " + std::to_string(h[0]) + " bytes, expected " +
                              std::to_string(expectedBytes) + " (" + what + ")");
    if (expectedBytes > source.remainingBound() || !source.read(expectedBytes, bytes))
      return fail(ctx, e, "cannot read the binary data (" + what + "): " +
                              (source.error().empty() ? "the data end early" : source.error()));
    return Ok{};
  }
  if (Status s = readHeader(3, h); !s) return s;
  const std::uint64_t blocks = h[0], blockSize = h[1], lastSize = h[2];
  if (blocks == 0) {
    if (expectedBytes != 0)
      return fail(ctx, e, "zlib header has 0 blocks, expected " + std::to_string(expectedBytes) +
                              " bytes (" + what + ")");
    return Ok{};
  }
  if (blockSize == 0 || lastSize > blockSize)
    return fail(ctx, e, "invalid zlib header: block size " + std::to_string(blockSize) +
                            ", last block size " + std::to_string(lastSize));
  if (blocks > source.remainingBound() / std::size_t(hs))
    return fail(ctx, e, "zlib header claims " + std::to_string(blocks) +
                            " blocks, more than the data can hold");
  const std::uint64_t last = lastSize == 0 ? blockSize : lastSize;
  // (blocks - 1)·blockSize + last, guarding against overflow.
  if (blocks - 1 > 0 && blockSize > (std::numeric_limits<std::uint64_t>::max() - last) / (blocks - 1))
    return fail(ctx, e, "invalid zlib header: total size overflows");
  const std::uint64_t total = (blocks - 1) * blockSize + last;
  if (total != expectedBytes)
    return fail(ctx, e, "zlib header gives " + std::to_string(total) + " bytes, expected " +
                            std::to_string(expectedBytes) + " (" + what + ")");
  std::vector<std::uint64_t> sizes;
  if (Status s = readHeader(std::size_t(blocks), sizes); !s) return s;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t want = b + 1 == blocks ? last : blockSize;
    if (sizes[b] > source.remainingBound() || want > sizes[b] * kMaxZlibRatio + 64)
      return fail(ctx, e, "zlib block " + std::to_string(b) + ": compressed size " +
                              std::to_string(sizes[b]) + " does not fit the data or the " +
                              std::to_string(want) + "-byte block");
  }
  std::vector<std::uint8_t> compressed;
  bytes.reserve(std::size_t(expectedBytes));
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t want = b + 1 == blocks ? last : blockSize;
    compressed.clear();
    if (!source.read(std::size_t(sizes[b]), compressed))
      return fail(ctx, e, "truncated zlib block " + std::to_string(b) + ": " + source.error());
    const std::size_t at = bytes.size();
    bytes.resize(at + std::size_t(want));
    uLongf got = uLongf(want);
    const int rc = uncompress(bytes.data() + at, &got, compressed.data(), uLong(compressed.size()));
    if (rc != Z_OK || got != want)
      return fail(ctx, e, "zlib block " + std::to_string(b) + " does not inflate to " +
                              std::to_string(want) + " bytes (" +
                              (rc == Z_OK ? std::to_string(got) + " bytes"
                                          : std::string("zlib error: ") + zError(rc)) +
                              ")");
  }
  return Ok{};
}

/// One data array read as doubles (`reals`) or integers (`integers`), exactly `count` values.
struct ArrayRequest {
  std::uint64_t count = 0;
  bool integer = false;
  bool allowNaN = false;
  std::string what;  ///< e.g. "1930 points × 3 components"
};

Status checkValue(const Context& ctx, const XMLElement* e, const ArrayRequest& request,
                  std::uint64_t index, double v) {
  if (std::isinf(v) || (std::isnan(v) && !request.allowNaN))
    return fail(ctx, e, "value " + std::to_string(index) + " is " +
                            (std::isnan(v) ? "NaN" : "infinite") + ", expected a finite number");
  return Ok{};
}

Status readArray(const Context& ctx, const XMLElement* e, const ArrayRequest& request,
                 std::vector<double>* reals, std::vector<std::int64_t>* integers) {
  const char* typeName = e->Attribute("type");
  const ScalarType* type = nullptr;
  for (const ScalarType& t : kScalarTypes)
    if (typeName && std::strcmp(typeName, t.name) == 0) type = &t;
  if (!type)
    return fail(ctx, e, "attribute type: expected Int8..Int64, UInt8..UInt64, Float32 or "
                        "Float64, found " + quoted(typeName));
  if (request.integer && type->kind == ScalarKind::Float)
    return fail(ctx, e, std::string("expected an integer type, found ") + type->name);
  const std::string what = std::to_string(request.count) + " values of " + type->name + ", " +
                           request.what;
  auto push = [&](std::uint64_t index, double real, std::int64_t integer) -> Status {
    if (request.integer) {
      integers->push_back(integer);
      return Ok{};
    }
    if (Status s = checkValue(ctx, e, request, index, real); !s) return s;
    reals->push_back(real);
    return Ok{};
  };

  const char* formatText = e->Attribute("format");
  const std::string format = formatText ? formatText : "ascii";
  if (format == "ascii") {
    const char* text = e->GetText();
    const std::string_view body = text ? std::string_view(text) : std::string_view();
    if (request.count > body.size() / 2 + 1)
      return fail(ctx, e, "expected " + what + ", found only " + std::to_string(body.size()) +
                              " characters of text");
    if (request.integer)
      integers->reserve(std::size_t(request.count));
    else
      reals->reserve(std::size_t(request.count));
    const char* p = body.data();
    const char* end = p + body.size();
    std::uint64_t n = 0;
    auto isSpace = [](char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; };
    while (true) {
      while (p < end && isSpace(*p)) ++p;
      if (p == end) break;
      const char* tokenEnd = p;
      while (tokenEnd < end && !isSpace(*tokenEnd)) ++tokenEnd;
      if (n >= request.count) {
        // Count the surplus for the message.
        std::uint64_t extra = 0;
        for (const char* q = p; q < end;) {
          while (q < end && isSpace(*q)) ++q;
          if (q == end) break;
          ++extra;
          while (q < end && !isSpace(*q)) ++q;
        }
        return fail(ctx, e, "expected " + what + ", found " + std::to_string(n + extra));
      }
      const char* first = p < tokenEnd && *p == '+' ? p + 1 : p;
      double real = 0.0;
      std::int64_t integer = 0;
      bool good = false;
      if (type->kind == ScalarKind::Float) {
        const auto [ptr, ec] = std::from_chars(first, tokenEnd, real);
        good = ec == std::errc() && ptr == tokenEnd;
      } else if (type->kind == ScalarKind::Unsigned) {
        std::uint64_t u = 0;
        const auto [ptr, ec] = std::from_chars(first, tokenEnd, u);
        good = ec == std::errc() && ptr == tokenEnd &&
               u <= std::uint64_t(std::numeric_limits<std::int64_t>::max());
        integer = std::int64_t(u);
        real = double(u);
      } else {
        const auto [ptr, ec] = std::from_chars(first, tokenEnd, integer);
        good = ec == std::errc() && ptr == tokenEnd;
        real = double(integer);
      }
      if (!good)
        return fail(ctx, e, "value " + std::to_string(n) + ": expected a " + type->name +
                                " number, found \"" + excerpt(p, tokenEnd) + "\"");
      if (Status s = push(n, real, integer); !s) return s;
      ++n;
      p = tokenEnd;
    }
    if (n != request.count)
      return fail(ctx, e, "expected " + what + ", found " + std::to_string(n));
    return Ok{};
  }

  std::unique_ptr<ByteSource> source;
  if (format == "binary") {
    const char* text = e->GetText();
    source = std::make_unique<Base64Source>(text ? std::string_view(text) : std::string_view());
  } else if (format == "appended") {
    if (!ctx.hasAppended)
      return fail(ctx, e, "format=\"appended\" but the file has no <AppendedData>");
    Result<std::int64_t> offset = countAttribute(ctx, e, "offset");
    if (!offset) return Error{offset.error()};
    if (std::uint64_t(*offset) > ctx.appended.size())
      return fail(ctx, e, "offset " + std::to_string(*offset) + " is beyond the " +
                              std::to_string(ctx.appended.size()) + " bytes of <AppendedData>");
    const std::string_view rest = ctx.appended.substr(std::size_t(*offset));
    if (ctx.appendedBase64)
      source = std::make_unique<Base64Source>(rest);
    else
      source = std::make_unique<RawSource>(rest);
  } else {
    return fail(ctx, e, "attribute format: expected \"ascii\", \"binary\" or \"appended\", found " +
                            quoted(formatText));
  }
  const std::uint64_t expectedBytes = request.count * std::uint64_t(type->size);
  std::vector<std::uint8_t> bytes;
  if (Status s = readEncoded(ctx, e, *source, expectedBytes, what, bytes); !s) return s;
  if (request.integer)
    integers->reserve(std::size_t(request.count));
  else
    reals->reserve(std::size_t(request.count));
  for (std::uint64_t n = 0; n < request.count; ++n) {
    const std::uint8_t* p = bytes.data() + n * std::uint64_t(type->size);
    const std::uint64_t u = readUnsigned(p, type->size, ctx.bigEndian);
    double real = 0.0;
    std::int64_t integer = 0;
    switch (type->kind) {
      case ScalarKind::Float:
        if (type->size == 4) {
          real = double(std::bit_cast<float>(std::uint32_t(u)));
        } else {
          real = std::bit_cast<double>(u);
        }
        break;
      case ScalarKind::Unsigned:
        if (u > std::uint64_t(std::numeric_limits<std::int64_t>::max()))
          return fail(ctx, e, "value " + std::to_string(n) + " = " + std::to_string(u) +
                                  " is out of range");
        integer = std::int64_t(u);
        real = double(u);
        break;
      case ScalarKind::Signed: {
        // Sign-extend from the type's width.
        const int shift = 64 - 8 * type->size;
        integer = std::int64_t(u << shift) >> shift;
        real = double(integer);
        break;
      }
    }
    if (Status s = push(n, real, integer); !s) return s;
  }
  return Ok{};
}

/// NumberOfComponents (default 1), required to lie in [lo, hi].
Result<int> componentCount(const Context& ctx, const XMLElement* e, int lo, int hi) {
  Result<std::int64_t> n = countAttribute(ctx, e, "NumberOfComponents", 1);
  if (!n) return Error{n.error()};
  if (*n < lo || *n > hi)
    return fail(ctx, e, "NumberOfComponents: expected " +
                            (lo == hi ? std::to_string(lo)
                                      : std::to_string(lo) + ".." + std::to_string(hi)) +
                            ", found " + std::to_string(*n));
  return int(*n);
}

const XMLElement* findArray(const XMLElement* parent, const char* name) {
  for (const XMLElement* a = parent->FirstChildElement("DataArray"); a;
       a = a->NextSiblingElement("DataArray")) {
    const char* n = a->Attribute("Name");
    if (n && std::strcmp(n, name) == 0) return a;
  }
  return nullptr;
}

Result<const XMLElement*> requireChild(const Context& ctx, const XMLElement* parent,
                                       const char* name, const char* arrayName = nullptr) {
  const XMLElement* c =
      arrayName ? findArray(parent, arrayName) : parent->FirstChildElement(name);
  if (!c)
    return fail(ctx, parent, arrayName ? std::string("missing <DataArray Name=\"") + arrayName +
                                             "\">"
                                       : std::string("missing <") + name + ">");
  return c;
}

/// Accumulates pieces into a model.
struct Builder {
  Model model;
  std::map<std::string, int> fieldIndex;
  std::array<Eigen::MatrixXd, 4> lagrange;  ///< bernsteinFromEquispacedLagrange(n), n = 1..3

  Builder() {
    for (int n = 1; n <= 3; ++n) lagrange[n] = bernsteinFromEquispacedLagrange(n);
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

Status readPiece(const Context& ctx, const XMLElement* piece, Builder& b) {
  Result<std::int64_t> np = countAttribute(ctx, piece, "NumberOfPoints");
  if (!np) return Error{np.error()};
  Result<std::int64_t> nc = countAttribute(ctx, piece, "NumberOfCells");
  if (!nc) return Error{nc.error()};
  const std::uint64_t points = std::uint64_t(*np), cells = std::uint64_t(*nc);

  // Points.
  Result<const XMLElement*> pointsElement = requireChild(ctx, piece, "Points");
  if (!pointsElement) return Error{pointsElement.error()};
  Result<const XMLElement*> pointsArray = requireChild(ctx, *pointsElement, "DataArray");
  if (!pointsArray) return Error{pointsArray.error()};
  if (Result<int> c = componentCount(ctx, *pointsArray, 3, 3); !c) return Error{c.error()};
  std::vector<double> xyz;
  if (Status s = readArray(ctx, *pointsArray,
                           {points * 3, false, false, std::to_string(points) + " points × 3"},
                           &xyz, nullptr);
      !s)
    return s;

  // Cells.
  Result<const XMLElement*> cellsElement = requireChild(ctx, piece, "Cells");
  if (!cellsElement) return Error{cellsElement.error()};
  Result<const XMLElement*> offsetsArray = requireChild(ctx, *cellsElement, nullptr, "offsets");
  if (!offsetsArray) return Error{offsetsArray.error()};
  Result<const XMLElement*> typesArray = requireChild(ctx, *cellsElement, nullptr, "types");
  if (!typesArray) return Error{typesArray.error()};
  Result<const XMLElement*> connArray = requireChild(ctx, *cellsElement, nullptr, "connectivity");
  if (!connArray) return Error{connArray.error()};
  std::vector<std::int64_t> offsets, types, conn;
  if (Status s = readArray(ctx, *offsetsArray,
                           {cells, true, false, "one per cell (" + std::to_string(cells) + ")"},
                           nullptr, &offsets);
      !s)
    return s;
  std::int64_t previous = 0;
  for (std::uint64_t c = 0; c < cells; ++c) {
    const std::int64_t size = offsets[c] - previous;
    if (offsets[c] < previous || size > 64)
      return fail(ctx, *offsetsArray,
                  "cell " + std::to_string(c) + " has " + std::to_string(size) +
                      " points (offset " + std::to_string(offsets[c]) + " after " +
                      std::to_string(previous) + "); expected 8..64 for a hexahedron");
    previous = offsets[c];
  }
  if (Status s = readArray(ctx, *typesArray,
                           {cells, true, false, "one per cell (" + std::to_string(cells) + ")"},
                           nullptr, &types);
      !s)
    return s;
  const std::uint64_t connCount = cells ? std::uint64_t(offsets.back()) : 0;
  if (Status s = readArray(ctx, *connArray,
                           {connCount, true, false, "the last offset"}, nullptr, &conn);
      !s)
    return s;
  for (std::uint64_t n = 0; n < connCount; ++n)
    if (conn[n] < 0 || std::uint64_t(conn[n]) >= points)
      return fail(ctx, *connArray, "value " + std::to_string(n) + " = " + std::to_string(conn[n]) +
                                       " is not a point index (expected 0.." +
                                       std::to_string(std::int64_t(points) - 1) + ")");

  // Cell data: HigherOrderDegrees and fields.
  const XMLElement* cellData = piece->FirstChildElement("CellData");
  const XMLElement* degreesArray = nullptr;
  std::vector<double> degrees;
  if (cellData) {
    const char* degreesName = cellData->Attribute("HigherOrderDegrees");
    degreesArray = findArray(cellData, degreesName ? degreesName : "HigherOrderDegrees");
    if (degreesName && !degreesArray)
      return fail(ctx, cellData, std::string("missing <DataArray Name=\"") + degreesName +
                                     "\"> named by HigherOrderDegrees");
    if (degreesArray) {
      if (Result<int> c = componentCount(ctx, degreesArray, 3, 3); !c) return Error{c.error()};
      if (Status s = readArray(ctx, degreesArray, {cells * 3, false, false, "3 per cell"},
                               &degrees, nullptr);
          !s)
        return s;
    }
  }

  // Elements.
  const std::size_t firstElement = b.model.elements.size();
  std::vector<std::array<int, 3>> orders(cells);
  std::vector<double> dofs;
  std::int64_t start = 0;
  for (std::uint64_t c = 0; c < cells; ++c) {
    const std::int64_t count = offsets[c] - start;
    std::array<int, 3> order{1, 1, 1};
    if (types[c] == kHexahedron) {
      if (count != 8)
        return fail(ctx, *typesArray, "cell " + std::to_string(c) +
                                          ": a VTK_HEXAHEDRON has 8 points, found " +
                                          std::to_string(count));
    } else if (types[c] == kLagrangeHexahedron) {
      if (degreesArray) {
        for (int a = 0; a < 3; ++a) {
          const double d = degrees[c * 3 + std::size_t(a)];
          if (!(d >= 1 && d <= 3) || d != std::floor(d))
            return fail(ctx, degreesArray, "cell " + std::to_string(c) + ": degree " +
                                               std::to_string(d) + " in direction " +
                                               std::to_string(a + 1) + ", expected 1, 2 or 3");
          order[std::size_t(a)] = int(d);
        }
        const std::int64_t expect = std::int64_t(order[0] + 1) * (order[1] + 1) * (order[2] + 1);
        if (expect != count)
          return fail(ctx, degreesArray,
                      "cell " + std::to_string(c) + ": degrees (" + std::to_string(order[0]) +
                          "," + std::to_string(order[1]) + "," + std::to_string(order[2]) +
                          ") need " + std::to_string(expect) + " points, the cell has " +
                          std::to_string(count));
      } else {
        int n = 0;
        while (n < 4 && (n + 1) * (n + 1) * (n + 1) < count) ++n;
        if (n < 1 || n > 3 || (n + 1) * (n + 1) * (n + 1) != count)
          return fail(ctx, *typesArray,
                      "cell " + std::to_string(c) + ": a Lagrange hexahedron of order 1..3 has " +
                          "8, 27 or 64 points (or HigherOrderDegrees), found " +
                          std::to_string(count));
        order = {n, n, n};
      }
    } else {
      return fail(ctx, *typesArray,
                  "cell " + std::to_string(c) + ": unsupported cell type " +
                      std::to_string(types[c]) +
                      " (expected 12 VTK_HEXAHEDRON or 72 VTK_LAGRANGE_HEXAHEDRON)");
    }
    orders[c] = order;
    const int n1 = order[0] + 1, n2 = order[1] + 1, n3 = order[2] + 1;
    dofs.assign(std::size_t(n1 * n2 * n3 * 3), 0.0);
    for (int k = 0; k < n3; ++k)
      for (int j = 0; j < n2; ++j)
        for (int i = 0; i < n1; ++i) {
          const int local = lagrangeHexPointIndex(i, j, k, order, ctx.ordering);
          const std::int64_t p = conn[std::size_t(start + local)];
          for (int a = 0; a < 3; ++a) {
            const double v = xyz[std::size_t(p) * 3 + std::size_t(a)];
            if (!std::isfinite(v))
              return fail(ctx, *pointsArray, "point " + std::to_string(p) + " component " +
                                                 std::to_string(a) + " is " +
                                                 (std::isnan(v) ? "NaN" : "infinite"));
            dofs[std::size_t(((k * n2 + j) * n1 + i) * 3 + a)] = v;
          }
        }
    const std::array<Eigen::MatrixXd, 3> m{b.lagrange[std::size_t(order[0])],
                                           b.lagrange[std::size_t(order[1])],
                                           b.lagrange[std::size_t(order[2])]};
    Element element(CoordinateSystem{}, toBernstein(m, 3, dofs));
    static constexpr Basis1D kBases[4] = {Basis1D::LinearLagrange, Basis1D::LinearLagrange,
                                          Basis1D::QuadraticLagrange, Basis1D::CubicLagrange};
    element.basis = basisName({kBases[order[0]], kBases[order[1]], kBases[order[2]]});
    b.model.elements.push_back(std::move(element));
    start = offsets[c];
  }

  // Point data: Bernstein fields of each cell's degrees.
  if (const XMLElement* pointData = piece->FirstChildElement("PointData")) {
    for (const XMLElement* a = pointData->FirstChildElement("DataArray"); a;
         a = a->NextSiblingElement("DataArray")) {
      const char* name = a->Attribute("Name");
      if (!name || !*name) return fail(ctx, a, "missing attribute Name (the field's name)");
      Result<int> components = componentCount(ctx, a, 1, kMaxComponents);
      if (!components) return Error{components.error()};
      std::vector<double> values;
      if (Status s = readArray(ctx, a,
                               {points * std::uint64_t(*components), false, true,
                                std::to_string(points) + " points × " +
                                    std::to_string(*components) + " components"},
                               &values, nullptr);
          !s)
        return s;
      Result<Field*> field = b.field(ctx, a, name, *components);
      if (!field) return Error{field.error()};
      Field& f = **field;
      f.bernstein.resize(b.model.elements.size());
      start = 0;
      for (std::uint64_t c = 0; c < cells; ++c) {
        const std::array<int, 3>& order = orders[c];
        const int n1 = order[0] + 1, n2 = order[1] + 1, n3 = order[2] + 1;
        const int nc3 = *components;
        dofs.assign(std::size_t(n1 * n2 * n3 * nc3), 0.0);
        bool defined = true;
        for (int k = 0; k < n3 && defined; ++k)
          for (int j = 0; j < n2 && defined; ++j)
            for (int i = 0; i < n1 && defined; ++i) {
              const int local = lagrangeHexPointIndex(i, j, k, order, ctx.ordering);
              const std::int64_t p = conn[std::size_t(start + local)];
              for (int q = 0; q < nc3; ++q) {
                const double v = values[std::size_t(p) * std::size_t(nc3) + std::size_t(q)];
                if (std::isnan(v)) defined = false;
                dofs[std::size_t(((k * n2 + j) * n1 + i) * nc3 + q)] = v;
              }
            }
        if (defined) {
          const std::array<Eigen::MatrixXd, 3> m{b.lagrange[std::size_t(order[0])],
                                                 b.lagrange[std::size_t(order[1])],
                                                 b.lagrange[std::size_t(order[2])]};
          f.bernstein[firstElement + c] = toBernstein(m, nc3, dofs);
        }
        start = offsets[c];
      }
    }
  }

  // Other cell data: constant (degree 0) fields.
  if (cellData) {
    for (const XMLElement* a = cellData->FirstChildElement("DataArray"); a;
         a = a->NextSiblingElement("DataArray")) {
      if (a == degreesArray) continue;
      const char* name = a->Attribute("Name");
      if (!name || !*name) return fail(ctx, a, "missing attribute Name (the field's name)");
      Result<int> components = componentCount(ctx, a, 1, kMaxComponents);
      if (!components) return Error{components.error()};
      std::vector<double> values;
      const std::size_t nc3 = std::size_t(*components);
      if (Status s = readArray(ctx, a,
                               {cells * nc3, false, true,
                                std::to_string(cells) + " cells × " + std::to_string(nc3) +
                                    " components"},
                               &values, nullptr);
          !s)
        return s;
      Result<Field*> field = b.field(ctx, a, name, *components);
      if (!field) return Error{field.error()};
      Field& f = **field;
      f.bernstein.resize(b.model.elements.size());
      for (std::uint64_t c = 0; c < cells; ++c) {
        std::vector<double> v(values.begin() + std::ptrdiff_t(c * nc3),
                              values.begin() + std::ptrdiff_t((c + 1) * nc3));
        bool defined = true;
        for (double x : v) defined = defined && !std::isnan(x);
        if (defined) f.bernstein[firstElement + c] = BernsteinVolume({0, 0, 0}, int(nc3), v);
      }
    }
  }
  b.model.nodeCount += std::size_t(points);
  return Ok{};
}

int lineOf(std::string_view text, std::size_t pos) {
  int line = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

}  // namespace

Result<Model> readVtuModelFromBuffer(std::string_view contents,
                                     const std::filesystem::path& pathForMessages) {
  Context ctx;
  ctx.file = pathForMessages.string();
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

  // The appended data block may hold raw bytes, which are not XML: cut it out before parsing.
  std::string xml;
  std::string_view xmlText = contents;
  const std::size_t appendedTag = contents.find("<AppendedData");
  if (appendedTag != std::string_view::npos) {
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
    xmlText = xml;
  }

  tinyxml2::XMLDocument doc;
  if (doc.Parse(xmlText.data(), xmlText.size()) != tinyxml2::XML_SUCCESS)
    return Error{ctx.file + ":" + std::to_string(doc.ErrorLineNum()) +
                 ": not a well-formed XML file (truncated?): " + doc.ErrorStr()};
  const XMLElement* root = doc.RootElement();
  if (!root || std::strcmp(root->Name(), "VTKFile") != 0)
    return Error{ctx.file + ": expected the root element <VTKFile>, found " +
                 (root ? "<" + std::string(root->Name()) + ">" : std::string("none"))};
  const char* type = root->Attribute("type");
  if (!type || std::strcmp(type, "UnstructuredGrid") != 0)
    return fail(ctx, root, "attribute type: expected \"UnstructuredGrid\", found " + quoted(type));
  if (const char* version = root->Attribute("version")) {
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
    ctx.ordering = (major > 2 || (major == 2 && minor >= 2)) ? VtuNodeOrdering::Vtk9
                                                             : VtuNodeOrdering::Vtk8;
  } else {
    ctx.ordering = VtuNodeOrdering::Vtk8;
  }
  if (const char* order = root->Attribute("byte_order")) {
    if (std::strcmp(order, "BigEndian") == 0)
      ctx.bigEndian = true;
    else if (std::strcmp(order, "LittleEndian") != 0)
      return fail(ctx, root, "attribute byte_order: expected \"LittleEndian\" or \"BigEndian\", found " +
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
      return fail(ctx, root, "attribute compressor: expected \"vtkZLibDataCompressor\" (or none), found " +
                                 quoted(compressor));
    ctx.zlib = true;
  }
  if (ctx.hasAppended) {
    const XMLElement* appended = root->FirstChildElement("AppendedData");
    if (!appended)
      return Error{ctx.file + ":" + std::to_string(ctx.appendedLine) +
                   ": <AppendedData> is not a child of <VTKFile>"};
    const char* encoding = appended->Attribute("encoding");
    if (encoding && std::strcmp(encoding, "base64") == 0)
      ctx.appendedBase64 = true;
    else if (!encoding || std::strcmp(encoding, "raw") != 0)
      return fail(ctx, appended, "attribute encoding: expected \"raw\" or \"base64\", found " +
                                     quoted(encoding));
  }

  const XMLElement* grid = root->FirstChildElement("UnstructuredGrid");
  if (!grid) return fail(ctx, root, "missing <UnstructuredGrid>");
  const XMLElement* piece = grid->FirstChildElement("Piece");
  if (!piece) return fail(ctx, grid, "missing <Piece>");
  Builder b;
  for (; piece; piece = piece->NextSiblingElement("Piece"))
    if (Status s = readPiece(ctx, piece, b); !s) return Error{s.error()};
  for (Field& f : b.model.fields) f.bernstein.resize(b.model.elements.size());
  if (b.model.elements.empty()) return fail(ctx, grid, "no cells (expected at least one hexahedron)");
  b.model.name = pathForMessages.stem().string();
  b.model.source = ctx.file;
  return std::move(b.model);
}

Result<Model> readVtuModel(const std::filesystem::path& path) {
  Result<std::string> contents = readFile(path);
  if (!contents) return Error{contents.error()};
  return readVtuModelFromBuffer(*contents, path);
}

// ------------------------------------------------------------------------------------------
// Writer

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

}  // namespace

Result<std::string> vtuModelToString(const Model& model, int order,
                                     const VtuWriteOptions& options) {
  if (order < 1 || order > 3)
    return Error{"VTU writer: order must be 1, 2 or 3, found " + std::to_string(order)};
  if (model.elements.empty()) return Error{"VTU writer: model '" + model.name + "' has no elements"};
  const VtuNodeOrdering ordering =
      options.legacyNodeOrdering ? VtuNodeOrdering::Vtk8 : VtuNodeOrdering::Vtk9;
  const std::array<int, 3> orders{order, order, order};
  const int n = order + 1, perCell = n * n * n;
  // ξ of each local point of a cell.
  std::vector<Eigen::Vector3d> localXi(static_cast<std::size_t>(perCell));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        localXi[std::size_t(lagrangeHexPointIndex(i, j, k, orders, ordering))] =
            Eigen::Vector3d(i, j, k) / double(order);
  const std::size_t cells = model.elements.size();
  const std::size_t points = cells * std::size_t(perCell);

  std::vector<double> xyz(points * 3);
  for (std::size_t e = 0; e < cells; ++e)
    for (int l = 0; l < perCell; ++l) {
      const Eigen::Vector3d x = model.elements[e].worldFromXi(localXi[std::size_t(l)]);
      for (int a = 0; a < 3; ++a) xyz[(e * std::size_t(perCell) + std::size_t(l)) * 3 + std::size_t(a)] = x[a];
    }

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

  out += "      <PointData>\n";
  std::vector<double> values;
  double value[kMaxComponents];
  for (const Field& f : model.fields) {
    if (f.components < 1 || f.components > kMaxComponents) continue;
    values.assign(points * std::size_t(f.components), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t e = 0; e < cells; ++e)
      for (int l = 0; l < perCell; ++l)
        if (f.evaluate(int(e), localXi[std::size_t(l)], value))
          for (int c = 0; c < f.components; ++c)
            values[(e * std::size_t(perCell) + std::size_t(l)) * std::size_t(f.components) +
                   std::size_t(c)] = value[c];
    std::string attributes = "Name=\"" + xmlEscape(f.name) + "\" NumberOfComponents=\"" +
                             std::to_string(f.components) + "\"";
    if (int(f.componentNames.size()) == f.components)
      for (int c = 0; c < f.components; ++c)
        attributes += " ComponentName" + std::to_string(c) + "=\"" +
                      xmlEscape(f.componentNames[std::size_t(c)]) + "\"";
    writer.reals(out, attributes, values);
  }
  out += "      </PointData>\n";

  out += "      <CellData HigherOrderDegrees=\"HigherOrderDegrees\">\n";
  std::vector<std::int64_t> integers(cells * 3, order);
  writer.integers(out, "Int32", 4, "Name=\"HigherOrderDegrees\" NumberOfComponents=\"3\"",
                  integers);
  out += "      </CellData>\n";

  out += "      <Points>\n";
  writer.reals(out, "Name=\"Points\" NumberOfComponents=\"3\"", xyz);
  out += "      </Points>\n      <Cells>\n";
  integers.resize(points);
  for (std::size_t p = 0; p < points; ++p) integers[p] = std::int64_t(p);
  writer.integers(out, "Int64", 8, "Name=\"connectivity\"", integers);
  integers.resize(cells);
  for (std::size_t c = 0; c < cells; ++c) integers[c] = std::int64_t((c + 1) * std::size_t(perCell));
  writer.integers(out, "Int64", 8, "Name=\"offsets\"", integers);
  integers.assign(cells, kLagrangeHexahedron);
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
