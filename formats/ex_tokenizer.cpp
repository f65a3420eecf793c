// EX reader: the tokenizer (see formats/ex_tokenizer.h). Neighbours:
// formats/ex_headers.cpp and formats/ex_parser.cpp read through it.
#include "formats/ex_tokenizer.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace xiray::ex {

using std::string_view;

string_view trim(string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool startsWith(string_view s, string_view p) { return s.substr(0, p.size()) == p; }

std::vector<string_view> split(string_view s, char sep) {
  std::vector<string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      out.push_back(trim(s.substr(start, i - start)));
      start = i + 1;
    }
  return out;
}

std::vector<string_view> splitTopLevel(string_view s) {
  std::vector<string_view> out;
  int depth = 0;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i) {
    if (i < s.size() && s[i] == '(') ++depth;
    if (i < s.size() && s[i] == ')') --depth;
    if (i == s.size() || (s[i] == ',' && depth == 0)) {
      out.push_back(trim(s.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

std::optional<long> parseInt(string_view s) {
  s = trim(s);
  long v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

std::optional<long> intAfter(string_view s, string_view key) {
  const size_t p = s.find(key);
  if (p == string_view::npos) return std::nullopt;
  size_t a = p + key.size();
  while (a < s.size() && s[a] == ' ') ++a;
  size_t b = a;
  if (b < s.size() && (s[b] == '-' || s[b] == '+')) ++b;
  while (b < s.size() && std::isdigit(static_cast<unsigned char>(s[b]))) ++b;
  return parseInt(s.substr(a, b - a));
}

std::string quote(string_view s) {
  if (s.size() > 80) return "'" + std::string(s.substr(0, 80)) + "…'";
  return "'" + std::string(s) + "'";
}

ExLineReader::ExLineReader(std::string fileName, const std::string& text)
    : file_(std::move(fileName)) {
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i)
    if (i == text.size() || text[i] == '\n') {
      string_view line(text.data() + start, i - start);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      lines_.push_back(line);
      start = i + 1;
    }
  if (!lines_.empty() && lines_.back().empty()) lines_.pop_back();
}

string_view ExLineReader::line() const {
  return ln_ < lines_.size() ? trim(lines_[ln_]) : string_view();
}

std::string ExLineReader::here() const { return file_ + ":" + std::to_string(ln_ + 1); }

Error ExLineReader::err(const std::string& what) const {
  return Error{file_ + ":" +
               std::to_string(std::min(ln_, lines_.size() == 0 ? 0 : lines_.size() - 1) + 1) +
               ": " + what};
}

void ExLineReader::startDataAfterColon() { col_ = lines_[ln_].find(':') + 1; }

std::optional<Error> ExLineReader::finishLine() {
  if (col_ == 0) return std::nullopt;
  const string_view rest = trim(lines_[ln_].substr(std::min(col_, lines_[ln_].size())));
  if (!rest.empty())
    return err("expected the end of the data block, found " + quote(rest) +
               " (more values than the header declares)");
  ++ln_;
  col_ = 0;
  return std::nullopt;
}

bool ExLineReader::nextToken(string_view& token) {
  // Bounded: every iteration consumes a token or advances a line.
  while (ln_ < lines_.size()) {
    const string_view l = lines_[ln_];
    while (col_ < l.size() && std::isspace(static_cast<unsigned char>(l[col_]))) ++col_;
    if (col_ >= l.size()) {
      ++ln_;
      col_ = 0;
      continue;
    }
    size_t e = col_;
    while (e < l.size() && !std::isspace(static_cast<unsigned char>(l[e]))) ++e;
    token = l.substr(col_, e - col_);
    col_ = e;
    return true;
  }
  return false;
}

Error ExLineReader::truncated(size_t n, size_t found, const std::string& what) const {
  return Error{file_ + ":" + std::to_string(lines_.size()) + ": expected " + std::to_string(n) +
               " " + what + ", found " + std::to_string(found) +
               " before the end of the file (truncated?)"};
}

std::optional<Error> ExLineReader::readTokens(size_t n, std::vector<std::string>& out,
                                              const std::string& what) {
  out.clear();
  string_view token;
  while (out.size() < n) {
    if (!nextToken(token)) return truncated(n, out.size(), what);
    out.emplace_back(token);
  }
  return std::nullopt;
}

std::optional<Error> ExLineReader::readNumbers(size_t n, std::vector<double>& out,
                                               const std::string& what) {
  out.clear();
  out.reserve(std::min<size_t>(n, 1 << 16));  // n comes from the file
  string_view token;
  while (out.size() < n) {
    if (!nextToken(token)) return truncated(n, out.size(), what);
    const std::string tok(token);
    char* endp = nullptr;
    const double v = std::strtod(tok.c_str(), &endp);
    if (endp != tok.c_str() + tok.size() || tok.empty())
      return err("expected " + std::to_string(n) + " " + what + ", found " +
                 std::to_string(out.size()) + " and then " + quote(tok));
    if (!std::isfinite(v))
      return err("expected a finite number in " + what + ", found " + quote(tok));
    out.push_back(v);
  }
  return std::nullopt;
}

}  // namespace xiray::ex
