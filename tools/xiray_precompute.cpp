// xiray-precompute: proxy-ray precompute of a model (docs/design.md §7, §8, §10) into an HDF5
// cache.
// Exit codes: 0 success, 1 failure (model, options out of range, an output that cannot be
// written), 2 usage error.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

#include "core/model_hash.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "precompute/proxy_precompute.h"
#include "precompute/resample_grid.h"
#include "tools/cli_common.h"
#ifdef XIRAY_MPI
#include <sstream>

#include <mpi.h>

#include "precompute/mpi_precompute.h"
#endif

namespace {

std::string formatBytes(double bytes) {
  char text[32];
  if (bytes >= 1 << 20)
    std::snprintf(text, sizeof(text), "%.2f MiB", bytes / (1 << 20));
  else if (bytes >= 1 << 10)
    std::snprintf(text, sizeof(text), "%.1f KiB", bytes / (1 << 10));
  else
    std::snprintf(text, sizeof(text), "%.0f B", bytes);
  return text;
}

/// The summary table; `t` needs its header, parameters and element count only.
void printSummary(const xiray::Model& model, const xiray::ProxyTable& t,
                  const xiray::ProxyPrecomputeReport& report, const std::string& clusters,
                  const std::string& criterion, const std::string& out, double bytes) {
  std::printf("model          %s (%d elements, %s)\n", model.name.c_str(), t.elementCount,
              t.modelHash.c_str());
  std::printf("parameters     k = %d, C = %d, M = %d, tolerance = %g, clusters = %s (%s), "
              "baseline degree %d, spline %d\n",
              t.facePoints, t.controlPoints, t.steps, t.tolerance, clusters.c_str(),
              criterion.c_str(), t.baselineDegree, t.baselineSplineSize);
  std::printf("proxies        %zu (%d per element)\n", report.proxies,
              t.pointsPerElement() * t.pointsPerElement());
  std::printf("valid          %zu (%.2f %%), of which %zu (%.2f %%) extended beyond the element\n",
              report.validProxies,
              100.0 * report.validProxies / std::max<size_t>(report.proxies, 1),
              report.extendedProxies,
              100.0 * report.extendedProxies / std::max<size_t>(report.proxies, 1));
  std::printf("rejected       %zu (spline fit error above --max-fit-error), %zu beyond the "
              "element whose deviation is far above any inside it\n",
              report.rejectedProxies, report.droppedExtendedProxies);
  std::printf("affine         %d elements\n", report.affineElements);
  std::printf("fit error      %.3g (max, ξ)\n", report.maxFitError);
  std::printf("cluster error  %.3g (max, ξ), %.3g (rms), %.3g (mean)\n", report.maxClusterError,
              report.rmsClusterError, report.meanClusterError);
  // Whether the tolerance asked for holds, in the criterion's sense and for every proxy: the
  // rms criterion lets single proxies exceed it (precompute/proxy_cluster.h).
  if (clusters == "auto" && report.maxClusterError > t.tolerance) {
    if (criterion == "rms")
      std::printf("tolerance      met as rms (%.3g <= %g); the largest cluster error is %.3g× "
                  "the tolerance: --cluster-criterion max holds it for every proxy\n",
                  report.rmsClusterError, t.tolerance, report.maxClusterError / t.tolerance);
    else
      std::printf("tolerance      NOT met: the largest cluster error is %.3g× the tolerance "
                  "%g\n",
                  report.maxClusterError / t.tolerance, t.tolerance);
  }
  // K = the k-means centroids + the curves stored exactly (their own centroid) + the one
  // all-zero centroid that the valid proxies of affine elements share (where there are any).
  const size_t shared = report.clusters - std::min(report.clusters,
                                                   report.treeClusters + report.exactClusters);
  std::string parts = std::to_string(report.treeClusters) + " k-means + " +
                      std::to_string(report.exactClusters) + " exact";
  if (shared > 0)
    parts += " + " + std::to_string(shared) + (shared == 1 ? " zero centroid" : " zero centroids") +
             " for the affine elements";
  std::printf("K              %zu (%s; %zu curves clustered)\n", report.clusters, parts.c_str(),
              report.clusteredVectors);
  std::printf("cache          %s (%s)\n", out.c_str(), formatBytes(bytes).c_str());
  std::printf("seconds        %.2f tracing + %.2f clustering\n", report.traceSeconds,
              report.clusterSeconds);
  std::printf("peak memory    %s (maximum resident set size)\n",
              formatBytes(xiray::peakRssMiB() * 1024.0 * 1024.0).c_str());
}

#ifdef XIRAY_MPI
/// MPI_Init_thread … MPI_Finalize around main (tracing threads make no MPI calls).
struct MpiSession {
  int rank = 0, ranks = 1;
  MpiSession(int* argc, char*** argv) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  }
  ~MpiSession() { MPI_Finalize(); }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};
