// The report files of an xiray-bench run (tools/bench_reports.h): report.md with the seed
// paper's Figure 10 table and Figure 8 panel, results.csv, results.json and the two plots.
// Neighbours: tools/bench_run.cpp (the run whose BenchRun they write), tools/bench_plot.cpp
// (drawing a plot), tools/bench_plan.cpp (the plan the run followed).
#include "tools/bench_reports.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "formats/image_io.h"
#include "tools/bench_plot.h"

namespace xiray::bench {

namespace fs = std::filesystem;

namespace {

std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", digits, v);
  return text;
}

nlohmann::json jsonNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return v;
}

// The seed paper's Figure 10 (heart, radial strain; GTX 580 and Intel i7 3.40 GHz): seconds
// per frame. Resampling is given there as "< 0.01".
struct SeedRow {
  int size;
  double cpu, gpuDirect, proxy;
};
constexpr SeedRow kSeedFigure10[] = {
    {128, 473, 0.248, 0.061}, {256, 1197, 0.388, 0.070},
    {512, 3583, 0.752, 0.085}, {1024, 8356, 2.439, 0.142}};

/// The warm-up frames a cell rendered: --warmup, but none for the reference with --interleave.
int cellWarmup(const BenchRun& run, const Cell& c) {
  return run.request.interleave && run.plan.columns[c.column].mode == RenderMode::Reference
             ? 0
             : run.request.warmup;
}

/// "PROXY 256" style upper-case legend labels fit the plot font.
std::string plotLabel(const Column& c) {
  switch (c.mode) {
    case RenderMode::Reference: return "REFERENCE (CPU)";
    case RenderMode::Direct: return "DIRECT";
    case RenderMode::Proxy: return "PROXY";
    case RenderMode::Resample: return "RESAMPLE " + std::to_string(c.resampleN) + "^3";
  }
  return "";
}

/// The last column of mode `mode`, if any.
std::optional<size_t> columnOf(const BenchPlan& p, RenderMode mode) {
  std::optional<size_t> found;
  for (size_t ci = 0; ci < p.columns.size(); ++ci)
    if (p.columns[ci].mode == mode) found = ci;
  return found;
}

/// The title and the settings paragraph: model, field, camera, step, machine, timing rule, cache.
void reportSettings(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  const BenchRequest& r = run.request;
  md << "# xiray-bench: " << (r.title.empty() ? r.model : r.title) << "\n\n";
  md << "Model `" << r.model << "`, field `" << run.fieldLabel << "`, transfer function `"
     << run.tfName << "`, orbit camera " << r.orbit << " (up " << r.up << ", fov "
     << general(r.fovDegrees) << "°), step "
     << (r.step > 0 ? general(r.step)
         : run.referenceStep > 0 ? general(run.referenceStep) + " (bounding-box diagonal / 512)"
                                 : std::string("default"))
     << ", " << r.integration << " classification.\n";
  md << "Measured " << run.date << " on " << run.cpu << " (" << run.threads << " threads)"
     << (run.device.empty() ? std::string() : "; Vulkan device " + run.device) << ".\n";
  md << "Each cell: " << r.warmup << " warm-up frame" << (r.warmup == 1 ? "" : "s")
     << ", then the median of " << r.repeat << " frame" << (r.repeat == 1 ? "" : "s");
  if (r.interleave)
    md << ", interleaved: at each size the warm-up frames of every mode, then the timed frames "
          "round-robin over the modes (A B C A B C …), so that a change in the machine's load "
          "hits every mode alike"
       << (run.hasReference() ? "; the reference renders one frame per size, first" : "");
  md << "; before the first frame of a GPU mode, a 16×16 frame compiles its shaders (counted "
        "with the one-off costs).";
  if (std::any_of(p.columns.begin(), p.columns.end(),
                  [](const Column& c) { return c.mode == RenderMode::Proxy; })) {
    md << " Proxy cache: `" << run.cacheUsed << "`"
       << (run.cacheBuilt ? " (built by this run: " + std::to_string(r.facePoints) + "×" +
                                std::to_string(r.facePoints) + " face points, clusters " +
                                r.clusters + ")"
                          : std::string(" (given)"))
       << ", lookup " << r.proxyLookup << ".";
  }
  md << "\n\n";
}

