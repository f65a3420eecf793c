#pragma once
/// What every xiray tool does with its command line: CLI11 parsing with one exit-code rule.

#include <optional>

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

}  // namespace xiray
