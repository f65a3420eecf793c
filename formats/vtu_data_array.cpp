// VTU reader: one <DataArray> (see formats/vtu_data_array.h). In order: the messages, the
// attribute helpers, the byte sources (inline base64, appended raw or base64), the binary
// header and zlib blocks (readEncoded), then readArray: ASCII text or decoded bytes to values.
// Neighbours: formats/vtu_reader.cpp calls it; formats/base64.cpp decodes base64.
#include "formats/vtu_data_array.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <zlib.h>

#include "formats/base64.h"

namespace xiray::vtu {

namespace {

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

/// Up to 40 characters of [begin, end) with bytes outside printable ASCII shown as '?'.
std::string excerpt(const char* begin, const char* end) {
  std::string out;
  for (const char* p = begin; p < end && out.size() < 40; ++p)
    out += (*p >= 0x20 && *p < 0x7f) ? *p : '?';
  return out;
}

}  // namespace

Error fail(const Context& ctx, const XMLElement* e, const std::string& what) {
  return Error{ctx.file + ":" + std::to_string(e->GetLineNum()) + ": " + describe(e) + ": " +
               what};
}

std::string quoted(const char* s) {
  return s ? "\"" + excerpt(s, s + std::strlen(s)) + "\"" : "nothing";
}

Result<std::int64_t> countAttribute(const Context& ctx, const XMLElement* e, const char* name,
                                    std::optional<std::int64_t> fallback) {
  const char* text = e->Attribute(name);
  if (!text) {
    if (fallback) return *fallback;
    return fail(ctx, e, std::string("missing attribute ") + name + " (expected a count)");
  }
  std::int64_t v = 0;
  const char* end = text + std::strlen(text);
  const auto [ptr, ec] = std::from_chars(text, end, v);
  if (ec != std::errc() || ptr != end || v < 0 || v > kMaxCount)
    return fail(ctx, e,
                std::string("attribute ") + name + ": expected an integer in [0, 2^40], found " +
                    quoted(text));
  return v;
}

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
                                       const char* name, const char* arrayName) {
  const XMLElement* c =
      arrayName ? findArray(parent, arrayName) : parent->FirstChildElement(name);
  if (!c)
    return fail(ctx, parent, arrayName ? std::string("missing <DataArray Name=\"") + arrayName +
                                             "\">"
                                       : std::string("missing <") + name + ">");
  return c;
}

// ------------------------------------------------------------------------------------------
// Bytes: the sources an array's bytes come from, its binary header and zlib blocks.