/// Figure 10's table: wall time per frame, then the GPU pass sums.
void reportTimes(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  auto header = [&](const std::string& first) {
    md << "| " << first << " |";
    for (const Column& c : p.columns) md << " " << c.heading() << " |";
    md << "\n|---|";
    for (size_t i = 0; i < p.columns.size(); ++i) md << "---:|";
    md << "\n";
  };
  md << "## Time per frame (seconds, wall clock) — the layout of the seed's Figure 10\n\n";
  header("Resolution");
  for (int s : p.sizes) {
    md << "| " << s << "² px |";
    for (size_t ci = 0; ci < p.columns.size(); ++ci) {
      const Cell* c = run.find(ci, s);
      md << " " << (c ? seconds3(c->wallMedian) : "–") << " |";
    }
    md << "\n";
  }
  const bool anyGpu = std::any_of(p.columns.begin(), p.columns.end(), [](const Column& c) {
    return c.mode != RenderMode::Reference;
  });
  if (anyGpu) {
    md << "\nGPU time per frame (milliseconds, sum of the Vulkan timestamp passes; the "
          "reference runs on the CPU):\n\n";
    header("Resolution");
    for (int s : p.sizes) {
      md << "| " << s << "² px |";
      for (size_t ci = 0; ci < p.columns.size(); ++ci) {
        const Cell* c = run.find(ci, s);
        const bool gpu = p.columns[ci].mode != RenderMode::Reference && c &&
                         !c->gpuMilliseconds.empty();
        md << " " << (gpu ? seconds3(c->gpuMedian) : "–") << " |";
      }
      md << "\n";
    }
    // A pass sum far below the wall time means the timestamps miss most of the frame's work.
    std::string suspicious;
    for (size_t ci = 0; ci < p.columns.size(); ++ci)
      for (const Cell& c : run.cells)
        if (c.column == ci && !c.gpuMilliseconds.empty() &&
            c.gpuMedian < 0.01 * 1000.0 * c.wallMedian) {
          suspicious += (suspicious.empty() ? "" : ", ") + p.columns[ci].heading();
          break;
        }
    if (!suspicious.empty())
      md << "\nNote: for " << suspicious << " the GPU time is under 1 % of the wall time, so "
            "its timestamps do not cover the frame's work; read the wall-clock table for it.\n";
  }
}

/// The seed paper's Figure 10, labelled as theirs (--compare-seed).
void reportSeedFigure10(std::ostringstream& md, const BenchRun& run) {
  const BenchRequest& r = run.request;
  if (r.compareSeed) {
    md << "\n### The seed paper's Figure 10 — their numbers, not ours\n\n"
          "Seconds per frame on their machine: **NVIDIA GeForce GTX 580** (512 CUDA cores, "
          "1.5 GB) and an Intel i7 3.40 GHz, for their 16-element bicubic-linear left ventricle "
          "with the radial strain. Their \"CPU Direct\" is their CPU implementation of the "
          "direct method (our reference mode plays that part).\n\n"
          "| Resolution | CPU Direct | GPU Direct | Proxy-ray | Re-sampling |\n"
          "|---|---:|---:|---:|---:|\n";
    for (const SeedRow& row : kSeedFigure10)
      md << "| " << row.size << "² px | " << general(row.cpu) << " | " << general(row.gpuDirect)
         << " | " << general(row.proxy) << " | < 0.01 |\n";
  }
}

/// Proxy ÷ direct per size, and against the seed's machine (--compare-seed).
void reportRatios(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  const BenchRequest& r = run.request;
  const std::optional<size_t> direct = columnOf(p, RenderMode::Direct),
                              proxy = columnOf(p, RenderMode::Proxy),
                              reference = columnOf(p, RenderMode::Reference);
  if ((direct && proxy) || (reference && r.compareSeed)) {
    md << "\n### Ratios\n\n| Resolution |";
    if (direct && proxy) md << " proxy / direct (ours) |";
    if (direct && proxy && r.compareSeed) md << " proxy / direct (seed) |";
    if (reference && r.compareSeed) md << " seed CPU / our reference |";
    if (direct && r.compareSeed) md << " seed GPU direct / our direct |";
    md << "\n|---|";
    const int n = (direct && proxy ? 1 : 0) + (direct && proxy && r.compareSeed ? 1 : 0) +
                  (reference && r.compareSeed ? 1 : 0) + (direct && r.compareSeed ? 1 : 0);
    for (int i = 0; i < n; ++i) md << "---:|";
    md << "\n";
    for (int s : p.sizes) {
      const SeedRow* seed = nullptr;
      for (const SeedRow& row : kSeedFigure10)
        if (row.size == s) seed = &row;
      md << "| " << s << "² px |";
      if (direct && proxy) {
        const Cell *d = run.find(*direct, s), *q = run.find(*proxy, s);
        md << " " << (d && q ? general(q->wallMedian / d->wallMedian, 3) : "–") << " |";
      }
      if (direct && proxy && r.compareSeed)
        md << " " << (seed ? general(seed->proxy / seed->gpuDirect, 3) : "–") << " |";
      if (reference && r.compareSeed) {
        const Cell* c = run.find(*reference, s);
        md << " " << (seed && c ? general(seed->cpu / c->wallMedian, 4) : "–") << " |";
      }
      if (direct && r.compareSeed) {
        const Cell* c = run.find(*direct, s);
        md << " " << (seed && c ? general(seed->gpuDirect / c->wallMedian, 3) : "–") << " |";
      }
      md << "\n";
    }
  }
}