#endif

}  // namespace

int main(int argc, char** argv) {
  using namespace xiray;
#ifdef XIRAY_MPI
  // Every rank parses the same arguments and loads the same model; rank 0 alone prints.
  MpiSession mpi(&argc, &argv);
  const bool printing = mpi.rank == 0;
  size_t candidateLimit = MpiPrecomputeOptions{}.candidateLimit;
#endif
  CLI::App app{
      "xiray-precompute: traces proxy rays between face grid points of every element, fits "
      "their ξ-deviation with Catmull-Rom splines, clusters them (FLANN hierarchical k-means) "
      "and writes an HDF5 proxy cache (docs/design.md §7, §8)."};
  std::string modelSpec, out, clusters = "auto", criterion = "rms";
  ProxyPrecomputeOptions options;
  unsigned seed = 1;
  bool perElement = false, quiet = false;
  app.add_option("MODEL", modelSpec, modelSpecHelp())->required();
  app.add_option("--out,-o", out, "cache file to write (HDF5); required unless --resample is "
                                 "given");
  int resampleSamples = 0;
  std::string resampleField, resampleOut;
  app.add_option("--resample", resampleSamples, "also build a resample-mode world grid with N "
                                                "samples on the longest axis (cubic voxels)")
      ->check(CLI::Range(2, 4096));
  app.add_option("--field", resampleField, "--resample: the field to sample (default: the "
                                           "first)");
  app.add_option("--resample-out", resampleOut, "--resample: the grid file to write (HDF5)");
  app.add_option("--face-points", options.trace.facePoints, "k: k×k grid points per face")
      ->check(CLI::Range(2, 64))
      ->capture_default_str();
  app.add_option("--control-points", options.trace.controlPoints,
                 "C: Catmull-Rom control points per proxy, ends included")
      ->check(CLI::Range(3, kMaxControlPoints))
      ->capture_default_str();
  app.add_option("--steps", options.trace.steps, "M: Newton continuation steps per chord")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--extension", options.trace.extensionSlack,
                 "chords that leave the element are traced on through the continuation of its "
                 "map within [-s, 1+s]^3 and kept as blend neighbours (0 = invalid)")
      ->check(cli::finiteRange(0.0, 2.0))
      ->capture_default_str();
  app.add_option("--max-fit-error", options.trace.maxFitError,
                 "a proxy whose spline misses its traced curve by more than this (ξ) is invalid, "
                 "so segments near it fall back to Newton (0 = keep all)")
      ->check(cli::NonNegative)
      ->capture_default_str();
  app.add_option("--station-tolerance", options.trace.stationTolerance,
                 "ξ: each element gets the fewest run-time stations per segment (2 to 8) whose "
                 "Hermite interpolant stays this close to its proxies' curves, or none (the "
                 "curve evaluated at every sample) when 8 do not")
      ->check(cli::finiteRange(1e-9, 1.0))
      ->capture_default_str();
  app.add_option("--baseline-degree", options.trace.baselineDegree,
                 "total degree of the polynomial baseline (a per-element fit of ξ on the "
                 "element's coordinates that the proxies only correct; 0 = ξ-chord and affine "
                 "coordinate baselines only)")
      ->check(CLI::Range(0, kProxyMaxBaselineDegree))
      ->capture_default_str();
  app.add_option("--baseline-spline", options.trace.baselineSpline,
                 "control points per axis of the spline baseline (a tricubic B-spline fit of ξ "
                 "on the element's coordinates, tried beside the polynomial; 0 = none)")
      ->check(CLI::IsMember({0, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16}))
      ->capture_default_str();
  app.add_option("--tolerance", options.trace.tolerance,
                 "ξ tolerance of the clustering (max error per control point) and of the "
                 "affine-element flag")
      ->check(cli::Positive)
      ->capture_default_str();
  app.add_option("--clusters", clusters,
                 "K: a number (fixed), 'auto' (smallest K within the tolerance) or 'none' "
                 "(unclustered, exact)")
      ->capture_default_str();
  app.add_option("--cluster-criterion", criterion,
                 "what --clusters auto keeps within the tolerance: 'rms' (root mean square of "
                 "the per-curve errors) or 'max' (every curve; stores outliers exactly)")
      ->check(CLI::IsMember({"rms", "max"}))
      ->capture_default_str();
  app.add_option("--threads", options.threads, "worker threads (0 = all cores)")
      ->check(cli::NonNegative)
      ->capture_default_str();
  app.add_option("--seed", seed, "random seed of the k-means initialisation")
      ->capture_default_str();
  app.add_flag("--per-element", perElement, "print the per-element statistics table");
  app.add_flag("--quiet,-q", quiet, "no progress bar");
