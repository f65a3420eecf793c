// Running an xiray-bench benchmark (runBench, tools/bench_run.h) in named steps: the camera and
// transfer function from the command line, the model and field, the output folder, the proxy
// cache (read or built now), the Vulkan context, then the frames in schedule order
// (tools/bench_schedule.h) with one render session per resample grid size, each finished cell's
// image and difference heatmap, and last the report files (tools/bench_reports.h). Neighbours:
// tools/bench_plan.cpp (the checked plan it follows), tools/xiray_bench.cpp (the command line).
#include "tools/bench_run.h"


#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <utility>

#include "core/camera.h"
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
#include "runtime/vulkan_context.h"
#include "tools/bench_reports.h"
#include "tools/bench_schedule.h"
#include "tools/cli_common.h"

namespace xiray::bench {

namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  XIRAY_CHECK(!v.empty());
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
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
  // "fnv1a64:3bbaa170c9050475" -> "3bbaa170c9050475"
  auto hexOf = [](const std::string& text) { return text.substr(text.find(':') + 1); };
  // The field's values too: a grid of older values (a changed built-in model) is not reused.
  const fs::path file =
      fs::path(r.gridDir) / ("grid_" + hexOf(modelGeometryHashString(model)) + "_" + fieldName +
                             "_" + hexOf(fieldValuesHashString(model, field)).substr(0, 8) + "_" +
                             std::to_string(samples) + ".h5");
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

/// A refusal at run time (exit code 1).
Failure runtimeFailure(std::string message) { return Failure{kExitFailure, std::move(message)}; }

/// One benchmark run, step by step; each step returns the refusal that ends the run, if any.
class BenchRunner {
 public:
  explicit BenchRunner(const BenchRequest& r) : r_(r) { run_.request = r; }

  /// All the steps in order; after the last, the files are written.
  std::optional<Failure> runAll() {
    if (auto f = plan(r_, run_.plan)) return f;
    for (auto step : {&BenchRunner::parseCamera, &BenchRunner::loadTransferFunction,
                      &BenchRunner::loadModelAndField, &BenchRunner::prepareOutputs,
                      &BenchRunner::ensureProxyCache, &BenchRunner::createContext})
      if (auto f = (this->*step)()) return f;
    createSession();
    if (auto f = renderSchedule()) return f;
    if (auto f = writeReports()) return f;
    if (!r_.quiet)
      std::fprintf(stderr, "xiray-bench: done in %s; wrote %s\n",
                   formatDuration(secondsSince(benchStart_)).c_str(),
                   (dir_ / "report.md").c_str());
    return std::nullopt;
  }

 private:
  /// --up and --orbit: the orbit camera's parameters.
  std::optional<Failure> parseCamera() {
    if (auto message = parseOrbitOptions(r_.orbit, r_.up, orbit_))
      return Failure{kExitUsage, *message};
    return std::nullopt;
  }

  /// --tf: a preset, else a transfer function file.
  std::optional<Failure> loadTransferFunction() {
    if (auto preset = transferFunctionPreset(r_.tf)) {
      tf_ = std::move(*preset);
    } else {
      auto file = readTransferFunction(r_.tf, "");
      if (!file)
        return runtimeFailure("--tf '" + r_.tf + "' is neither a preset (" + preset.error() +
                              ") nor a readable file: " + file.error());
      tf_ = std::move(*file);
    }
    run_.tfName = tf_.name.empty() ? r_.tf : tf_.name;
    return std::nullopt;
  }

  /// MODEL (timed) and --field (default: the model's first field, else xi3); the machine.
  std::optional<Failure> loadModelAndField() {
    const auto loadStart = std::chrono::steady_clock::now();
    auto loaded = loadModel(r_.model);
    if (!loaded) return runtimeFailure(loaded.error());
    model_ = std::move(*loaded);
    run_.modelLoadSeconds = secondsSince(loadStart);
    if (model_.elements.empty())
      return runtimeFailure("model '" + r_.model + "' has no elements");
    const std::string fieldSpec =
        !r_.field.empty() ? r_.field : (model_.fields.empty() ? "xi3" : model_.fields.front().name);
    auto field = resolveScalarField(model_, fieldSpec);
    if (!field) return Failure{kExitUsage, "--field: " + field.error()};
    field_ = std::move(*field);
    run_.fieldLabel = field_.label;
    run_.cpu = cpuName();
    run_.threads = resolveThreadCount(r_.threads);
    run_.date = isoTimestampUtc();
    return std::nullopt;
  }