/// Figure 8: errors against the reference, proxy ÷ resample RMSE, the image panel.
void reportErrors(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  const BenchRequest& r = run.request;
  if (run.hasReference() && p.columns.size() > 1) {
    const std::optional<size_t> proxy = columnOf(p, RenderMode::Proxy);
    md << "\n## Error against the reference — the seed's Figure 8\n\n"
          "Over the colour channels (r, g, b in [0, 1]): RMSE, PSNR (peak 1), the largest "
          "per-channel |mode − reference| and the fraction of pixels whose largest channel "
          "difference exceeds "
       << general(r.threshold, 4) << ".\n\n"
       << "| Mode | Resolution | RMSE | PSNR (dB) | max abs error | pixels > "
       << general(r.threshold, 3) << " |\n|---|---|---:|---:|---:|---:|\n";
    for (size_t ci = 1; ci < p.columns.size(); ++ci)
      for (int s : p.sizes) {
        const Cell* c = run.find(ci, s);
        if (!c || !c->error) continue;
        const ImageDifference& e = *c->error;
        md << "| " << p.columns[ci].heading() << " | " << s << "² | " << general(e.rmse, 4)
           << " | " << (std::isinf(e.psnr) ? std::string("∞") : fixed(e.psnr, 2)) << " | "
           << general(e.maxAbsError, 4) << " | " << fixed(100.0 * e.fractionAboveThreshold, 2)
           << " % |\n";
      }
    if (!run.converged.empty()) {
      md << "\nAgainst the converged reference (the reference with its step halved until the "
            "image changed by an RMSE below 1e-4; the step it reached:";
      for (const auto& [size, c] : run.converged)
        md << " " << size << "²: " << general(c.first, 4) << " (last change "
           << general(c.second, 2) << ")";
      md << "), every mode, the same-step reference included:\n\n"
         << "| Mode | Resolution | RMSE | max abs error | pixels > " << general(r.threshold, 3)
         << " |\n|---|---|---:|---:|---:|\n";
      for (size_t ci = 0; ci < p.columns.size(); ++ci)
        for (int s : p.sizes) {
          const Cell* c = run.find(ci, s);
          if (!c || !c->convergedError) continue;
          const ImageDifference& e = *c->convergedError;
          md << "| " << p.columns[ci].heading() << " | " << s << "² | " << general(e.rmse, 4)
             << " | " << general(e.maxAbsError, 4) << " | "
             << fixed(100.0 * e.fractionAboveThreshold, 2) << " % |\n";
        }
    }
    // Proxy against resampling: the RMSE ratio per grid size.
    std::vector<size_t> resampleColumns;
    for (size_t ci = 0; ci < p.columns.size(); ++ci)
      if (p.columns[ci].mode == RenderMode::Resample) resampleColumns.push_back(ci);
    if (proxy && !resampleColumns.empty()) {
      md << "\nRMSE of the proxy-ray mode divided by the RMSE of resampling (below 1: the proxy "
            "mode is closer to the reference):\n\n| Resolution |";
      for (size_t ci : resampleColumns) md << " proxy / " << p.columns[ci].heading() << " |";
      md << "\n|---|";
      for (size_t i = 0; i < resampleColumns.size(); ++i) md << "---:|";
      md << "\n";
      for (int s : p.sizes) {
        const Cell* q = run.find(*proxy, s);
        md << "| " << s << "² px |";
        for (size_t ci : resampleColumns) {
          const Cell* c = run.find(ci, s);
          const bool ok = q && c && q->error && c->error && c->error->rmse > 0;
          md << " " << (ok ? general(q->error->rmse / c->error->rmse, 3) : "–") << " |";
        }
        md << "\n";
      }
    }
    md << "\n### Figure 8 panel (" << p.panelSize << "² px)\n\n"
       << "Left: the reference (CPU, double precision); middle: the mode; right: |mode − "
          "reference| as a heatmap (black 0 → blue → magenta → red → yellow → white at "
       << general(r.heatmapScale, 3) << " and above).\n\n"
       << "| Mode | Reference (CPU) | Mode | Difference |\n|---|---|---|---|\n";
    const Cell* ref = run.find(0, p.panelSize);
    for (size_t ci = 1; ci < p.columns.size(); ++ci) {
      const Cell* c = run.find(ci, p.panelSize);
      if (!c || !ref) continue;
      md << "| " << p.columns[ci].heading() << " | ![reference](" << ref->image << ") | !["
         << p.columns[ci].name() << "](" << c->image << ") | ![difference](" << c->heatmap
         << ") |\n";
    }
  }
}

