#pragma once
/// EX reader: the tokenizer. The text helpers every part of the reader uses
/// (trim, split, integers after a key, quoting for messages) and ExLineReader, which walks an
/// EX file's lines and reads the whitespace-separated numbers and tokens of its data blocks.
/// Every error it makes names the file and the line.
///
/// Neighbours (all internal to the EX reader; the public API is formats/ex_reader.h):
/// formats/ex_records.h (what the parser produces), formats/ex_headers.h (node and element
/// field headers), formats/ex_parser.h (the keyword loop and the Node:/Element: records),
/// formats/ex_theta.h (θ wrap), formats/ex_assembler.h (records → Model).

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.h"

namespace xiray::ex {

/// `s` without leading and trailing whitespace.
std::string_view trim(std::string_view s);
bool startsWith(std::string_view s, std::string_view prefix);
/// The pieces of `s` between the separators, each trimmed.
std::vector<std::string_view> split(std::string_view s, char sep);
/// "a(2),b,c(3)" split at commas outside parentheses, each piece trimmed.
std::vector<std::string_view> splitTopLevel(std::string_view s);
/// The whole of `s` (trimmed) as an integer; nullopt if it is not one.
std::optional<long> parseInt(std::string_view s);
/// Integer after "key" (e.g. "#Components=") in s, tolerating spaces; nullopt if absent.
std::optional<long> intAfter(std::string_view s, std::string_view key);
/// `s` in single quotes for a message, cut after 80 characters.
std::string quote(std::string_view s);

/// The lines of one EX file and a position in them: the current line, and within a data block
/// (a list of numbers after "Values:", "Nodes:", ... that may wrap over lines) the column.
/// The lines are views into the text given to the constructor, which must outlive the reader.
class ExLineReader {
 public:
  ExLineReader(std::string fileName, const std::string& text);

  const std::string& file() const { return file_; }
  std::size_t lineCount() const { return lines_.size(); }
  /// 0-based index of the current line (to check that a step made progress).
  std::size_t lineIndex() const { return ln_; }
  /// The current line, trimmed; empty at the end of the file.
  std::string_view line() const;
  bool atEnd() const { return ln_ >= lines_.size(); }
  /// On to the next line.
  void next() { ++ln_; }
  /// "FILE:LINE" of the current line.
  std::string here() const;
  /// "FILE:LINE: what" at the current line (the last line at the end of the file).
  Error err(const std::string& what) const;

  /// Starts a data block after the ':' of the current line ("Values: 1 2 3").
  void startDataAfterColon();
  /// Whether a data block continues on the current line.
  bool inDataBlock() const { return col_ > 0; }
  /// Ends a data block: the rest of its last line must be empty; then on to the next line.
  std::optional<Error> finishLine();
  /// The next whitespace-separated token of a data block, which may wrap over lines; false at
  /// the end of the file.
  bool nextToken(std::string_view& token);
  /// The next `n` tokens of the data block; `what` names them in the error.
  std::optional<Error> readTokens(std::size_t n, std::vector<std::string>& out,
                                  const std::string& what);
  /// The next `n` tokens of the data block as finite numbers.
  std::optional<Error> readNumbers(std::size_t n, std::vector<double>& out,
                                   const std::string& what);

 private:
  /// "FILE:LAST_LINE: expected n WHAT, found FOUND before the end of the file (truncated?)".
  Error truncated(std::size_t n, std::size_t found, const std::string& what) const;

  std::string file_;
  std::vector<std::string_view> lines_;
  std::size_t ln_ = 0;
  std::size_t col_ = 0;  // > 0 while a numeric block continues on line ln_
};

}  // namespace xiray::ex
