#pragma once
/// What an xiray-bench run measured: per cell (a column at a size) the frame times, the error
/// against the reference and the files written; per column the one-off costs; and the run's
/// settings and machine. tools/bench_run.cpp fills it (runBench), tools/bench_reports.cpp
/// writes it out; the plan it follows is tools/bench_plan.h.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/image.h"
#include "tools/bench_plan.h"

namespace xiray::bench {

/// One cell: a column at a size.
struct Cell {
  size_t column = 0;
  int size = 0;
  std::vector<double> wallSeconds;
  std::vector<double> gpuMilliseconds;  ///< sum of the pass times per frame (GPU modes)
  double wallMedian = 0.0, gpuMedian = 0.0;
  std::optional<ImageDifference> error;  ///< against the reference at this size
  /// With --converged: against the converged reference at this size (the reference's too).
  std::optional<ImageDifference> convergedError;
  size_t pixels = 0;                     ///< with error: the image's pixel count
  size_t pixelsAboveTenth = 0;           ///< with error: pixels whose largest channel
                                         ///< difference exceeds 0.1
  std::string image, heatmap;            ///< file names in DIR
  nlohmann::json counters = nlohmann::json::object();
};

/// One column's one-off costs.
struct ColumnSummary {
  double setupSeconds = 0.0;      ///< the session's prepare() time for the mode
  double gridBuildSeconds = 0.0;  ///< resample: building the grid (now, or in an earlier run)
  std::string gridFile;           ///< resample with --grid-dir: the grid file
  bool gridBuiltNow = true;       ///< false: read from gridFile, built by an earlier run
  double peakRssMiB = 0.0;        ///< process high-water mark after the column
};

/// The whole run: its settings, one-off costs and cells.
struct BenchRun {
  BenchRequest request;
  BenchPlan plan;
  std::string fieldLabel, tfName, device, cpu, cacheUsed, date;
  int threads = 0;
  bool cacheBuilt = false;
  double modelLoadSeconds = 0.0, contextSeconds = 0.0, precomputeSeconds = 0.0;
  double referenceStep = 0.0;
  /// With --converged, per size: the step the converged reference reached and the RMSE of its
  /// last halving (ReferenceRenderer::renderConverged).
  std::map<int, std::pair<double, double>> converged;
  std::vector<ColumnSummary> summaries;
  std::vector<Cell> cells;

  const Cell* find(size_t column, int size) const {
    for (const Cell& c : cells)
      if (c.column == column && c.size == size) return &c;
    return nullptr;
  }
  bool hasReference() const {
    return !plan.columns.empty() && plan.columns.front().mode == RenderMode::Reference;
  }
};

/// Runs the benchmark the request asks for and writes its files into --out; the exit code
/// (tools/cli_common.h), after a message on stderr when it is not 0.
int runBench(const BenchRequest& r);

}  // namespace xiray::bench
