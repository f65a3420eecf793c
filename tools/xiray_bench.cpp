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
//
// This file is the command line only. The run is split by concept: tools/bench_plan.{h,cpp}
// (the request checked into columns and sizes), tools/bench_run.{h,cpp} (the frames rendered,
// timed and compared; runBench), tools/bench_reports.{h,cpp} (report.md, results.csv,
// results.json and the plots), tools/bench_schedule.h (the order of the frames) and
// tools/bench_plot.{h,cpp} (drawing a plot).
#include <string>

#include <CLI/CLI.hpp>

#include "core/transfer_function.h"
#include "formats/model_io.h"
#include "tools/bench_plan.h"
#include "tools/bench_run.h"
#include "tools/cli_common.h"

int main(int argc, char** argv) {
  using namespace xiray;
  using bench::BenchRequest;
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
  app.add_option("--integration", r.integration,
                 "classification in every mode: preintegrated or sampled")
      ->capture_default_str();
  app.add_flag("--converged", r.converged,
               "also render the converged reference at each size (the step halved until the "
               "image changes by an RMSE below 1e-4) and report every mode's error against it, "
               "the same-step reference's too");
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
  return bench::runBench(r);
}
