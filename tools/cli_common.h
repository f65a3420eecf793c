#pragma once
/// What every xiray tool does with its command line: CLI11 parsing with one exit-code rule.

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/resource.h>

#include <CLI/CLI.hpp>

#include "core/camera.h"
#include "formats/atomic_file.h"

namespace xiray {

/// Exit codes shared by the tools.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  ///< the work failed (unreadable input, I/O, no device)
inline constexpr int kExitUsage = 2;    ///< the command line is wrong

/// The process's peak resident set size so far, in MiB (getrusage; ru_maxrss is in KiB on
/// Linux).
inline double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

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

/// --orbit AZ,EL,DIST and --up x,y,z into `orbit` (an empty text leaves its part as it is).
/// The message of the first that fails ("--up: expected ..., found '...'"), else nullopt.
inline std::optional<std::string> parseOrbitOptions(const std::string& orbitText,
                                                    const std::string& upText,
                                                    OrbitParameters& orbit) {
  std::vector<double> v;
  if (!upText.empty()) {
    if (!parseNumbers(upText, ',', 3, v) || Eigen::Vector3d(v[0], v[1], v[2]).norm() == 0.0)
      return "--up: expected a non-zero x,y,z, found '" + upText + "'";
    orbit.up = {v[0], v[1], v[2]};
  }
  if (!orbitText.empty()) {
    if (!parseNumbers(orbitText, ',', 3, v) || v[2] < 0.0)
      return "--orbit: expected AZ,EL,DIST (degrees, degrees, distance >= 0; 0 = fit), found '" +
             orbitText + "'";
    orbit.azimuthDegrees = v[0];
    orbit.elevationDegrees = v[1];
    orbit.distance = v[2];
  }
  return std::nullopt;
}

/// A number as people write it ("%g": 2, 0.5, 1e-06), for option bounds and messages.
inline std::string formatNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", v);
  return text;
}

/// CLI11 validators for numbers that must be finite: CLI11's own Range, PositiveNumber and
/// NonNegativeNumber let nan and inf through and print their DBL_MAX bound in full.
namespace cli {

/// A finite number in [lo, hi] ("expected a finite number in [0, 2], found 'nan'").
inline CLI::Validator finiteRange(double lo, double hi) {
  const std::string bounds = "[" + formatNumber(lo) + ", " + formatNumber(hi) + "]";
  return CLI::Validator(
      [lo, hi, bounds](std::string& input) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(input, v) || !std::isfinite(v) || v < lo || v > hi)
          return "expected a finite number in " + bounds + ", found '" + input + "'";
        return {};
      },
      "in " + bounds);
}

/// A finite number > 0, or >= 0 with `orZero`.
inline CLI::Validator finitePositive(bool orZero = false) {
  const std::string bound = orZero ? ">= 0" : "> 0";
  return CLI::Validator(
      [orZero, bound](std::string& input) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(input, v) || !std::isfinite(v) || v < 0.0 ||
            (!orZero && v == 0.0))
          return "expected a finite number " + bound + ", found '" + input + "'";
        return {};
      },
      bound);
}

inline const CLI::Validator Positive = finitePositive(false);
inline const CLI::Validator NonNegative = finitePositive(true);

}  // namespace cli

/// Checks the output files of a run before any work (checkOutputPath: the folder exists and
/// takes new files, the path is not a folder). Each output is {option, path}; empty paths are
/// skipped. Prints "TOOL: OPTION: reason" for the first that fails and returns kExitFailure,
/// or std::nullopt when all can be written.
inline std::optional<int> checkOutputs(
    const char* tool, std::initializer_list<std::pair<const char*, std::string>> outputs) {
  for (const auto& [option, path] : outputs) {
    if (path.empty()) continue;
    if (auto s = checkOutputPath(path); !s) {
      std::fprintf(stderr, "%s: %s: %s\n", tool, option, s.error().c_str());
      return kExitFailure;
    }
  }
  return std::nullopt;
}

}  // namespace xiray