/// Model load, context, precompute and each column's setup.
void reportOneOffCosts(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  const BenchRequest& r = run.request;
  md << "\n## One-off costs (seconds)\n\n| Cost | Seconds |\n|---|---:|\n";
  md << "| Model load (`" << r.model << "`) | " << general(run.modelLoadSeconds, 3) << " |\n";
  if (run.contextSeconds > 0)
    md << "| Vulkan context | " << general(run.contextSeconds, 3) << " |\n";
  if (run.cacheBuilt)
    md << "| Proxy precompute and cache write | " << general(run.precomputeSeconds, 4) << " |\n";
  for (size_t ci = 0; ci < p.columns.size(); ++ci) {
    const Column& c = p.columns[ci];
    const ColumnSummary& s = run.summaries[ci];
    switch (c.mode) {
      case RenderMode::Reference:
        md << "| Reference renderer setup | " << general(s.setupSeconds, 3) << " |\n";
        break;
      case RenderMode::Direct:
        md << "| Direct: upload, pipelines and the warm-up frame | " << general(s.setupSeconds, 3)
           << " |\n";
        break;
      case RenderMode::Proxy:
        md << "| Proxy: cache read, upload, pipelines and the warm-up frame | "
           << general(s.setupSeconds, 3) << " |\n";
        break;
      case RenderMode::Resample:
        if (s.gridFile.empty()) {
          md << "| Resampling " << c.resampleN << "³: grid build | "
             << general(s.gridBuildSeconds, 4) << " |\n";
          md << "| Resampling " << c.resampleN << "³: upload, pipelines and the warm-up frame | "
             << general(std::max(0.0, s.setupSeconds - s.gridBuildSeconds), 3) << " |\n";
        } else {
          md << "| Resampling " << c.resampleN << "³: grid build"
             << (s.gridBuiltNow ? "" : " (by an earlier run, into the --grid-dir file)") << " | "
             << (s.gridBuildSeconds > 0 ? general(s.gridBuildSeconds, 4) : std::string("–"))
             << " |\n";
          md << "| Resampling " << c.resampleN
             << "³: grid file read, upload, pipelines and the warm-up frame | "
             << general(s.setupSeconds, 3) << " |\n";
        }
        break;
    }
  }
}

/// Peak memory per column, the plots and the file list.
void reportMemoryAndPlots(std::ostringstream& md, const BenchRun& run) {
  const BenchPlan& p = run.plan;
  md << "\n## Peak memory\n\nProcess maximum resident set size (getrusage) after each column; "
        "on lavapipe the device memory is host memory and is included.\n\n"
        "| After | Max RSS (MiB) |\n|---|---:|\n";
  for (size_t ci = 0; ci < p.columns.size(); ++ci)
    md << "| " << p.columns[ci].heading() << " | " << fixed(run.summaries[ci].peakRssMiB, 0)
       << " |\n";
  md << "\n## Plots\n\n![time per frame](time_per_frame.png)\n";
  if (run.hasReference() && p.columns.size() > 1)
    md << "\n![error against time](error_vs_time.png)\n";
  md << "\nFiles: `results.csv`, `results.json`, images `<mode>_<size>.png`, heatmaps "
        "`diff_<mode>_<size>.png`.\n";
}

}  // namespace

/// Three significant digits, whole numbers from 100 up ("0.0123", "4.56", "123", "31720"):
/// seconds and milliseconds.
std::string seconds3(double v) {
  char text[64];
  if (v >= 100.0)
    std::snprintf(text, sizeof(text), "%.0f", v);
  else
    std::snprintf(text, sizeof(text), "%.3g", v);
  return text;
}