  /// --out, created; every output is checked before the first frame: the report folder accepts
  /// files, and a --cache that is to be written can be.
  std::optional<Failure> prepareOutputs() {
    std::error_code ec;
    fs::create_directories(r_.out, ec);
    if (ec || !fs::is_directory(r_.out))
      return runtimeFailure("cannot create the output folder '" + r_.out + "': " +
                            (ec ? ec.message() : std::string("not a folder")));
    dir_ = r_.out;
    std::vector<fs::path> outputs = {dir_ / "report.md"};
    if (!r_.cache.empty() && !fs::exists(r_.cache)) outputs.push_back(r_.cache);
    for (const fs::path& output : outputs)
      if (auto s = checkOutputPath(output); !s) return runtimeFailure(s.error());
    return std::nullopt;
  }

  bool wants(bool (*test)(const Column&)) const {
    return std::any_of(run_.plan.columns.begin(), run_.plan.columns.end(), test);
  }

  /// With a proxy column, the proxy cache: the given one when it exists, else built now (and
  /// written to --cache, or to DIR/proxy_cache.h5).
  std::optional<Failure> ensureProxyCache() {
    if (!wants([](const Column& c) { return c.mode == RenderMode::Proxy; })) return std::nullopt;
    run_.cacheUsed = r_.cache.empty() ? (dir_ / "proxy_cache.h5").string() : r_.cache;
    if (!r_.cache.empty() && fs::exists(r_.cache)) return std::nullopt;
    if (!r_.quiet)
      std::fprintf(stderr, "xiray-bench: precomputing the proxy cache %s\n",
                   run_.cacheUsed.c_str());
    const auto start = std::chrono::steady_clock::now();
    auto table = precomputeProxyTable(model_, run_.plan.precompute);
    if (!table) return runtimeFailure("precompute: " + table.error());
    if (auto s = writeProxyCache(run_.cacheUsed, *table); !s) return runtimeFailure(s.error());
    run_.precomputeSeconds = secondsSince(start);
    run_.cacheBuilt = true;
    return std::nullopt;
  }

  /// With a GPU column, the Vulkan context (--device), timed.
  std::optional<Failure> createContext() {
    if (!wants([](const Column& c) { return c.mode != RenderMode::Reference; }))
      return std::nullopt;
    const auto start = std::chrono::steady_clock::now();
    VulkanContextBuilder builder;
    builder.setApplicationName("xiray-bench").fromEnvironment();
    if (!r_.device.empty()) builder.setDeviceName(r_.device);
    auto built = builder.build();
    if (!built) return runtimeFailure(built.error());
    context_ = std::move(*built);
    run_.contextSeconds = secondsSince(start);
    run_.device = context_->describe();
    return std::nullopt;
  }

  /// The model's session (reference, direct and proxy) and the frame settings.
  void createSession() {
    so_.cachePath = run_.cacheUsed;
    so_.applicationName = "xiray-bench";
    so_.threads = r_.threads;
    so_.progress = !r_.quiet;
    so_.context = context_.get();
    session_ = std::make_unique<RenderSession>(model_, field_, so_);
    frame_.camera = orbitCamera(model_.bounds(), orbit_, r_.fovDegrees, false);
    frame_.transferFunction = tf_;
    frame_.step = r_.step;
    frame_.integration = run_.plan.integration;
    frame_.lookup = run_.plan.lookup;
  }

