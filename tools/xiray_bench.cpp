// xiray-bench: what each rendering mode costs on this machine and how far it is from the
// reference — the seed paper's Figure 10 (time per frame by mode and resolution) and Figure 8
// (images and difference images by mode). One RenderSession per model renders the reference,
// direct and proxy frames; one more per resample grid size shares its Vulkan context.
//
// Writes DIR/report.md, DIR/results.csv, DIR/results.json, DIR/<column>_<size>.png,
// DIR/diff_<column>_<size>.png (|mode − reference| heatmaps), DIR/time_per_frame.png and
// DIR/error_vs_time.png, each atomically.
//
// Exit codes: 0 success, 1 runtime failure (model, cache, device, render, writing), 2 usage
// error.
#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/image.h"
#include "core/model_hash.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/timestamp.h"
#include "core/transfer_function.h"
#include "formats/atomic_file.h"
#include "formats/image_io.h"
#include "formats/json_io.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "formats/resample_grid_build.h"
#include "formats/resample_grid_io.h"
#include "precompute/proxy_precompute.h"
#include "runtime/render_session.h"
#include "runtime/vulkan_context.h"
#include "tools/bench_plot.h"
#include "tools/bench_schedule.h"
#include "tools/cli_common.h"

namespace {

using namespace xiray;
namespace fs = std::filesystem;

/// The command line.
struct BenchRequest {
  std::string model;
  std::string field;
  std::string tf = "cool-warm";
  std::string orbit = "30,20,0";
  std::string up = "0,0,1";
  double fovDegrees = 30.0;
  double step = 0.0;
  std::string cache;
  std::string gridDir;
  std::string sizes = "128,256,512,1024";
  std::string modes = "reference,direct,proxy,resample";
  std::string resampleN = "256,500";
  int repeat = 3;
  int warmup = 1;
  double threshold = 1.0 / 255.0;
  double heatmapScale = 0.25;
  int panelSize = 0;
  int facePoints = 5;
  std::string clusters = "auto";
  std::string proxyLookup = "blend";
  int threads = 0;
  std::string device;
  std::string title;
  bool compareSeed = false;
  bool interleave = false;
  bool quiet = false;
  std::string out;
};

/// One column of the tables: a mode, and for resample the grid size.
struct Column {
  RenderMode mode = RenderMode::Reference;
  int resampleN = 0;

  /// "reference", "direct", "proxy", "resample256".
  std::string slug() const {
    return mode == RenderMode::Resample ? "resample" + std::to_string(resampleN) : toString(mode);
  }
  /// "reference", "resample 256".
  std::string name() const {
    return mode == RenderMode::Resample ? "resample " + std::to_string(resampleN) : toString(mode);
  }
  /// The seed's column names: "Reference (CPU)", "Resampling 256³".
  std::string heading() const {
    switch (mode) {
      case RenderMode::Reference: return "Reference (CPU)";
      case RenderMode::Direct: return "Direct (GPU)";
      case RenderMode::Proxy: return "Proxy-ray";
      case RenderMode::Resample: return "Resampling " + std::to_string(resampleN) + "³";
    }
    return "";
  }
};

/// One cell: a column at a size.
struct Cell {
  size_t column = 0;
  int size = 0;
  std::vector<double> wallSeconds;
  std::vector<double> gpuMilliseconds;  ///< sum of the pass times per frame (GPU modes)
  double wallMedian = 0.0, gpuMedian = 0.0;
  std::optional<ImageDifference> error;  ///< against the reference at this size
  size_t pixels = 0;                     ///< with error: the image's pixel count
  size_t pixelsAboveTenth = 0;           ///< with error: pixels whose largest channel
                                         ///< difference exceeds 0.1
  std::string image, heatmap;            ///< file names in DIR
  nlohmann::json counters = nlohmann::json::object();
};

struct ColumnSummary {
  double setupSeconds = 0.0;      ///< the session's prepare() time for the mode
  double gridBuildSeconds = 0.0;  ///< resample: building the grid (now, or in an earlier run)
  std::string gridFile;           ///< resample with --grid-dir: the grid file
  bool gridBuiltNow = true;       ///< false: read from gridFile, built by an earlier run
  double peakRssMiB = 0.0;        ///< process high-water mark after the column
};

struct Failure {
  int code;
  std::string message;
};

double median(std::vector<double> v) {
  XIRAY_CHECK(!v.empty());
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string cpuName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string name = line.substr(colon + 1);
        name.erase(0, name.find_first_not_of(' '));
        return name;
      }
    }
  return "unknown CPU";
}

