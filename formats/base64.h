#pragma once
/// Base64 (RFC 4648, standard alphabet) as VTK XML files use it for `format="binary"` data
/// arrays and `encoding="base64"` appended data.
///
/// VTK writers encode a data array's header and its payload either as one base64 stream or as
/// two streams written back to back (each with its own '=' padding). The decoder therefore works
/// group by group (4 characters → 1..3 bytes) and accepts padding at the end of any group, so
/// both layouts decode to the same byte sequence. Whitespace between characters is skipped.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace xiray {

/// Base64 text of `bytes` with '=' padding and no line breaks.
std::string encodeBase64(std::span<const std::uint8_t> bytes);

/// Incremental decoder over a base64 text; it does not own the text.
class Base64Decoder {
 public:
  explicit Base64Decoder(std::string_view text) : text_(text) {}

  /// Appends the next `count` decoded bytes to `out`. False (with error() set, naming the
  /// character offset and what was found) on a character outside the alphabet, a malformed
  /// group, or when the text ends before `count` bytes.
  bool read(std::size_t count, std::vector<std::uint8_t>& out);
  /// Decodes everything that is left.
  bool readAll(std::vector<std::uint8_t>& out);
  /// Upper bound of the bytes still decodable (3 per 4 characters left).
  std::size_t remainingBound() const { return pending_.size() + (text_.size() - pos_) / 4 * 3 + 3; }
  const std::string& error() const { return error_; }

 private:
  /// Decodes one 4-character group into pending_; false at the end of the text or on an error.
  bool decodeGroup();

  std::string_view text_;
  std::size_t pos_ = 0;
  std::vector<std::uint8_t> pending_;
  std::size_t pendingPos_ = 0;
  std::string error_;
};

}  // namespace xiray