#ifdef XIRAY_MPI
  app.add_option("--candidate-limit", candidateLimit,
                 "MPI: most curves clustered on rank 0 (every s-th curve beyond it; "
                 "docs/distributed.md)")
      ->check(cli::Positive)
      ->capture_default_str();
#endif
  try {
    app.parse(argc, argv);
    if (out.empty() && resampleSamples == 0)
      throw CLI::ValidationError("--out", "a cache file is required (or --resample N)");
    if ((resampleSamples == 0) != resampleOut.empty())
      throw CLI::ValidationError("--resample", "--resample N and --resample-out GRID.h5 go "
                                               "together");
    if (!out.empty() && !resampleOut.empty() &&
        std::filesystem::path(out).lexically_normal() ==
            std::filesystem::path(resampleOut).lexically_normal())
      throw CLI::ValidationError("--resample-out", "'" + resampleOut + "' is the --out file "
                                                   "too; expected two different files");
    if (clusters == "auto") {
      options.cluster.mode = ClusterMode::Auto;
    } else if (clusters == "none") {
      options.cluster.mode = ClusterMode::None;
    } else {
      size_t used = 0;
      long long k = -1;
      try {
        k = std::stoll(clusters, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != clusters.size() || k < 1)
        throw CLI::ValidationError("--clusters", "expected a positive number, 'auto' or "
                                                 "'none', found '" + clusters + "'");
      options.cluster.mode = ClusterMode::Fixed;
      options.cluster.clusters = static_cast<size_t>(k);
    }
  } catch (const CLI::ParseError& e) {
#ifdef XIRAY_MPI
    if (!printing) {
      std::ostringstream quietOut, quietErr;
      const int code = app.exit(e, quietOut, quietErr);
      return code == 0 ? 0 : 2;
    }
#endif
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  options.cluster.seed = seed;
  options.cluster.criterion = criterion == "max" ? ClusterCriterion::Max : ClusterCriterion::Rms;
  options.progress = !quiet;
  options.generator = "xiray-precompute " XIRAY_VERSION;

  // Before the model is read and minutes of tracing start: every output can be written (with
  // MPI every rank checks, so that all of them stop together; rank 0 alone prints).
  for (const auto& [option, path] :
       {std::pair{"--out", out}, std::pair{"--resample-out", resampleOut}}) {
    if (path.empty()) continue;
    if (auto s = checkOutputPath(path); !s) {
#ifdef XIRAY_MPI
      if (printing)
#endif
        std::fprintf(stderr, "xiray-precompute: %s: %s\n", option, s.error().c_str());
      return kExitFailure;
    }
  }

  auto model = loadModel(modelSpec);
  // --resample: builds the grid, writes it and prints its summary; false after a message.
  const auto writeResampleGrid = [&] {
    ResampleOptions resample;
    resample.samples = resampleSamples;
    resample.threads = options.threads;
    resample.progress = !quiet;
    resample.generator = options.generator;
    auto summary = precomputeResampleGrid(*model, resampleField, resampleOut, resample);
    if (!summary) {
      std::fprintf(stderr, "xiray-precompute: %s\n", summary.error().c_str());
      return false;
    }
    std::printf("%s\n", summary->c_str());
    return true;
  };
#ifdef XIRAY_MPI
  if (!model) {
    if (printing) std::fprintf(stderr, "xiray-precompute: %s\n", model.error().c_str());
    return 1;
  }
  options.progress = !quiet && printing;
  // The resample grid is one serial file: rank 0 builds it while the others wait.
  if (resampleSamples > 0) {
    int failed = 0;
    if (printing) failed = writeResampleGrid() ? 0 : 1;
    MPI_Bcast(&failed, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (failed) return 1;
    if (out.empty()) return 0;
  }
  MpiPrecomputeOptions distributed;
  distributed.precompute = options;
  distributed.candidateLimit = candidateLimit;
  MpiPrecomputeReport report;
  if (auto s = precomputeProxyCacheMpi(MPI_COMM_WORLD, *model, out, distributed, &report); !s) {
    if (printing) std::fprintf(stderr, "xiray-precompute: %s\n", s.error().c_str());
    return 1;
  }
  if (!printing) return 0;
  if (perElement) {
    auto written = readProxyCache(out);
    if (!written) {
      std::fprintf(stderr, "xiray-precompute: %s\n", written.error().c_str());
      return 1;
    }
    std::fputs(formatProxyElementTable(*written).c_str(), stdout);
  }
  {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(out, ec);
    ProxyTable header = makeProxyTableHeader(*model, options, 0);
    header.elementCount = static_cast<int>(model->elements.size());
    printSummary(*model, header, report.totals, clusters, criterion, out,
                 static_cast<double>(bytes));
    double slowest = 0.0, fastest = report.rankSeconds.empty() ? 0.0 : report.rankSeconds[0];
    int fewest = static_cast<int>(model->elements.size()), most = 0;
    for (int r = 0; r < report.ranks; ++r) {
      slowest = std::max(slowest, report.rankSeconds[r]);
      fastest = std::min(fastest, report.rankSeconds[r]);
      const int n = report.firstElement[r + 1] - report.firstElement[r];
      fewest = std::min(fewest, n);
      most = std::max(most, n);
    }
    std::printf("ranks          %d (%d..%d elements each, tracing %.2f..%.2f s)\n", report.ranks,
                fewest, most, fastest, slowest);
    std::printf("candidates     %zu curves clustered on rank 0 (K %zu), %zu made exact for the "
                "whole model\n",
                report.candidates, report.candidateClusters, report.modelExact);
    std::printf("writing        %.2f s (parallel HDF5)\n", report.writeSeconds);
  }
  return 0;
#else
  if (!model) {
    std::fprintf(stderr, "xiray-precompute: %s\n", model.error().c_str());
    return 1;
  }
  if (resampleSamples > 0) {
    if (!writeResampleGrid()) return 1;
    if (out.empty()) return 0;
  }
  ProxyPrecomputeReport report;
  auto table = precomputeProxyTable(*model, options, &report);
  if (!table) {
    std::fprintf(stderr, "xiray-precompute: %s\n", table.error().c_str());
    return 1;
  }
  if (auto s = writeProxyCache(out, *table); !s) {
    std::fprintf(stderr, "xiray-precompute: %s\n", s.error().c_str());
    return 1;
  }
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(out, ec);

  const ProxyTable& t = *table;
  if (perElement) {
    std::fputs(formatProxyElementTable(t).c_str(), stdout);
  }
  printSummary(*model, t, report, clusters, criterion, out, static_cast<double>(bytes));
  return 0;
#endif
}
