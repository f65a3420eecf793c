#pragma once
/// The report files of an xiray-bench run (tools/bench_run.h's BenchRun): report.md (the seed
/// paper's Figure 10 table, the Figure 8 panel, the one-off costs), results.csv, results.json
/// and the plots time_per_frame.png and error_vs_time.png; and the number formats they share
/// with the run's progress lines. Neighbours: tools/bench_plot.h (drawing a plot),
/// tools/bench_run.cpp (the run that fills BenchRun).

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "core/result.h"
#include "tools/bench_run.h"

namespace xiray::bench {

/// Three significant digits, whole numbers from 100 up ("0.0123", "4.56", "123", "31720"):
/// seconds and milliseconds.
std::string seconds3(double v);

/// `digits` significant digits (printf %g).
std::string general(double v, int digits = 4);

/// DIR/report.md.
std::string reportMarkdown(const BenchRun& run);

/// DIR/results.csv: one row per cell.
std::string resultsCsv(const BenchRun& run);

/// DIR/results.json: the settings, one-off costs, columns and cells.
nlohmann::json resultsJson(const BenchRun& run);

/// Writes DIR/time_per_frame.png and, when any cell has an error, DIR/error_vs_time.png.
Status writePlots(const BenchRun& run, const std::filesystem::path& dir);

}  // namespace xiray::bench
