#include "formats/base64.h"

#include <algorithm>
#include <array>

namespace xiray {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int sextet(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

bool isSpace(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

std::string describeChar(char c) {
  const unsigned char u = static_cast<unsigned char>(c);
  if (u >= 0x21 && u < 0x7f) return std::string("'") + c + "'";
  static const char hex[] = "0123456789abcdef";
  return std::string("byte 0x") + hex[u >> 4] + hex[u & 15];
}

}  // namespace

std::string encodeBase64(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t(bytes[i]) << 16) | (std::uint32_t(bytes[i + 1]) << 8) |
                            std::uint32_t(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t(bytes[i]) << 16;
    if (rest == 2) v |= std::uint32_t(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

bool Base64Decoder::decodeGroup() {
  std::array<char, 4> group{};
  std::array<std::size_t, 4> where{};
  int n = 0;
  while (n < 4 && pos_ < text_.size()) {
    const char c = text_[pos_];
    if (isSpace(c)) {
      ++pos_;
      continue;
    }
    where[n] = pos_;
    group[n++] = c;
    ++pos_;
  }
  if (n == 0) return false;
  if (n < 4) {
    error_ = "base64 text ends inside a 4-character group at character " +
             std::to_string(text_.size());
    return false;
  }
  int padding = 0;
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) {
    if (group[k] == '=') {
      if (k < 2) {
        error_ = "'=' padding at position " + std::to_string(k + 1) +
                 " of a base64 group (character " + std::to_string(where[k]) + ")";
        return false;
      }
      ++padding;
      v <<= 6;
      continue;
    }
    const int s = sextet(group[k]);
    if (s < 0 || padding > 0) {
      error_ = "invalid base64 character " + describeChar(group[k]) + " at character " +
               std::to_string(where[k]) + " (expected A-Z, a-z, 0-9, '+', '/' or '=' padding)";
      return false;
    }
    v = (v << 6) | std::uint32_t(s);
  }
  pending_.clear();
  pendingPos_ = 0;
  pending_.push_back(std::uint8_t(v >> 16));
  if (padding < 2) pending_.push_back(std::uint8_t(v >> 8));
  if (padding < 1) pending_.push_back(std::uint8_t(v));
  return true;
}

bool Base64Decoder::read(std::size_t count, std::vector<std::uint8_t>& out) {
  while (count > 0) {
    if (pendingPos_ == pending_.size()) {
      if (!decodeGroup()) {
        if (error_.empty())
          error_ = "base64 data ends early: " + std::to_string(count) + " more bytes expected";
        return false;
      }
    }
    const std::size_t take = std::min(count, pending_.size() - pendingPos_);
    out.insert(out.end(), pending_.begin() + std::ptrdiff_t(pendingPos_),
               pending_.begin() + std::ptrdiff_t(pendingPos_ + take));
    pendingPos_ += take;
    count -= take;
  }
  return true;
}

bool Base64Decoder::readAll(std::vector<std::uint8_t>& out) {
  out.insert(out.end(), pending_.begin() + std::ptrdiff_t(pendingPos_), pending_.end());
  pendingPos_ = pending_.size();
  while (decodeGroup()) {
    out.insert(out.end(), pending_.begin(), pending_.end());
    pendingPos_ = pending_.size();
  }
  return error_.empty();
}

}  // namespace xiray