  size_t sizeIndex(int size) const {
    const std::vector<int>& sizes = run_.plan.sizes;
    return static_cast<size_t>(std::find(sizes.begin(), sizes.end(), size) - sizes.begin());
  }
  size_t cellIndex(const BenchFrame& f) const {
    return f.column * run_.plan.sizes.size() + sizeIndex(f.size);
  }

  /// The seconds the frames from `done` on will take: per column from its latest timed frame
  /// (seconds per pixel), or from the mean of all columns measured so far.
  double eta(size_t done) const {
    double known = 0.0;
    int count = 0;
    for (double s : secondsPerPixel_)
      if (s > 0) {
        known += s;
        ++count;
      }
    const double fallback = count ? known / count : 0.0;
    double remaining = 0.0;
    for (size_t i = done; i < schedule_.size(); ++i) {
      const BenchFrame& f = schedule_[i];
      remaining += (secondsPerPixel_[f.column] > 0 ? secondsPerPixel_[f.column] : fallback) *
                   static_cast<double>(f.size) * f.size;
    }
    return remaining;
  }

  /// The session of column `ci` before its first frame: the model's, or for resample one of its
  /// own (its grid read from or built into --grid-dir, else built in memory); prepared.
  std::optional<Failure> prepareColumn(size_t ci) {
    const Column& col = run_.plan.columns[ci];
    ColumnSummary& summary = run_.summaries[ci];
    RenderSession* s = session_.get();
    if (col.mode == RenderMode::Resample) {
      RenderSessionOptions ro = so_;
      if (!r_.gridDir.empty()) {
        auto file = ensureGrid(r_, model_, field_, col.resampleN, summary);
        if (!file) return runtimeFailure(file.error());
        ro.gridPath = *file;
      } else {
        ro.resampleSamples = col.resampleN;
        if (!r_.quiet)
          std::fprintf(stderr, "xiray-bench: building the %d³ resample grid\n", col.resampleN);
      }
      resampleSessions_[ci] = std::make_unique<RenderSession>(model_, field_, ro);
      s = resampleSessions_[ci].get();
    }
    if (auto st = s->prepare(col.mode); !st)
      return runtimeFailure(col.name() + ": " + st.error());
    summary.setupSeconds = s->setupSeconds(col.mode);
    if (col.mode == RenderMode::Resample && r_.gridDir.empty())
      summary.gridBuildSeconds = s->gridBuildSeconds();
    sessions_[ci] = s;
    return std::nullopt;
  }

  /// A timed frame's wall and GPU times; of the cell's last frame also the image and counters.
  void recordTimedFrame(const BenchFrame& bf, FrameOutcome& outcome, bool cellDone) {
    const Column& col = run_.plan.columns[bf.column];
    const size_t index = cellIndex(bf);
    Cell& cell = pending_[index];
    cell.wallSeconds.push_back(outcome.seconds);
    secondsPerPixel_[bf.column] = outcome.seconds / (static_cast<double>(bf.size) * bf.size);
    if (!outcome.passes.empty()) {
      double ms = 0.0;
      for (const PassTiming& pass : outcome.passes) ms += pass.milliseconds;
      cell.gpuMilliseconds.push_back(ms);
    }
    if (cellDone) {
      lastImages_[index] = std::move(outcome.image);
      for (const auto& [name, value] : outcome.counters) cell.counters[name] = value;
      for (const auto& [name, value] : outcome.counters)
        if (col.mode == RenderMode::Reference && name == "step" && value.is_number())
          run_.referenceStep = value.template get<double>();
    }
  }