/// Splits "a,b,c" into items; empty items are an error.
bool splitList(const std::string& text, std::vector<std::string>& out) {
  out.clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (item.empty()) return false;
    else out.push_back(item);
  return !out.empty() && text.back() != ',';
}

bool parseInt(const std::string& text, int& value) {
  try {
    size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used != text.size() || v < -1000000000LL || v > 1000000000LL) return false;
    value = static_cast<int>(v);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}


std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", digits, v);
  return text;
}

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

std::string general(double v, int digits = 4) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*g", digits, v);
  return text;
}

nlohmann::json jsonNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return v;
}

/// The parsed and checked lists of the command line.
struct BenchPlan {
  std::vector<int> sizes;
  std::vector<Column> columns;  ///< reference first (it is what the others are compared with)
  ProxyLookupMode lookup = ProxyLookupMode::Blend;
  ProxyPrecomputeOptions precompute;
  int panelSize = 0;
};

std::optional<Failure> plan(const BenchRequest& r, BenchPlan& p) {
  std::vector<std::string> items;
  if (!splitList(r.sizes, items))
    return Failure{kExitUsage, "--sizes: expected a comma-separated list such as 128,256,512, "
                               "found '" + r.sizes + "'"};
  for (const std::string& item : items) {
    int s = 0;
    if (!parseInt(item, s) || s < 8 || s > 8192)
      return Failure{kExitUsage, "--sizes: expected image sizes 8..8192 (pixels per side), "
                                 "found '" + item + "'"};
    if (std::find(p.sizes.begin(), p.sizes.end(), s) == p.sizes.end()) p.sizes.push_back(s);
  }
  std::sort(p.sizes.begin(), p.sizes.end());
  std::vector<int> resampleN;
  if (!splitList(r.resampleN, items))
    return Failure{kExitUsage, "--resample-n: expected a comma-separated list such as 256,500, "
                               "found '" + r.resampleN + "'"};
  for (const std::string& item : items) {
    int n = 0;
    if (!parseInt(item, n) || n < 2 || n > 4096)
      return Failure{kExitUsage, "--resample-n: expected 2..4096 samples on the longest axis, "
                                 "found '" + item + "'"};
    if (std::find(resampleN.begin(), resampleN.end(), n) == resampleN.end()) resampleN.push_back(n);
  }
  if (!splitList(r.modes, items))
    return Failure{kExitUsage, "--modes: expected a comma-separated list of reference, direct, "
                               "proxy, resample; found '" + r.modes + "'"};
  std::vector<RenderMode> modes;
  for (const std::string& item : items) {
    auto mode = parseRenderMode(item);
    if (!mode) return Failure{kExitUsage, "--modes: " + mode.error()};
    if (std::find(modes.begin(), modes.end(), *mode) != modes.end())
      return Failure{kExitUsage, "--modes: '" + item + "' is listed twice"};
    modes.push_back(*mode);
  }
  for (RenderMode m : allRenderModes()) {
    if (std::find(modes.begin(), modes.end(), m) == modes.end()) continue;
    if (m == RenderMode::Resample)
      for (int n : resampleN) p.columns.push_back({m, n});
    else
      p.columns.push_back({m, 0});
  }
  if (r.repeat < 1 || r.repeat > 1000)
    return Failure{kExitUsage, "--repeat: expected 1..1000 frames per cell"};
  if (r.warmup < 0 || r.warmup > 100)
    return Failure{kExitUsage, "--warmup: expected 0..100 frames per cell"};
  if (!(r.threshold >= 0.0 && r.threshold < 1.0))
    return Failure{kExitUsage, "--threshold: expected a per-pixel error in [0, 1)"};
  if (!(r.heatmapScale > 0.0 && r.heatmapScale <= 1.0))
    return Failure{kExitUsage, "--heatmap-scale: expected an error in (0, 1]"};
  if (r.threads < 0) return Failure{kExitUsage, "--threads: expected >= 0 (0 = all cores)"};
  if (r.step < 0.0) return Failure{kExitUsage, "--step: expected a world step >= 0 (0 = default)"};
  if (!(r.fovDegrees > 0.0 && r.fovDegrees < 180.0))
    return Failure{kExitUsage, "--fov: expected degrees in (0, 180)"};
  if (r.panelSize != 0) {
    if (std::find(p.sizes.begin(), p.sizes.end(), r.panelSize) == p.sizes.end())
      return Failure{kExitUsage, "--panel-size " + std::to_string(r.panelSize) +
                                     " is not one of --sizes " + r.sizes};
    p.panelSize = r.panelSize;
  } else {
    p.panelSize = p.sizes.front();
    for (int s : p.sizes)
      if (s <= 512) p.panelSize = s;
  }
  p.lookup = r.proxyLookup == "nearest" ? ProxyLookupMode::Nearest : ProxyLookupMode::Blend;
  p.precompute.trace.facePoints = r.facePoints;
  p.precompute.threads = r.threads;
  p.precompute.progress = !r.quiet;
  p.precompute.generator = "xiray-bench " XIRAY_VERSION;
  if (r.clusters == "auto") {
    p.precompute.cluster.mode = ClusterMode::Auto;
  } else if (r.clusters == "none") {
    p.precompute.cluster.mode = ClusterMode::None;
  } else {
    int k = 0;
    if (!parseInt(r.clusters, k) || k < 1)
      return Failure{kExitUsage, "--clusters: expected a positive number, 'auto' or 'none', "
                                 "found '" + r.clusters + "'"};
    p.precompute.cluster.mode = ClusterMode::Fixed;
    p.precompute.cluster.clusters = static_cast<size_t>(k);
  }
  return std::nullopt;
}

