#pragma once
/// What every xiray tool does with its command line: CLI11 parsing with one exit-code rule.

#include <cmath>
#include <cstddef>
#include <exception>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace xiray {

/// Exit codes shared by the tools.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  ///< the work failed (unreadable input, I/O, no device)
inline constexpr int kExitUsage = 2;    ///< the command line is wrong

/// Parses the command line. Returns std::nullopt to go on, or the exit code to return now:
/// 0 after --help, kExitUsage after a parse or validation error (CLI11 prints the message).
/// `validate` runs after parsing and may throw CLI::ValidationError for cross-option rules.
template <typename Validate>
std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv, Validate&& validate) {
  try {
    app.parse(argc, argv);
    validate();
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  return std::nullopt;
}

inline std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv) {
  return parseCommandLine(app, argc, argv, [] {});
}

/// Parses exactly `count` finite numbers separated by `separator` ("30,20,0", "512x512" with
/// 'x'); false on anything else (empty items, trailing text, too few or too many).
inline bool parseNumbers(const std::string& text, char separator, size_t count,
                         std::vector<double>& out) {
  out.clear();
  if (text.empty() || text.back() == separator) return false;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, separator)) {
    try {
      size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) return false;
      out.push_back(v);
    } catch (const std::exception&) {
      return false;
    }
  }
  return out.size() == count;
}

}  // namespace xiray