std::string general(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*g", digits, v);
  return text;
}

std::string reportMarkdown(const BenchRun& run) {
  std::ostringstream md;
  reportSettings(md, run);
  reportTimes(md, run);
  reportSeedFigure10(md, run);
  reportRatios(md, run);
  reportErrors(md, run);
  reportOneOffCosts(md, run);
  reportMemoryAndPlots(md, run);
  return md.str();
}

std::string resultsCsv(const BenchRun& run) {
  std::ostringstream csv;
  csv << "model,column,mode,resample_n,width,height,warmup,repeat,wall_median_s,wall_min_s,"
         "wall_max_s,gpu_median_ms,setup_s,grid_build_s,rmse,psnr_db,max_abs_error,"
         "fraction_above,threshold,peak_rss_mib,image,heatmap\n";
  auto g = [](double v) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.9g", v);
    return std::string(text);
  };
  for (const Cell& c : run.cells) {
    const Column& col = run.plan.columns[c.column];
    const ColumnSummary& s = run.summaries[c.column];
    std::string model = run.request.model;
    if (model.find_first_of(",\"") != std::string::npos) {
      std::string quoted = "\"";
      for (char ch : model) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      model = quoted + "\"";
    }
    csv << model << "," << col.slug() << "," << toString(col.mode) << ","
        << (col.resampleN ? std::to_string(col.resampleN) : "") << "," << c.size << "," << c.size
        << "," << cellWarmup(run, c) << "," << c.wallSeconds.size() << "," << g(c.wallMedian)
        << "," << g(*std::min_element(c.wallSeconds.begin(), c.wallSeconds.end())) << ","
        << g(*std::max_element(c.wallSeconds.begin(), c.wallSeconds.end())) << ","
        << (c.gpuMilliseconds.empty() ? "" : g(c.gpuMedian)) << "," << g(s.setupSeconds) << ","
        << (col.mode == RenderMode::Resample && s.gridBuildSeconds > 0 ? g(s.gridBuildSeconds)
                                                                       : "")
        << ",";
    if (c.error)
      csv << g(c.error->rmse) << "," << (std::isinf(c.error->psnr) ? "inf" : g(c.error->psnr))
          << "," << g(c.error->maxAbsError) << "," << g(c.error->fractionAboveThreshold) << ","
          << g(c.error->threshold) << ",";
    else
      csv << ",,,,,";
    csv << g(s.peakRssMiB) << "," << c.image << "," << c.heatmap << "\n";
  }
  return csv.str();
}