/// The whole run: its settings, one-off costs and cells.
struct BenchRun {
  BenchRequest request;
  BenchPlan plan;
  std::string fieldLabel, tfName, device, cpu, cacheUsed, date;
  int threads = 0;
  bool cacheBuilt = false;
  double modelLoadSeconds = 0.0, contextSeconds = 0.0, precomputeSeconds = 0.0;
  double referenceStep = 0.0;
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

// The seed paper's Figure 10 (heart, radial strain; GTX 580 and Intel i7 3.40 GHz): seconds
// per frame. Resampling is given there as "< 0.01".
struct SeedRow {
  int size;
  double cpu, gpuDirect, proxy;
};
constexpr SeedRow kSeedFigure10[] = {
    {128, 473, 0.248, 0.061}, {256, 1197, 0.388, 0.070},
    {512, 3583, 0.752, 0.085}, {1024, 8356, 2.439, 0.142}};

std::string reportMarkdown(const BenchRun& run) {
  const BenchPlan& p = run.plan;
  const BenchRequest& r = run.request;
  std::ostringstream md;
  md << "# xiray-bench: " << (r.title.empty() ? r.model : r.title) << "\n\n";
  md << "Model `" << r.model << "`, field `" << run.fieldLabel << "`, transfer function `"
     << run.tfName << "`, orbit camera " << r.orbit << " (up " << r.up << ", fov "
     << general(r.fovDegrees) << "°), step "
     << (r.step > 0 ? general(r.step)
         : run.referenceStep > 0 ? general(run.referenceStep) + " (bounding-box diagonal / 512)"
                                 : std::string("default"))
     << ".\n";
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
  // Ratios.
  std::optional<size_t> direct, proxy, reference;
  for (size_t ci = 0; ci < p.columns.size(); ++ci) {
    if (p.columns[ci].mode == RenderMode::Direct) direct = ci;
    if (p.columns[ci].mode == RenderMode::Proxy) proxy = ci;
    if (p.columns[ci].mode == RenderMode::Reference) reference = ci;
  }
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

  if (run.hasReference() && p.columns.size() > 1) {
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
  return md.str();
}

/// The warm-up frames a cell rendered: --warmup, but none for the reference with --interleave.
int cellWarmup(const BenchRun& run, const Cell& c) {
  return run.request.interleave && run.plan.columns[c.column].mode == RenderMode::Reference
             ? 0
             : run.request.warmup;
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
    cj["image"] = c.image;
    cj["counters"] = c.counters;
    cells.push_back(cj);
  }
  j["cells"] = cells;
  return j;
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

/// An image as written: opaque (the colour is composited over the background already).
Image opaque(Image image) {
  for (Rgba& p : image.pixels()) p.a = 1.0f;
  return image;
}

/// --grid-dir: the grid file of (model, field, N) in the folder, built and written now when
/// missing (the build time goes to a JSON file beside it, so that a later run can report it).
Result<std::string> ensureGrid(const BenchRequest& r, const Model& model,
                               const ScalarFieldRef& field, int samples, ColumnSummary& summary) {
  std::string fieldName;
  for (char c : field.label)
    fieldName += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  std::string hash;  // "fnv1a64:3bbaa170c9050475" -> "3bbaa170c9050475"
  const std::string full = modelGeometryHashString(model);
  for (char c : full.substr(full.find(':') + 1))
    if (std::isalnum(static_cast<unsigned char>(c))) hash += c;
  const fs::path file = fs::path(r.gridDir) / ("grid_" + hash.substr(0, 16) + "_" + fieldName +
                                               "_" + std::to_string(samples) + ".h5");
  const fs::path sidecar = file.string() + ".json";
  summary.gridFile = file.string();
  std::error_code ec;
  if (fs::exists(file, ec)) {
    summary.gridBuiltNow = false;
    if (auto text = readFile(sidecar)) {
      try {
        const auto j = nlohmann::json::parse(*text);
        summary.gridBuildSeconds = j.at("buildSeconds").get<double>();
      } catch (const std::exception& e) {
        return Error{"'" + sidecar.string() + "': expected a JSON object with buildSeconds: " +
                     e.what()};
      }
    }
    if (!r.quiet)
      std::fprintf(stderr, "xiray-bench: reading the %d³ resample grid %s\n", samples,
                   file.c_str());
    return file.string();
  }
  fs::create_directories(r.gridDir, ec);
  if (ec) return Error{"cannot create the grid folder '" + r.gridDir + "': " + ec.message()};
  if (!r.quiet)
    std::fprintf(stderr, "xiray-bench: building the %d³ resample grid into %s\n", samples,
                 file.c_str());
  ResampleOptions options;
  options.samples = samples;
  options.threads = r.threads;
  options.progress = !r.quiet;
  options.generator = "xiray-bench " XIRAY_VERSION;
  ResampleReport report;
  auto grid = buildResampleGrid(model, field, options, &report);
  if (!grid) return Error{grid.error()};
  if (auto s = writeResampleGrid(file, *grid); !s) return Error{s.error()};
  summary.gridBuildSeconds = report.seconds;
  summary.gridBuiltNow = true;
  nlohmann::json j;
  j["buildSeconds"] = report.seconds;
  j["model"] = r.model;
  j["field"] = field.label;
  j["samples"] = samples;
  if (auto s = writeFileAtomically(sidecar, j.dump(2) + "\n"); !s) return Error{s.error()};
  return file.string();
}

int runBench(const BenchRequest& r) {
  BenchRun run;
  run.request = r;
  if (auto f = plan(r, run.plan)) {
    std::fprintf(stderr, "xiray-bench: %s\n", f->message.c_str());
    return f->code;
  }
  const BenchPlan& p = run.plan;
  std::vector<double> v;
  if (!parseNumbers(r.up, ',', 3, v) || Eigen::Vector3d(v[0], v[1], v[2]).norm() == 0.0) {
    std::fprintf(stderr, "xiray-bench: --up: expected a non-zero x,y,z, found '%s'\n",
                 r.up.c_str());
    return kExitUsage;
  }
  OrbitParameters orbit;
  orbit.up = {v[0], v[1], v[2]};
  if (!parseNumbers(r.orbit, ',', 3, v) || v[2] < 0.0) {
    std::fprintf(stderr, "xiray-bench: --orbit: expected AZ,EL,DIST (degrees, degrees, distance "
                         ">= 0; 0 = fit), found '%s'\n", r.orbit.c_str());
    return kExitUsage;
  }
  orbit.azimuthDegrees = v[0];
  orbit.elevationDegrees = v[1];
  orbit.distance = v[2];
  TransferFunction tf;
  if (auto preset = transferFunctionPreset(r.tf)) {
    tf = std::move(*preset);
  } else {
    auto file = readTransferFunction(r.tf, "");
    if (!file) {
      std::fprintf(stderr, "xiray-bench: --tf '%s' is neither a preset (%s) nor a readable file: "
                           "%s\n", r.tf.c_str(), preset.error().c_str(), file.error().c_str());
      return kExitFailure;
    }
    tf = std::move(*file);
  }
  run.tfName = tf.name.empty() ? r.tf : tf.name;

  const auto loadStart = std::chrono::steady_clock::now();
  auto loaded = loadModel(r.model);
  if (!loaded) {
    std::fprintf(stderr, "xiray-bench: %s\n", loaded.error().c_str());
    return kExitFailure;
  }
  const Model model = std::move(*loaded);
  run.modelLoadSeconds = secondsSince(loadStart);
  if (model.elements.empty()) {
    std::fprintf(stderr, "xiray-bench: model '%s' has no elements\n", r.model.c_str());
    return kExitFailure;
  }
  const std::string fieldSpec =
      !r.field.empty() ? r.field : (model.fields.empty() ? "xi3" : model.fields.front().name);
  auto field = resolveScalarField(model, fieldSpec);
  if (!field) {
    std::fprintf(stderr, "xiray-bench: --field: %s\n", field.error().c_str());
    return kExitUsage;
  }
  run.fieldLabel = field->label;
  run.cpu = cpuName();
  run.threads = resolveThreadCount(r.threads);
  run.date = isoTimestampUtc();

  std::error_code ec;
  fs::create_directories(r.out, ec);
  if (ec || !fs::is_directory(r.out)) {
    std::fprintf(stderr, "xiray-bench: cannot create the output folder '%s': %s\n", r.out.c_str(),
                 ec ? ec.message().c_str() : "not a folder");
    return kExitFailure;
  }
  const fs::path dir = r.out;
  // Every output is checked before the first frame: the report folder accepts files, and a
  // --cache that is to be written can be.
  std::vector<fs::path> outputs = {dir / "report.md"};
  if (!r.cache.empty() && !fs::exists(r.cache)) outputs.push_back(r.cache);
  for (const fs::path& output : outputs) {
    if (auto s = checkOutputPath(output); !s) {
      std::fprintf(stderr, "xiray-bench: %s\n", s.error().c_str());
      return kExitFailure;
    }
  }
  const bool wantProxy = std::any_of(p.columns.begin(), p.columns.end(), [](const Column& c) {
    return c.mode == RenderMode::Proxy;
  });
  const bool wantGpu = std::any_of(p.columns.begin(), p.columns.end(), [](const Column& c) {
    return c.mode != RenderMode::Reference;
  });

  // The proxy cache: the given one when it exists, else built now (and written to --cache, or
  // to DIR/proxy_cache.h5).
  if (wantProxy) {
    run.cacheUsed = r.cache.empty() ? (dir / "proxy_cache.h5").string() : r.cache;
    if (r.cache.empty() || !fs::exists(r.cache)) {
      if (!r.quiet)
        std::fprintf(stderr, "xiray-bench: precomputing the proxy cache %s\n",
                     run.cacheUsed.c_str());
      const auto start = std::chrono::steady_clock::now();
      auto table = precomputeProxyTable(model, p.precompute);
      if (!table) {
        std::fprintf(stderr, "xiray-bench: precompute: %s\n", table.error().c_str());
        return kExitFailure;
      }
      if (auto s = writeProxyCache(run.cacheUsed, *table); !s) {
        std::fprintf(stderr, "xiray-bench: %s\n", s.error().c_str());
        return kExitFailure;
      }
      run.precomputeSeconds = secondsSince(start);
      run.cacheBuilt = true;
    }
  }

  std::unique_ptr<VulkanContext> context;
  if (wantGpu) {
    const auto start = std::chrono::steady_clock::now();
    VulkanContextBuilder builder;
    builder.setApplicationName("xiray-bench").fromEnvironment();
    if (!r.device.empty()) builder.setDeviceName(r.device);
    auto built = builder.build();
    if (!built) {
      std::fprintf(stderr, "xiray-bench: %s\n", built.error().c_str());
      return kExitFailure;
    }
    context = std::move(*built);
    run.contextSeconds = secondsSince(start);
    run.device = context->describe();
  }
  RenderSessionOptions so;
  so.cachePath = run.cacheUsed;
  so.applicationName = "xiray-bench";
  so.threads = r.threads;
  so.progress = !r.quiet;
  so.context = context.get();
  RenderSession session(model, *field, so);

  FrameSettings frame;
  frame.camera = orbitCamera(model.bounds(), orbit, r.fovDegrees, false);
  frame.transferFunction = tf;
  frame.step = r.step;
  frame.lookup = p.lookup;

  // The frames in the order they render (tools/bench_schedule.h): back to back per cell, or
  // with --interleave round-robin over the modes at each size.
  const std::vector<BenchFrame> schedule =
      benchSchedule(p.columns.size(), p.sizes, r.warmup, r.repeat, r.interleave,
                    run.hasReference());
  const size_t nSizes = p.sizes.size();
  auto sizeIndex = [&](int size) {
    return static_cast<size_t>(std::find(p.sizes.begin(), p.sizes.end(), size) - p.sizes.begin());
  };
  // Per cell: the frames still to render; per column: the index of its last frame.
  std::vector<int> framesLeft(p.columns.size() * nSizes, 0);
  std::vector<size_t> lastFrameOfColumn(p.columns.size(), 0);
  for (size_t i = 0; i < schedule.size(); ++i) {
    ++framesLeft[schedule[i].column * nSizes + sizeIndex(schedule[i].size)];
    lastFrameOfColumn[schedule[i].column] = i;
  }

  // Progress with ETA: the cost of a frame is estimated per column from its latest timed frame
  // (seconds per pixel), or from the mean of all columns measured so far.
  const size_t totalFrames = schedule.size();
  size_t doneFrames = 0;
  const auto benchStart = std::chrono::steady_clock::now();
  std::vector<double> secondsPerPixel(p.columns.size(), 0.0);
  auto eta = [&](size_t done) {
    double known = 0.0;
    int count = 0;
    for (double s : secondsPerPixel)
      if (s > 0) {
        known += s;
        ++count;
      }
    const double fallback = count ? known / count : 0.0;
    double remaining = 0.0;
    for (size_t i = done; i < schedule.size(); ++i) {
      const BenchFrame& f = schedule[i];
      remaining += (secondsPerPixel[f.column] > 0 ? secondsPerPixel[f.column] : fallback) *
                   static_cast<double>(f.size) * f.size;
    }
    return remaining;
  };

  // Sessions: the model's session for reference, direct and proxy; one per resample grid size,
  // made before the column's first frame and released after its last.
  std::vector<std::unique_ptr<RenderSession>> resampleSessions(p.columns.size());
  std::vector<RenderSession*> sessions(p.columns.size(), nullptr);
  std::vector<Cell> pending(p.columns.size() * nSizes);
  std::vector<Image> lastImages(p.columns.size() * nSizes);
  std::map<int, Image> referenceImages;
  run.summaries.resize(p.columns.size());
  for (size_t i = 0; i < schedule.size(); ++i) {
    const BenchFrame& bf = schedule[i];
    const size_t ci = bf.column;
    const Column& col = p.columns[ci];
    ColumnSummary& summary = run.summaries[ci];
    if (!sessions[ci]) {
      RenderSession* s = &session;
      if (col.mode == RenderMode::Resample) {
        RenderSessionOptions ro = so;
        if (!r.gridDir.empty()) {
          auto file = ensureGrid(r, model, *field, col.resampleN, summary);
          if (!file) {
            std::fprintf(stderr, "xiray-bench: %s\n", file.error().c_str());
            return kExitFailure;
          }
          ro.gridPath = *file;
        } else {
          ro.resampleSamples = col.resampleN;
          if (!r.quiet)
            std::fprintf(stderr, "xiray-bench: building the %d³ resample grid\n", col.resampleN);
        }
        resampleSessions[ci] = std::make_unique<RenderSession>(model, *field, ro);
        s = resampleSessions[ci].get();
      }
      if (auto st = s->prepare(col.mode); !st) {
        std::fprintf(stderr, "xiray-bench: %s: %s\n", col.name().c_str(), st.error().c_str());
        return kExitFailure;
      }
      summary.setupSeconds = s->setupSeconds(col.mode);
      if (col.mode == RenderMode::Resample && r.gridDir.empty())
        summary.gridBuildSeconds = s->gridBuildSeconds();
      sessions[ci] = s;
    }
    RenderSession* s = sessions[ci];
    const size_t cellIndex = ci * nSizes + sizeIndex(bf.size);
    Cell& cell = pending[cellIndex];
    cell.column = ci;
    cell.size = bf.size;
    frame.width = frame.height = bf.size;
    auto outcome = s->render(col.mode, frame);
    if (!outcome) {
      std::fprintf(stderr, "xiray-bench: %s at %d²: %s\n", col.name().c_str(), bf.size,
                   outcome.error().c_str());
      return kExitFailure;
    }
    ++doneFrames;
    const bool cellDone = --framesLeft[cellIndex] == 0;
    if (bf.timed) {
      cell.wallSeconds.push_back(outcome->seconds);
      secondsPerPixel[ci] = outcome->seconds / (static_cast<double>(bf.size) * bf.size);
      if (!outcome->passes.empty()) {
        double ms = 0.0;
        for (const PassTiming& pass : outcome->passes) ms += pass.milliseconds;
        cell.gpuMilliseconds.push_back(ms);
      }
      if (cellDone) {
        lastImages[cellIndex] = std::move(outcome->image);
        for (const auto& [name, value] : outcome->counters) cell.counters[name] = value;
        for (const auto& [name, value] : outcome->counters)
          if (col.mode == RenderMode::Reference && name == "step" && value.is_number())
            run.referenceStep = value.template get<double>();
      }
    }
    if (cellDone) {
      Image& last = lastImages[cellIndex];
      const int size = bf.size;
      cell.wallMedian = median(cell.wallSeconds);
      if (!cell.gpuMilliseconds.empty()) cell.gpuMedian = median(cell.gpuMilliseconds);
      cell.image = col.slug() + "_" + std::to_string(size) + ".png";
      if (auto st = writePng(dir / cell.image, opaque(last)); !st) {
        std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
        return kExitFailure;
      }
      if (col.mode == RenderMode::Reference) {
        referenceImages[size] = std::move(last);
      } else if (auto ref = referenceImages.find(size); ref != referenceImages.end()) {
        cell.error = compareImages(last, ref->second, r.threshold);
        cell.pixels = last.pixelCount();
        cell.pixelsAboveTenth = static_cast<size_t>(std::llround(
            compareImages(last, ref->second, 0.1).fractionAboveThreshold *
            static_cast<double>(cell.pixels)));
        cell.heatmap = "diff_" + col.slug() + "_" + std::to_string(size) + ".png";
        if (auto st = writePng(dir / cell.heatmap,
                               differenceHeatmap(last, ref->second, r.heatmapScale));
            !st) {
          std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
          return kExitFailure;
        }
      }
      last = Image();
      if (!r.quiet) {
        std::string line = "[" + std::to_string(doneFrames) + "/" + std::to_string(totalFrames) +
                           " frames] " + col.name() + " " + std::to_string(size) + "²: " +
                           seconds3(cell.wallMedian) + " s";
        if (!cell.gpuMilliseconds.empty()) line += " (GPU " + seconds3(cell.gpuMedian) + " ms)";
        if (cell.error) line += ", RMSE " + general(cell.error->rmse, 3);
        line += "; elapsed " + formatDuration(secondsSince(benchStart)) + ", ETA " +
                formatDuration(eta(doneFrames));
        std::fprintf(stderr, "%s\n", line.c_str());
      }
      run.cells.push_back(std::move(cell));
    }
    if (i == lastFrameOfColumn[ci]) {
      // The session's warm-up frame (shader compilation) ran inside the first render: a
      // one-off cost, counted with the setup, not in any frame.
      summary.setupSeconds = s->setupSeconds(col.mode);
      summary.peakRssMiB = peakRssMiB();
      resampleSessions[ci].reset();
    }
  }
  // The tables and files list the cells column by column, size by size, whatever the order.
  std::stable_sort(run.cells.begin(), run.cells.end(), [&](const Cell& a, const Cell& b) {
    return a.column != b.column ? a.column < b.column : a.size < b.size;
  });
  if (auto st = writePlots(run, dir); !st) {
    std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
    return kExitFailure;
  }
  if (auto st = writeFileAtomically(dir / "results.csv", resultsCsv(run)); !st) {
    std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
    return kExitFailure;
  }
  if (auto st = writeFileAtomically(dir / "results.json", resultsJson(run).dump(2) + "\n"); !st) {
    std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
    return kExitFailure;
  }
  if (auto st = writeFileAtomically(dir / "report.md", reportMarkdown(run)); !st) {
    std::fprintf(stderr, "xiray-bench: %s\n", st.error().c_str());
    return kExitFailure;
  }
  if (!r.quiet)
    std::fprintf(stderr, "xiray-bench: done in %s; wrote %s\n",
                 formatDuration(secondsSince(benchStart)).c_str(), (dir / "report.md").c_str());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "xiray-bench: times every rendering mode on one model at several image sizes and measures "
      "its error against the CPU reference (the seed paper's Figures 8 and 10).\n"
      "  xiray-bench MODEL [--cache C] [--sizes 128,256,512,1024] "
      "[--modes reference,direct,proxy,resample] [--resample-n 256,500] [--repeat R] --out DIR\n"
      "Writes DIR/report.md, results.csv, results.json, the images, |mode - reference| heatmaps "
      "and the plots time_per_frame.png and error_vs_time.png.\n"
      "Exit codes: 0 ok, 1 runtime failure, 2 usage error."};
  BenchRequest r;
  std::string presets;
  for (const auto& p : transferFunctionPresetNames()) presets += (presets.empty() ? "" : ", ") + p;
  app.add_option("MODEL", r.model, modelSpecHelp())->required();
  app.add_option("--out,-o", r.out, "output folder (created when missing)")->required();
  app.add_option("--field", r.field, "scalar to render (as xiray-render; default: the first "
                                     "field, else xi3)");
  app.add_option("--tf", r.tf, "transfer function: a preset (" + presets + ") or a JSON file")
      ->capture_default_str();
  app.add_option("--orbit", r.orbit, "orbit camera AZ,EL,DIST (degrees, degrees, world units; "
                                     "DIST 0 = fit)")
      ->capture_default_str();
  app.add_option("--up", r.up, "orbit up axis x,y,z")->capture_default_str();
  app.add_option("--fov", r.fovDegrees, "vertical field of view (degrees)")->capture_default_str();
  app.add_option("--step", r.step, "world sampling step (0 = bounding-box diagonal / 512)")
      ->capture_default_str();
  app.add_option("--cache", r.cache, "proxy cache to read; when the file does not exist it is "
                                     "precomputed and written there (default: precompute into "
                                     "DIR/proxy_cache.h5)");
  app.add_option("--grid-dir", r.gridDir, "resample grids: read them from this folder, or build "
                                          "and write them there when missing (default: build "
                                          "in memory every run)");
  app.add_option("--face-points", r.facePoints, "precompute: k×k face points per element face")
      ->check(CLI::Range(2, 64))
      ->capture_default_str();
  app.add_option("--clusters", r.clusters, "precompute: K, 'auto' or 'none' (unclustered)")
      ->capture_default_str();
  app.add_option("--proxy-lookup", r.proxyLookup, "proxy lookup: blend or nearest")
      ->check(CLI::IsMember({"blend", "nearest"}))
      ->capture_default_str();
  app.add_option("--sizes", r.sizes, "image sizes (square, pixels per side)")
      ->capture_default_str();
  app.add_option("--modes", r.modes, "modes to time; the reference is always rendered first, "
                                     "and the errors need it")
      ->capture_default_str();
  app.add_option("--resample-n", r.resampleN, "resample grid sizes (samples on the longest "
                                              "axis), one column each")
      ->capture_default_str();
  app.add_option("--repeat", r.repeat, "timed frames per cell (the median is reported)")
      ->capture_default_str();
  app.add_option("--warmup", r.warmup, "untimed frames per cell before the timed ones (with "
                                       "--interleave, not for the reference)")
      ->capture_default_str();
  app.add_option("--threshold", r.threshold, "per-pixel error counted in 'pixels above'")
      ->capture_default_str();
  app.add_option("--heatmap-scale", r.heatmapScale, "error drawn white in the heatmaps")
      ->capture_default_str();
  app.add_option("--panel-size", r.panelSize, "size of the Figure 8 panel in report.md (one of "
                                              "--sizes; default: the largest up to 512)");
  app.add_option("--threads", r.threads, "CPU threads (reference, precompute, grid build; 0 = all "
                                         "cores)")
      ->capture_default_str();
  app.add_option("--device", r.device, "Vulkan device: a substring of its name");
  app.add_option("--title", r.title, "title of report.md (default: MODEL)");
  app.add_flag("--compare-seed", r.compareSeed, "add the seed paper's Figure 10 numbers (their "
                                                "GTX 580 heart timings) and the ratios to them");
  app.add_flag("--interleave", r.interleave,
               "at each size, render the warm-up frames of every mode, then the timed frames "
               "round-robin over the modes (direct, proxy, resample, direct, …) so that load "
               "changes hit every mode alike; the reference renders one frame per size");
  app.add_flag("--quiet,-q", r.quiet, "no progress on stderr");
  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  return runBench(r);
}