  /// A cell whose frames are all rendered: its medians, its image, for a mode other than the
  /// reference its error and difference heatmap, the progress line; into run_.cells.
  std::optional<Failure> finishCell(const BenchFrame& bf) {
    const Column& col = run_.plan.columns[bf.column];
    const size_t index = cellIndex(bf);
    Cell& cell = pending_[index];
    Image& last = lastImages_[index];
    const int size = bf.size;
    cell.wallMedian = median(cell.wallSeconds);
    if (!cell.gpuMilliseconds.empty()) cell.gpuMedian = median(cell.gpuMilliseconds);
    cell.image = col.slug() + "_" + std::to_string(size) + ".png";
    if (auto st = writePng(dir_ / cell.image, opaque(last)); !st)
      return runtimeFailure(st.error());
    if (col.mode == RenderMode::Reference && r_.converged) {
      // The gold standard beside the same-step reference: the step halved until converged.
      FrameSettings fine = frame_;
      fine.width = fine.height = size;
      fine.converged = true;
      if (!r_.quiet)
        std::fprintf(stderr, "xiray-bench: converging the reference at %d²\n", size);
      auto outcome = sessions_[bf.column]->render(RenderMode::Reference, fine);
      if (!outcome)
        return runtimeFailure("converged reference at " + std::to_string(size) + "²: " +
                              outcome.error());
      double step = 0.0, change = 0.0;
      for (const auto& [name, value] : outcome->counters) {
        if (name == "step" && value.is_number()) step = value.template get<double>();
        if (name == "convergedChange" && value.is_number()) change = value.template get<double>();
      }
      run_.converged[size] = {step, change};
      convergedImages_[size] = std::move(outcome->image);
    }
    if (auto conv = convergedImages_.find(size); conv != convergedImages_.end())
      cell.convergedError = compareImages(last, conv->second, r_.threshold);
    if (col.mode == RenderMode::Reference) {
      referenceImages_[size] = std::move(last);
    } else if (auto ref = referenceImages_.find(size); ref != referenceImages_.end()) {
      cell.error = compareImages(last, ref->second, r_.threshold);
      cell.pixels = last.pixelCount();
      cell.pixelsAboveTenth = static_cast<size_t>(
          std::llround(compareImages(last, ref->second, 0.1).fractionAboveThreshold *
                       static_cast<double>(cell.pixels)));
      cell.heatmap = "diff_" + col.slug() + "_" + std::to_string(size) + ".png";
      if (auto st = writePng(dir_ / cell.heatmap,
                             differenceHeatmap(last, ref->second, r_.heatmapScale));
          !st)
        return runtimeFailure(st.error());
    }
    last = Image();
    if (!r_.quiet) {
      std::string line = "[" + std::to_string(doneFrames_) + "/" +
                         std::to_string(schedule_.size()) + " frames] " + col.name() + " " +
                         std::to_string(size) + "²: " + seconds3(cell.wallMedian) + " s";
      if (!cell.gpuMilliseconds.empty()) line += " (GPU " + seconds3(cell.gpuMedian) + " ms)";
      if (cell.error) line += ", RMSE " + general(cell.error->rmse, 3);
      line += "; elapsed " + formatDuration(secondsSince(benchStart_)) + ", ETA " +
              formatDuration(eta(doneFrames_));
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    run_.cells.push_back(std::move(cell));
    return std::nullopt;
  }

  /// Schedule frame `i`: its column's session prepared first if need be, the frame rendered
  /// and recorded, its cell finished after its last frame, its column's session released
  /// after the column's last.
  std::optional<Failure> renderFrame(size_t i) {
    const BenchFrame& bf = schedule_[i];
    const size_t ci = bf.column;
    const Column& col = run_.plan.columns[ci];
    if (!sessions_[ci])
      if (auto f = prepareColumn(ci)) return f;
    RenderSession* s = sessions_[ci];
    const size_t index = cellIndex(bf);
    Cell& cell = pending_[index];
    cell.column = ci;
    cell.size = bf.size;
    frame_.width = frame_.height = bf.size;
    auto outcome = s->render(col.mode, frame_);
    if (!outcome)
      return runtimeFailure(col.name() + " at " + std::to_string(bf.size) + "²: " +
                            outcome.error());
    ++doneFrames_;
    const bool cellDone = --framesLeft_[index] == 0;
    if (bf.timed) recordTimedFrame(bf, *outcome, cellDone);
    if (cellDone)
      if (auto f = finishCell(bf)) return f;
    if (i == lastFrameOfColumn_[ci]) {
      // The session's warm-up frame (shader compilation) ran inside the first render: a
      // one-off cost, counted with the setup, not in any frame.
      ColumnSummary& summary = run_.summaries[ci];
      summary.setupSeconds = s->setupSeconds(col.mode);
      summary.peakRssMiB = peakRssMiB();
      resampleSessions_[ci].reset();
    }
    return std::nullopt;
  }

  /// Every frame in the order they render (tools/bench_schedule.h): back to back per cell, or
  /// with --interleave round-robin over the modes at each size; then the cells sorted.
  std::optional<Failure> renderSchedule() {
    const BenchPlan& p = run_.plan;
    schedule_ = benchSchedule(p.columns.size(), p.sizes, r_.warmup, r_.repeat, r_.interleave,
                              run_.hasReference());
    // Per cell: the frames still to render; per column: the index of its last frame.
    framesLeft_.assign(p.columns.size() * p.sizes.size(), 0);
    lastFrameOfColumn_.assign(p.columns.size(), 0);
    for (size_t i = 0; i < schedule_.size(); ++i) {
      ++framesLeft_[cellIndex(schedule_[i])];
      lastFrameOfColumn_[schedule_[i].column] = i;
    }
    benchStart_ = std::chrono::steady_clock::now();
    secondsPerPixel_.assign(p.columns.size(), 0.0);
    resampleSessions_.resize(p.columns.size());
    sessions_.assign(p.columns.size(), nullptr);
    pending_.resize(p.columns.size() * p.sizes.size());
    lastImages_.resize(p.columns.size() * p.sizes.size());
    run_.summaries.resize(p.columns.size());
    for (size_t i = 0; i < schedule_.size(); ++i)
      if (auto f = renderFrame(i)) return f;
    // The tables and files list the cells column by column, size by size, whatever the order.
    std::stable_sort(run_.cells.begin(), run_.cells.end(), [&](const Cell& a, const Cell& b) {
      return a.column != b.column ? a.column < b.column : a.size < b.size;
    });
    return std::nullopt;
  }

  /// The plots, results.csv, results.json and report.md.
  std::optional<Failure> writeReports() {
    if (auto st = writePlots(run_, dir_); !st) return runtimeFailure(st.error());
    if (auto st = writeFileAtomically(dir_ / "results.csv", resultsCsv(run_)); !st)
      return runtimeFailure(st.error());
    if (auto st = writeFileAtomically(dir_ / "results.json", resultsJson(run_).dump(2) + "\n");
        !st)
      return runtimeFailure(st.error());
    if (auto st = writeFileAtomically(dir_ / "report.md", reportMarkdown(run_)); !st)
      return runtimeFailure(st.error());
    return std::nullopt;
  }

  const BenchRequest& r_;
  BenchRun run_;
  OrbitParameters orbit_;
  TransferFunction tf_;
  Model model_;
  ScalarFieldRef field_;
  fs::path dir_;
  std::unique_ptr<VulkanContext> context_;
  RenderSessionOptions so_;
  std::unique_ptr<RenderSession> session_;
  FrameSettings frame_;
  // The frame loop's state (renderSchedule).
  std::vector<BenchFrame> schedule_;
  std::vector<int> framesLeft_;
  std::vector<size_t> lastFrameOfColumn_;
  size_t doneFrames_ = 0;
  std::chrono::steady_clock::time_point benchStart_ = std::chrono::steady_clock::now();
  std::vector<double> secondsPerPixel_;
  std::vector<std::unique_ptr<RenderSession>> resampleSessions_;
  std::vector<RenderSession*> sessions_;
  std::vector<Cell> pending_;
  std::vector<Image> lastImages_;
  std::map<int, Image> referenceImages_, convergedImages_;
};

}  // namespace

int runBench(const BenchRequest& r) {
  BenchRunner runner(r);
  if (auto f = runner.runAll()) {
    std::fprintf(stderr, "xiray-bench: %s\n", f->message.c_str());
    return f->code;
  }
  return kExitOk;
}

}  // namespace xiray::bench