nlohmann::json resultsJson(const BenchRun& run) {
  const BenchRequest& r = run.request;
  nlohmann::json j;
  j["tool"] = "xiray-bench";
  j["version"] = XIRAY_VERSION;
  j["date"] = run.date;
  j["model"] = r.model;
  j["field"] = run.fieldLabel;
  j["transferFunction"] = run.tfName;
  j["orbit"] = r.orbit;
  j["cpu"] = run.cpu;
  j["threads"] = run.threads;
  if (!run.device.empty()) j["device"] = run.device;
  j["warmup"] = r.warmup;
  j["repeat"] = r.repeat;
  j["interleave"] = r.interleave;
  j["threshold"] = r.threshold;
  j["heatmapScale"] = r.heatmapScale;
  j["sizes"] = run.plan.sizes;
  if (run.referenceStep > 0) j["referenceStep"] = run.referenceStep;
  nlohmann::json oneOff;
  oneOff["modelLoadSeconds"] = run.modelLoadSeconds;
  if (run.contextSeconds > 0) oneOff["contextSeconds"] = run.contextSeconds;
  if (run.cacheBuilt) oneOff["precomputeSeconds"] = run.precomputeSeconds;
  nlohmann::json columns = nlohmann::json::array();
  double peak = 0.0;
  for (size_t ci = 0; ci < run.plan.columns.size(); ++ci) {
    const Column& c = run.plan.columns[ci];
    const ColumnSummary& s = run.summaries[ci];
    nlohmann::json cj;
    cj["column"] = c.slug();
    cj["mode"] = toString(c.mode);
    if (c.resampleN) {
      cj["resampleN"] = c.resampleN;
      if (s.gridBuildSeconds > 0) cj["gridBuildSeconds"] = s.gridBuildSeconds;
      if (!s.gridFile.empty()) {
        cj["gridFile"] = s.gridFile;
        cj["gridBuiltNow"] = s.gridBuiltNow;
      }
    }
    cj["setupSeconds"] = s.setupSeconds;
    cj["peakRssMiB"] = s.peakRssMiB;
    peak = std::max(peak, s.peakRssMiB);
    columns.push_back(cj);
  }
  j["oneOff"] = oneOff;
  j["columns"] = columns;
  j["peakRssMiB"] = peak;
  if (!run.cacheUsed.empty()) {
    j["proxyCache"] = run.cacheUsed;
    j["proxyCacheBuilt"] = run.cacheBuilt;
  }
  nlohmann::json cells = nlohmann::json::array();
  for (const Cell& c : run.cells) {
    const Column& col = run.plan.columns[c.column];
    nlohmann::json cj;
    cj["column"] = col.slug();
    cj["mode"] = toString(col.mode);
    if (col.resampleN) cj["resampleN"] = col.resampleN;
    cj["width"] = c.size;
    cj["height"] = c.size;
    cj["warmup"] = cellWarmup(run, c);
    cj["wallSeconds"] = c.wallSeconds;
    cj["wallMedianSeconds"] = c.wallMedian;
    if (!c.gpuMilliseconds.empty()) {
      cj["gpuMilliseconds"] = c.gpuMilliseconds;
      cj["gpuMedianMilliseconds"] = c.gpuMedian;
    }
    if (c.error) {
      nlohmann::json e;
      e["rmse"] = c.error->rmse;
      e["psnr"] = jsonNumber(c.error->psnr);
      e["maxAbsError"] = c.error->maxAbsError;
      e["fractionAboveThreshold"] = c.error->fractionAboveThreshold;
      // Pixel counts (may be 0): whose largest channel difference exceeds --threshold, and 0.1.
      e["pixels"] = c.pixels;
      e["pixelsAboveThreshold"] = static_cast<size_t>(
          std::llround(c.error->fractionAboveThreshold * static_cast<double>(c.pixels)));
      e["pixelsAbove0.1"] = c.pixelsAboveTenth;
      cj["error"] = e;
      cj["heatmap"] = c.heatmap;
    }
    if (c.convergedError) {
      nlohmann::json e;
      e["rmse"] = c.convergedError->rmse;
      e["maxAbsError"] = c.convergedError->maxAbsError;
      e["fractionAboveThreshold"] = c.convergedError->fractionAboveThreshold;
      cj["convergedError"] = e;
    }
    cj["image"] = c.image;
    cj["counters"] = c.counters;
    cells.push_back(cj);
  }
  j["cells"] = cells;
  return j;
}

Status writePlots(const BenchRun& run, const fs::path& dir) {
  const BenchPlan& p = run.plan;
  std::vector<PlotSeries> timeSeries, errorSeries;
  for (size_t ci = 0; ci < p.columns.size(); ++ci) {
    const int style = static_cast<int>(ci);
    PlotSeries t{plotLabel(p.columns[ci]), {}, {}, style};
    PlotSeries e{plotLabel(p.columns[ci]), {}, {}, style};
    for (int s : p.sizes) {
      const Cell* c = run.find(ci, s);
      if (!c) continue;
      t.x.push_back(s);
      t.y.push_back(c->wallMedian);
      if (c->error) {
        e.x.push_back(c->wallMedian);
        e.y.push_back(c->error->rmse);
      }
    }
    timeSeries.push_back(t);
    if (!e.x.empty()) errorSeries.push_back(e);
  }
  PlotOptions time;
  time.title = "TIME PER FRAME: " + run.request.model;
  time.x = {"IMAGE SIZE (PIXELS PER SIDE)", AxisScale::Log,
            std::vector<double>(p.sizes.begin(), p.sizes.end())};
  time.y = {"SECONDS PER FRAME (MEDIAN)", AxisScale::Log, {}};
  auto timePlot = renderPlot(timeSeries, time);
  if (!timePlot) return Error{timePlot.error()};
  if (auto s = writePng(dir / "time_per_frame.png", *timePlot); !s) return s;
  if (!errorSeries.empty()) {
    PlotOptions error;
    error.title = "ERROR AGAINST TIME: " + run.request.model;
    error.x = {"SECONDS PER FRAME (MEDIAN)", AxisScale::Log, {}};
    error.y = {"RMSE AGAINST THE REFERENCE", AxisScale::Log, {}};
    auto errorPlot = renderPlot(errorSeries, error);
    if (!errorPlot) return Error{errorPlot.error()};
    if (auto s = writePng(dir / "error_vs_time.png", *errorPlot); !s) return s;
  }
  return Ok{};
}

}  // namespace xiray::bench
