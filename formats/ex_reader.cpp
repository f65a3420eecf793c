// EX reader: the entry points of formats/ex_reader.h. readExModel reads each file (gzip or
// plain), refuses binary data, runs formats/ex_parser.h over it into one ExData, then
// formats/ex_assembler.h builds the Model. The other parts of the reader, each a file pair:
// formats/ex_tokenizer (lines and tokens), formats/ex_records.h (what is read),
// formats/ex_headers (#Fields= headers), formats/ex_parser (keywords and records),
// formats/ex_theta (θ wrap), formats/ex_assembler (records → Model).
#include "formats/ex_reader.h"

#include <zlib.h>

#include <algorithm>
#include <optional>

#include "formats/atomic_file.h"
#include "formats/ex_assembler.h"
#include "formats/ex_parser.h"
#include "formats/ex_records.h"

namespace xiray {

Result<std::string> readMaybeGzipFile(const std::filesystem::path& file) {
  Result<std::string> raw = readFile(file);
  if (!raw) return raw;
  const std::string& bytes = raw.value();
  if (bytes.size() < 2 || static_cast<unsigned char>(bytes[0]) != 0x1f ||
      static_cast<unsigned char>(bytes[1]) != 0x8b)
    return raw;
  gzFile gz = gzopen(file.string().c_str(), "rb");
  if (!gz) return Error{file.string() + ": cannot open as gzip stream"};
  std::string out;
  char buffer[1 << 16];
  // Bounded: gzread returns 0 at the end and < 0 on error; each call consumes input.
  for (;;) {
    const int n = gzread(gz, buffer, sizeof(buffer));
    if (n < 0) {
      int code = 0;
      const std::string why = gzerror(gz, &code);
      gzclose(gz);
      return Error{file.string() + ": corrupt gzip data after " + std::to_string(out.size()) +
                   " bytes: " + why};
    }
    if (n == 0) break;
    out.append(buffer, static_cast<size_t>(n));
  }
  gzclose(gz);
  return out;
}

namespace {

/// A binary file: NUL or other control bytes that EX text never holds.
std::optional<Error> refuseBinary(const std::filesystem::path& f, const std::string& t) {
  size_t lineNo = 1;
  for (size_t i = 0; i < t.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(t[i]);
    if (ch == '\n') ++lineNo;
    if (ch < 0x20 && ch != '\n' && ch != '\r' && ch != '\t' && ch != '\f' && ch != '\v')
      return Error{f.string() + ":" + std::to_string(lineNo) +
                   ": expected EX text, found binary data (byte 0x" +
                   "0123456789abcdef"[ch >> 4] + "0123456789abcdef"[ch & 15] + " at offset " +
                   std::to_string(i) + ")"};
  }
  return std::nullopt;
}

}  // namespace

Result<Model> readExModel(const std::vector<std::filesystem::path>& files,
                          const ExReadOptions& options) {
  if (files.empty()) return Error{"readExModel: no files given"};
  // Node files first (legacy element maps resolve against node declarations), then the rest
  // in the order given. Assembly happens after all files are read, so this is belt and braces.
  std::vector<std::filesystem::path> ordered;
  auto isNodeFile = [](const std::filesystem::path& p) {
    std::filesystem::path q = p;
    if (q.extension() == ".gz") q = q.stem();
    return q.extension() == ".exnode";
  };
  for (const auto& f : files)
    if (isNodeFile(f)) ordered.push_back(f);
  for (const auto& f : files)
    if (!isNodeFile(f)) ordered.push_back(f);

  ex::ExData data;
  std::string endOfInput;  // "file:LINE" of the last line read
  for (const auto& f : ordered) {
    Result<std::string> text = readMaybeGzipFile(f);
    if (!text) return Error{text.error()};
    const std::string& t = text.value();
    if (auto e = refuseBinary(f, t)) return *e;
    std::filesystem::path plain = f;
    if (plain.extension() == ".gz") plain = plain.stem();
    ex::ExParser parser(f.string(), t, data,
                        plain.extension() == ".exdata" ? "datapoints" : "nodes");
    Status s = parser.run();
    if (!s) return Error{s.error()};
    endOfInput = f.string() + ":" + std::to_string(std::max<size_t>(1, parser.lineCount()));
  }

  std::string names;
  for (const auto& f : files) names += (names.empty() ? "" : ", ") + f.string();
  return ex::assembleExModel(data, options, {files.front().stem().string(), names, endOfInput});
}

}  // namespace xiray