namespace {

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

/// `words` words of the file's header type (UInt32 or UInt64) from the front of `source`.
Status readHeaderWords(const Context& ctx, const XMLElement* e, ByteSource& source,
                       std::size_t words, std::vector<std::uint64_t>& values) {
  const int hs = ctx.headerSize;
  std::vector<std::uint8_t> header;
  if (words > source.remainingBound() / std::size_t(hs) + 1 ||
      !source.read(words * std::size_t(hs), header))
    return fail(ctx, e, "cannot read the binary header (" + std::to_string(words) + " " +
                            (hs == 4 ? "UInt32" : "UInt64") + " words): " +
                            (source.error().empty() ? "the data end early" : source.error()));
  values.resize(words);
  for (std::size_t w = 0; w < words; ++w)
    values[w] = readUnsigned(header.data() + w * std::size_t(hs), hs, ctx.bigEndian);
  return Ok{};
}

/// Uncompressed data: one header word (the byte count), then the bytes.
Status readPlainBytes(const Context& ctx, const XMLElement* e, ByteSource& source,
                      std::uint64_t expectedBytes, const std::string& what,
                      std::vector<std::uint8_t>& bytes) {
  std::vector<std::uint64_t> h;
  if (Status s = readHeaderWords(ctx, e, source, 1, h); !s) return s;
  if (h[0] != expectedBytes)
    return fail(ctx, e, "binary header gives " + std::to_string(h[0]) + " bytes, expected " +
                            std::to_string(expectedBytes) + " (" + what + ")");
  if (expectedBytes > source.remainingBound() || !source.read(expectedBytes, bytes))
    return fail(ctx, e, "cannot read the binary data (" + what + "): " +
                            (source.error().empty() ? "the data end early" : source.error()));
  return Ok{};
}

/// vtkZLibDataCompressor data: header words [blocks, block size, last block size, compressed
/// size of each block], then the compressed blocks, each inflated to its size.
Status readZlibBytes(const Context& ctx, const XMLElement* e, ByteSource& source,
                     std::uint64_t expectedBytes, const std::string& what,
                     std::vector<std::uint8_t>& bytes) {
  const int hs = ctx.headerSize;
  std::vector<std::uint64_t> h;
  if (Status s = readHeaderWords(ctx, e, source, 3, h); !s) return s;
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
  if (blocks - 1 > 0 &&
      blockSize > (std::numeric_limits<std::uint64_t>::max() - last) / (blocks - 1))
    return fail(ctx, e, "invalid zlib header: total size overflows");
  const std::uint64_t total = (blocks - 1) * blockSize + last;
  if (total != expectedBytes)
    return fail(ctx, e, "zlib header gives " + std::to_string(total) + " bytes, expected " +
                            std::to_string(expectedBytes) + " (" + what + ")");
  std::vector<std::uint64_t> sizes;
  if (Status s = readHeaderWords(ctx, e, source, std::size_t(blocks), sizes); !s) return s;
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

/// Where an array's bytes come from: inline base64, or appended raw or base64 data at the
/// array's offset.
Result<std::unique_ptr<ByteSource>> byteSourceFor(const Context& ctx, const XMLElement* e,
                                                  const std::string& format,
                                                  const char* formatText) {
  if (format == "binary") {
    const char* text = e->GetText();
    return std::unique_ptr<ByteSource>(
        std::make_unique<Base64Source>(text ? std::string_view(text) : std::string_view()));
  }
  if (format != "appended")
    return fail(ctx, e, "attribute format: expected \"ascii\", \"binary\" or \"appended\", found " +
                            quoted(formatText));
  if (!ctx.hasAppended)
    return fail(ctx, e, "format=\"appended\" but the file has no <AppendedData>");
  Result<std::int64_t> offset = countAttribute(ctx, e, "offset");
  if (!offset) return Error{offset.error()};
  if (std::uint64_t(*offset) > ctx.appended.size())
    return fail(ctx, e, "offset " + std::to_string(*offset) + " is beyond the " +
                            std::to_string(ctx.appended.size()) + " bytes of <AppendedData>");
  const std::string_view rest = ctx.appended.substr(std::size_t(*offset));
  if (ctx.appendedBase64) return std::unique_ptr<ByteSource>(std::make_unique<Base64Source>(rest));
  return std::unique_ptr<ByteSource>(std::make_unique<RawSource>(rest));
}

// ------------------------------------------------------------------------------------------
// Values: the array's scalar type, ASCII tokens or decoded bytes to doubles or integers.

/// Where readArray's values go: `reals` (finite, or NaN where the request allows it) or
/// `integers`.
class ValueSink {
 public:
  ValueSink(const Context& ctx, const XMLElement* e, const ArrayRequest& request,
            std::vector<double>* reals, std::vector<std::int64_t>* integers)
      : ctx_(ctx), e_(e), request_(request), reals_(reals), integers_(integers) {}

  void reserve() {
    if (request_.integer)
      integers_->reserve(std::size_t(request_.count));
    else
      reals_->reserve(std::size_t(request_.count));
  }

  Status push(std::uint64_t index, double real, std::int64_t integer) {
    if (request_.integer) {
      integers_->push_back(integer);
      return Ok{};
    }
    if (std::isinf(real) || (std::isnan(real) && !request_.allowNaN))
      return fail(ctx_, e_, "value " + std::to_string(index) + " is " +
                                (std::isnan(real) ? "NaN" : "infinite") +
                                ", expected a finite number");
    reals_->push_back(real);
    return Ok{};
  }

 private:
  const Context& ctx_;
  const XMLElement* e_;
  const ArrayRequest& request_;
  std::vector<double>* reals_;
  std::vector<std::int64_t>* integers_;
};

/// The array's `type` attribute; an integer request refuses Float32 and Float64.
Result<const ScalarType*> scalarTypeOf(const Context& ctx, const XMLElement* e,
                                       const ArrayRequest& request) {
  const char* typeName = e->Attribute("type");
  const ScalarType* type = nullptr;
  for (const ScalarType& t : kScalarTypes)
    if (typeName && std::strcmp(typeName, t.name) == 0) type = &t;
  if (!type)
    return fail(ctx, e, "attribute type: expected Int8..Int64, UInt8..UInt64, Float32 or "
                        "Float64, found " + quoted(typeName));
  if (request.integer && type->kind == ScalarKind::Float)
    return fail(ctx, e, std::string("expected an integer type, found ") + type->name);
  return type;
}

bool isSpace(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

/// The whitespace-separated tokens in [p, end).
std::uint64_t countTokens(const char* p, const char* end) {
  std::uint64_t n = 0;
  for (const char* q = p; q < end;) {
    while (q < end && isSpace(*q)) ++q;
    if (q == end) break;
    ++n;
    while (q < end && !isSpace(*q)) ++q;
  }
  return n;
}

/// One ASCII token [first, end) (a leading '+' already skipped) as a value of `type`.
bool parseToken(const ScalarType& type, const char* first, const char* end, double& real,
                std::int64_t& integer) {
  if (type.kind == ScalarKind::Float) {
    const auto [ptr, ec] = std::from_chars(first, end, real);
    return ec == std::errc() && ptr == end;
  }
  if (type.kind == ScalarKind::Unsigned) {
    std::uint64_t u = 0;
    const auto [ptr, ec] = std::from_chars(first, end, u);
    integer = std::int64_t(u);
    real = double(u);
    return ec == std::errc() && ptr == end &&
           u <= std::uint64_t(std::numeric_limits<std::int64_t>::max());
  }
  const auto [ptr, ec] = std::from_chars(first, end, integer);
  real = double(integer);
  return ec == std::errc() && ptr == end;
}

/// format="ascii": exactly request.count whitespace-separated numbers of `type`.
Status readAsciiValues(const Context& ctx, const XMLElement* e, const ScalarType& type,
                       std::uint64_t count, const std::string& what, ValueSink& sink) {
  const char* text = e->GetText();
  const std::string_view body = text ? std::string_view(text) : std::string_view();
  if (count > body.size() / 2 + 1)
    return fail(ctx, e, "expected " + what + ", found only " + std::to_string(body.size()) +
                            " characters of text");
  sink.reserve();
  const char* p = body.data();
  const char* end = p + body.size();
  std::uint64_t n = 0;
  while (true) {
    while (p < end && isSpace(*p)) ++p;
    if (p == end) break;
    const char* tokenEnd = p;
    while (tokenEnd < end && !isSpace(*tokenEnd)) ++tokenEnd;
    if (n >= count)
      return fail(ctx, e,
                  "expected " + what + ", found " + std::to_string(n + countTokens(p, end)));
    const char* first = p < tokenEnd && *p == '+' ? p + 1 : p;
    double real = 0.0;
    std::int64_t integer = 0;
    if (!parseToken(type, first, tokenEnd, real, integer))
      return fail(ctx, e, "value " + std::to_string(n) + ": expected a " + type.name +
                              " number, found \"" + excerpt(p, tokenEnd) + "\"");
    if (Status s = sink.push(n, real, integer); !s) return s;
    ++n;
    p = tokenEnd;
  }
  if (n != count) return fail(ctx, e, "expected " + what + ", found " + std::to_string(n));
  return Ok{};
}

/// Decoded bytes: `count` values of `type` in the file's byte order.
Status decodeValues(const Context& ctx, const XMLElement* e, const ScalarType& type,
                    std::uint64_t count, const std::vector<std::uint8_t>& bytes,
                    ValueSink& sink) {
  sink.reserve();
  for (std::uint64_t n = 0; n < count; ++n) {
    const std::uint8_t* p = bytes.data() + n * std::uint64_t(type.size);
    const std::uint64_t u = readUnsigned(p, type.size, ctx.bigEndian);
    double real = 0.0;
    std::int64_t integer = 0;
    switch (type.kind) {
      case ScalarKind::Float:
        if (type.size == 4) {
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
        const int shift = 64 - 8 * type.size;
        integer = std::int64_t(u << shift) >> shift;
        real = double(integer);
        break;
      }
    }
    if (Status s = sink.push(n, real, integer); !s) return s;
  }
  return Ok{};
}

}  // namespace

Status readArray(const Context& ctx, const XMLElement* e, const ArrayRequest& request,
                 std::vector<double>* reals, std::vector<std::int64_t>* integers) {
  Result<const ScalarType*> type = scalarTypeOf(ctx, e, request);
  if (!type) return Error{type.error()};
  const ScalarType& t = **type;
  const std::string what = std::to_string(request.count) + " values of " + t.name + ", " +
                           request.what;
  ValueSink sink(ctx, e, request, reals, integers);
  const char* formatText = e->Attribute("format");
  const std::string format = formatText ? formatText : "ascii";
  if (format == "ascii") return readAsciiValues(ctx, e, t, request.count, what, sink);
  Result<std::unique_ptr<ByteSource>> source = byteSourceFor(ctx, e, format, formatText);
  if (!source) return Error{source.error()};
  const std::uint64_t expectedBytes = request.count * std::uint64_t(t.size);
  std::vector<std::uint8_t> bytes;
  ByteSource& s = **source;
  if (Status st = ctx.zlib ? readZlibBytes(ctx, e, s, expectedBytes, what, bytes)
                           : readPlainBytes(ctx, e, s, expectedBytes, what, bytes);
      !st)
    return st;
  return decodeValues(ctx, e, t, request.count, bytes, sink);
}

}  // namespace xiray::vtu
