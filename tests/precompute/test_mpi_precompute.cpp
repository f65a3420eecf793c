// Distributed precompute (precompute/mpi_precompute.h, -DXIRAY_MPI=ON): the cost-balanced
// partition, the cache of 2 ranks against the cache of 1 (mpirun -np 2 --oversubscribe of
// xiray-precompute), the clustering criterion on the whole model, and failing runs.
#include <catch2/catch.hpp>

#include <signal.h>
#include <spawn.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "core/proxy.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "precompute/mpi_precompute.h"
#include "precompute/proxy_cluster.h"
#include "precompute/proxy_precompute.h"
#include "tests/formats/hdf5_test_util.h"

using namespace xiray;
namespace fs = std::filesystem;

extern char** environ;

namespace {

/// An empty folder of its own for each use.
fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(XIRAY_BINARY_DIR) / "test_mpi_precompute" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// mpirun with `ranks` ranks of xiray-precompute (root is allowed: CI runs as root).
std::vector<std::string> mpirunArguments(int ranks) {
  return {"mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none", "-np",
          std::to_string(ranks), XIRAY_PRECOMPUTE_EXE};
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

/// Starts a command with stdout and stderr into `log`; returns its pid.
pid_t spawn(const std::vector<std::string>& arguments, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(rc == 0);
  return pid;
}

int exitCode(pid_t pid) {
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Run {
  int code = -1;
  std::string output;
};

/// Runs xiray-precompute on `ranks` ranks with `arguments`.
Run precompute(int ranks, const std::string& arguments, const fs::path& log) {
  std::vector<std::string> command = mpirunArguments(ranks);
  for (const auto& w : split(arguments)) command.push_back(w);
  Run r;
  r.code = exitCode(spawn(command, log));
  r.output = readText(log);
  return r;
}

/// Every dataset and attribute of two caches is equal, bit for bit, but for the created time
/// and /stats/seconds (wall clock).
void requireSameContent(const fs::path& pathA, const fs::path& pathB) {
  auto a = readProxyCache(pathA);
  auto b = readProxyCache(pathB);
  REQUIRE(a);
  REQUIRE(b);
  CHECK(a->modelHash == b->modelHash);
  CHECK(a->generator == b->generator);
  CHECK(a->facePoints == b->facePoints);
  CHECK(a->controlPoints == b->controlPoints);
  CHECK(a->steps == b->steps);
  CHECK(std::memcmp(&a->tolerance, &b->tolerance, sizeof(double)) == 0);
  REQUIRE(a->elementCount == b->elementCount);
  CHECK(a->degenerate == b->degenerate);
  CHECK(a->affine == b->affine);
  CHECK(a->baseline == b->baseline);
  REQUIRE(a->baselineMatrix.size() == b->baselineMatrix.size());
  CHECK(std::memcmp(a->baselineMatrix.data(), b->baselineMatrix.data(),
                    a->baselineMatrix.size() * sizeof(double)) == 0);
  size_t clusterDifferences = 0;
  REQUIRE(a->cluster.size() == b->cluster.size());
  for (size_t i = 0; i < a->cluster.size(); ++i) clusterDifferences += a->cluster[i] != b->cluster[i];
  CHECK(clusterDifferences == 0);
  REQUIRE(a->clusterCount() == b->clusterCount());
  CHECK(std::memcmp(a->centroids.data(), b->centroids.data(), a->centroids.size() * 4) == 0);
  for (int e = 0; e < a->elementCount; ++e) {
    CAPTURE(e);
    const auto &x = a->stats[e], &y = b->stats[e];
    CHECK(std::memcmp(&x.fitError, &y.fitError, sizeof(double)) == 0);
    CHECK(std::memcmp(&x.clusterError, &y.clusterError, sizeof(double)) == 0);
    CHECK(std::memcmp(&x.invalidFraction, &y.invalidFraction, sizeof(double)) == 0);
  }
  auto sa = proxyCacheStorage(pathA);
  auto sb = proxyCacheStorage(pathB);
  REQUIRE(sa);
  REQUIRE(sb);
  REQUIRE(sa->datasets.size() == sb->datasets.size());
  for (size_t i = 0; i < sa->datasets.size(); ++i) {
    CAPTURE(sa->datasets[i].name);
    CHECK(sa->datasets[i].name == sb->datasets[i].name);
    CHECK(sa->datasets[i].type == sb->datasets[i].type);
    CHECK(sa->datasets[i].shape == sb->datasets[i].shape);
  }
}

/// The error of a deviation vector against a centroid as the clustering measures it
/// (precompute/proxy_cluster.h): assignToCentroids with that centroid alone, which assigns
/// without a search.
float centroidError(const float* vector, const float* centroid, int dim) {
  const std::vector<float> data(vector, vector + dim), centroids(centroid, centroid + dim);
  std::vector<uint32_t> assignment;
  std::vector<float> error;
  assignToCentroids(data, dim, centroids, 1, 0, assignment, error);
  return error.front();
}

enum class Expect { Rms, Max, Exact, Fixed, AllAffine };

/// The cache against a trace of the model in this process: the traced rows are the same, every
/// valid proxy indexes a centroid, the per-element cluster errors are the errors of the
/// proxies against their centroids, and the criterion holds over the whole model.
void requireSound(const fs::path& path, const Model& model, int facePoints, Expect expect,
                  int baselineDegree, double tolerance = 1e-3) {
  auto cache = readProxyCache(path);
  REQUIRE(cache);
  const ProxyTable& t = *cache;
  CHECK(t.baselineDegree == baselineDegree);
  ProxyPrecomputeOptions options;
  options.trace.facePoints = facePoints;
  options.trace.baselineDegree = baselineDegree;
  // The cases that switch the polynomial off switch the spline off too.
  options.trace.baselineSpline = baselineDegree == 0 ? 0 : 10;
  CHECK(t.baselineSplineSize == options.trace.baselineSpline);
  options.progress = false;
  const std::vector<ElementProxies> traced =
      traceProxyElements(model, 0, static_cast<int>(model.elements.size()), options);
  const size_t pairs = static_cast<size_t>(t.pointsPerElement()) * t.pointsPerElement();
  const int dim = t.interiorControlPoints() * 3;
  const size_t k = t.clusterCount();
  double squares = 0.0, worst = 0.0;
  size_t vectors = 0;
  for (int e = 0; e < t.elementCount; ++e) {
    CAPTURE(e);
    const ElementProxies& ep = traced[e];
    CHECK(t.affine[e] == (ep.affine ? 1 : 0));
    CHECK(t.baseline[e] == static_cast<uint8_t>(ep.baseline));
    CHECK(t.stats[e].fitError == ep.stats.fitError);
    CHECK(t.stats[e].invalidFraction == ep.stats.invalidFraction);
    for (int f = 0; f < 6; ++f) CHECK(t.degenerate[e * 6 + f] == ((ep.degenerateMask >> f) & 1u));
    double elementWorst = 0.0;
    size_t badIndex = 0;
    for (size_t q = 0; q < pairs; ++q) {
      const uint32_t c = t.cluster[e * pairs + q];
      if (!ep.valid[q]) {
        badIndex += c != kInvalidProxy;
        continue;
      }
      if (c >= k) {
        ++badIndex;
        continue;
      }
      if (ep.affine) continue;
      const double err =
          centroidError(&ep.control[q * dim], &t.centroids[static_cast<size_t>(c) * dim], dim);
      elementWorst = std::max(elementWorst, err);
      squares += err * err;
      worst = std::max(worst, err);
      ++vectors;
    }
    CHECK(badIndex == 0);
    if (!ep.affine) CHECK(t.stats[e].clusterError == Approx(elementWorst).margin(1e-12));
  }
  if (expect == Expect::AllAffine) {
    CHECK(vectors == 0);
    CHECK(std::count(t.affine.begin(), t.affine.end(), 1) == t.elementCount);
    return;
  }
  REQUIRE(vectors > 0);
  const double rms = std::sqrt(squares / vectors);
  CAPTURE(rms, worst, vectors, k);
  switch (expect) {
    case Expect::Rms: CHECK(rms <= tolerance * (1 + 1e-6)); break;
    case Expect::Max: CHECK(worst <= tolerance); break;
    case Expect::Exact: CHECK(worst == 0.0); break;
    case Expect::Fixed: CHECK(k <= 64); break;
    case Expect::AllAffine: break;
  }
}

}  // namespace

TEST_CASE("Elements are split into contiguous ranges of about equal tracing cost",
          "[precompute]") {
  for (const char* spec : {"builtin:tongue:3", "builtin:heart"}) {
    auto model = loadModel(spec);
    REQUIRE(model);
    const int e = static_cast<int>(model->elements.size());
    std::vector<double> cost(e);
    double total = 0.0, largest = 0.0;
    for (int i = 0; i < e; ++i) {
      cost[i] = elementTraceCost(model->elements[i]);
      total += cost[i];
      largest = std::max(largest, cost[i]);
    }
    for (int ranks : {1, 2, 3, 5, 40}) {
      CAPTURE(spec, ranks);
      const std::vector<int> first = partitionElements(*model, ranks);
      REQUIRE(first.size() == static_cast<size_t>(ranks) + 1);
      CHECK(first.front() == 0);
      CHECK(first.back() == e);
      for (int r = 0; r < ranks; ++r) {
        CAPTURE(r);
        REQUIRE(first[r] <= first[r + 1]);
        double share = 0.0;
        for (int i = first[r]; i < first[r + 1]; ++i) share += cost[i];
        // Each boundary is the one nearest its target: a range misses its share by at most one
        // element at each end.
        CHECK(std::abs(share - total / ranks) <= largest + 1e-9 * total);
      }
    }
  }
  // The heart's apex elements have a collapsed face: fewer pairs to trace, a lower cost.
  auto heart = loadModel("builtin:heart");
  REQUIRE(heart);
  double withDegenerate = 0.0, without = 0.0;
  for (const Element& el : heart->elements) {
    bool degenerate = false;
    for (int f = 0; f < 6; ++f) degenerate = degenerate || proxyFaceDegenerate(el, f);
    (degenerate ? withDegenerate : without) = elementTraceCost(el);
  }
  REQUIRE(withDegenerate > 0.0);
  REQUIRE(without > 0.0);
  CHECK(withDegenerate < without);
}

TEST_CASE("2 MPI ranks write the cache that 1 rank writes", "[precompute]") {
  struct Case {
    const char* model;
    const char* options;
    Expect expect;
    int baselineDegree;
  };
  // No fitted baseline where the clustering is under test: with the default polynomial and
  // spline baselines the heart's elements are all affine and nothing is clustered (the last
  // case).
  const Case cases[] = {
      {"builtin:tongue:2", "--face-points 2", Expect::Rms, 0},
      {"builtin:tongue:2", "--face-points 2 --candidate-limit 900", Expect::Rms, 0},
      {"builtin:tongue:2", "--face-points 2 --cluster-criterion max", Expect::Max, 0},
      {"builtin:tongue:2", "--face-points 2 --clusters 64", Expect::Fixed, 0},
      {"builtin:tongue:2", "--face-points 2 --clusters none", Expect::Exact, 0},
      {"builtin:heart", "--face-points 2 --candidate-limit 1000", Expect::Rms, 0},
      {"builtin:heart", "--face-points 2", Expect::AllAffine, 5},
  };

  int n = 0;
  for (const Case& c : cases) {
    CAPTURE(c.model, c.options);
    const fs::path dir = scratch("same" + std::to_string(n++));
    const std::string fitted =
        c.baselineDegree == 0 ? " --baseline-degree 0 --baseline-spline 0" : "";
    const std::string common =
        std::string(c.model) + " " + c.options + fitted + " --quiet --threads 1";
    const Run one = precompute(1, common + " -o " + (dir / "one.h5").string(), dir / "one.log");
    CAPTURE(one.output);
    REQUIRE(one.code == 0);
    const Run two = precompute(2, common + " -o " + (dir / "two.h5").string(), dir / "two.log");
    CAPTURE(two.output);
    REQUIRE(two.code == 0);
    // Rank 0 alone prints: one summary.
    CHECK(two.output.find("ranks          2 (") != std::string::npos);
    CHECK(two.output.find("model ") == two.output.rfind("model "));
    requireSameContent(dir / "one.h5", dir / "two.h5");
    auto model = loadModel(c.model);
    REQUIRE(model);
    requireSound(dir / "two.h5", *model, 2, c.expect, c.baselineDegree);
  }
}

TEST_CASE("The serial precompute and 2 MPI ranks agree but for the final assignment",
          "[precompute]") {
  // The serial path (precomputeProxyTable + writeProxyCache, what the non-MPI build runs) and
  // the MPI path agree dataset by dataset (crc32 of the values, tests/formats/hdf5_test_util.h),
  // wall-clock timings aside, with one documented exception (docs/distributed.md): when every
  // curve is a candidate (here) both cluster the same curves into the same centroids, but the
  // MPI path then assigns every curve afresh to its nearest final centroid, where the serial
  // one keeps the assignment of its k-means cut. So /proxies/cluster and /stats/cluster_error
  // differ; each path alone is repeatable (test_precompute.cpp, the 1- and 2-rank case above).
  const fs::path dir = scratch("serial_mpi");
  auto model = loadModel("builtin:heart");
  REQUIRE(model);
  ProxyPrecomputeOptions options;
  options.trace.facePoints = 3;
  options.trace.baselineDegree = 0;
  options.trace.baselineSpline = 0;
  options.threads = 1;
  options.progress = false;
  ProxyPrecomputeReport report;
  auto table = precomputeProxyTable(*model, options, &report);
  REQUIRE(table);
  REQUIRE(report.clusteredVectors > 1000);
  REQUIRE(writeProxyCache(dir / "serial.h5", *table));
  const Run two = precompute(2,
                             "builtin:heart --face-points 3 --baseline-degree 0 "
                             "--baseline-spline 0 --quiet --threads 1 -o " +
                                 (dir / "mpi.h5").string(),
                             dir / "mpi.log");
  CAPTURE(two.output);
  REQUIRE(two.code == 0);
  const auto serial = xiray::testing::datasetChecksums(dir / "serial.h5");
  const auto mpi = xiray::testing::datasetChecksums(dir / "mpi.h5");
  REQUIRE(serial.size() >= 10);
  REQUIRE(serial.size() == mpi.size());
  for (const auto& [dataset, crc] : serial) {
    if (dataset == "/stats/seconds" || dataset == "/proxies/cluster" ||
        dataset == "/stats/cluster_error")
      continue;
    CAPTURE(dataset);
    REQUIRE(mpi.count(dataset) == 1);
    CHECK(crc == mpi.at(dataset));
  }
  // The MPI assignment meets the same criterion: every proxy indexes a centroid within the
  // cluster errors it reports.
  requireSound(dir / "mpi.h5", *model, 3, Expect::Rms, 0);
}

TEST_CASE("A failing MPI run fails with a message and leaves no cache", "[precompute]") {
  SECTION("the cache folder does not exist") {
    const fs::path dir = scratch("unwritable");
    const fs::path out = dir / "missing" / "cache.h5";
    const Run r = precompute(2, "builtin:tongue:2 --face-points 2 --quiet -o " + out.string(),
                             dir / "run.log");
    CAPTURE(r.output);
    CHECK(r.code == 1);
    // Refused before any tracing, by the output check every rank runs (formats/atomic_file.h).
    CHECK(r.output.find("cannot write '" + out.string() + "'") != std::string::npos);
    CHECK(r.output.find("does not exist") != std::string::npos);
    CHECK(r.output.find("tracing") == std::string::npos);
    CHECK(!fs::exists(out));
  }
  SECTION("the model cannot be loaded: every rank fails, one message") {
    const fs::path dir = scratch("options");
    const fs::path out = dir / "cache.h5";
    const Run r = precompute(2, "builtin:nonexistent --quiet -o " + out.string(), dir / "run.log");
    CAPTURE(r.output);
    CHECK(r.code == 1);
    const size_t at = r.output.find("xiray-precompute: ");
    CHECK(at != std::string::npos);
    CHECK(r.output.find("xiray-precompute: ", at + 1) == std::string::npos);
    CHECK(!fs::exists(out));
  }
  SECTION("a rank is killed while tracing") {
    const fs::path dir = scratch("killed");
    const fs::path out = dir / "cache.h5";
    std::vector<std::string> command = mpirunArguments(2);
    for (const auto& w : split("builtin:tongue:3 --face-points 3 --quiet --threads 1 -o " +
                               out.string()))
      command.push_back(w);
    const pid_t mpirun = spawn(command, dir / "run.log");
    // Find rank 1 among mpirun's children (its environment names the rank) and kill it once it
    // has traced for a while.
    pid_t victim = -1;
    const auto start = std::chrono::steady_clock::now();
    while (victim < 0 && std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      for (const auto& entry : fs::directory_iterator("/proc")) {
        const std::string name = entry.path().filename().string();
        if (name.find_first_not_of("0123456789") != std::string::npos) continue;
        std::istringstream stat(readText(entry.path() / "stat"));
        std::string pid, comm, state;
        long parent = 0;
        stat >> pid >> comm >> state >> parent;
        if (parent != mpirun) continue;
        const std::string env = readText(entry.path() / "environ");
        if (env.find(std::string("OMPI_COMM_WORLD_RANK=1") + '\0') != std::string::npos)
          victim = static_cast<pid_t>(std::stol(name));
      }
    }
    REQUIRE(victim > 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    REQUIRE(kill(victim, SIGKILL) == 0);
    const int code = exitCode(mpirun);
    const std::string output = readText(dir / "run.log");
    CAPTURE(output);
    CHECK(code != 0);
    CHECK(output.find("rank 1") != std::string::npos);
    CHECK(output.find("signal 9") != std::string::npos);
    CHECK(!fs::exists(out));
    // Killed before writing: nothing at all beside the log.
    size_t files = 0;
    for (const auto& entry : fs::directory_iterator(dir)) files += entry.path().filename() != "run.log";
    CHECK(files == 0);
  }
}
