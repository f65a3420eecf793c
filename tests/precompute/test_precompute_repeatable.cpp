// Proxy-ray precompute (docs/design.md §7), repeatability and station counts: two runs (1 and 2
// threads) give the same table and cache bytes, and the default precompute chooses the stations
// it should (two on an affine element, six to eight off the heart's apex, none at it). The
// tracing, fitting and clustering tests are in test_precompute.cpp.
#include <catch2/catch.hpp>

#include <filesystem>
#include <map>
#include <random>

#include "core/faces.h"
#include "core/proxy.h"
#include "precompute/proxy_cluster.h"
#include "precompute/proxy_precompute.h"
#include "precompute/proxy_trace.h"
#include "precompute/proxy_validate.h"
#include "core/builtin.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "tests/formats/hdf5_test_util.h"
#include "tests/core/test_elements.h"
#include "tests/precompute/precompute_test_elements.h"

using namespace xiray;

using test::parallelepiped;
using test::smallOptions;

namespace {

/// Two precomputes of `model` with `options`, on 1 and on 2 threads, each written to a cache:
/// the tables and every dataset's crc32 agree, except /stats/seconds (wall-clock timings,
/// docs/formats.md). With `minTreeClusters` > 0 the run must cluster (FLANN): at least that many
/// clusters from the tree.
void requireRepeatable(const Model& model, ProxyPrecomputeOptions options, const std::string& name,
                       size_t minTreeClusters) {
  options.progress = false;
  std::vector<ProxyTable> tables;
  std::vector<std::map<std::string, uint32_t>> sums;
  for (int threads : {1, 2}) {
    options.threads = threads;
    ProxyPrecomputeReport report;
    auto t = precomputeProxyTable(model, options, &report);
    REQUIRE(t.ok());
    CAPTURE(name, threads, report.clusteredVectors, report.treeClusters, report.clusters);
    if (minTreeClusters > 0) {
      REQUIRE(report.clusteredVectors > 1000);
      REQUIRE(report.treeClusters >= minTreeClusters);
      REQUIRE(report.clusters > report.treeClusters / 2);
    }
    const auto path = std::filesystem::path(XIRAY_BINARY_DIR) /
                      ("test_repeatable_" + name + "_" + std::to_string(threads) + ".h5");
    REQUIRE(writeProxyCache(path, *t).ok());
    sums.push_back(xiray::testing::datasetChecksums(path));
    tables.push_back(std::move(*t));
    std::filesystem::remove(path);
  }
  const ProxyTable &a = tables[0], &b = tables[1];
  CHECK(a.cluster == b.cluster);
  CHECK(a.centroids == b.centroids);
  CHECK(a.baselineSpline == b.baselineSpline);
  CHECK(a.baselinePolynomial == b.baselinePolynomial);
  for (size_t e = 0; e < a.stats.size(); ++e) {
    CHECK(a.stats[e].fitError == b.stats[e].fitError);
    CHECK(a.stats[e].clusterError == b.stats[e].clusterError);
  }
  REQUIRE(sums[0].size() >= 10);
  REQUIRE(sums[0].size() == sums[1].size());
  for (const auto& [dataset, crc] : sums[0]) {
    if (dataset == "/stats/seconds") continue;
    CAPTURE(name, dataset);
    REQUIRE(sums[1].count(dataset) == 1);
    CHECK(crc == sums[1].at(dataset));
  }
}

}  // namespace

TEST_CASE("Precompute is repeatable: heart, ξ-chord baselines (clustered by FLANN)",
          "[precompute]") {
  // No fitted baseline: δ is the whole curvature, so every non-affine element's proxies are
  // clustered, and the k-means tree and the nearest-centroid search both run.
  ProxyPrecomputeOptions o;
  o.trace.facePoints = 3;
  o.trace.baselineDegree = 0;
  o.trace.baselineSpline = 0;
  requireRepeatable(makeBuiltinModel("heart").value(), o, "heart_chord", 16);
}

TEST_CASE("Precompute is repeatable: heart, default options", "[precompute][slow]") {
  // Every element of the heart is affine under the default fitted baselines (docs/proxy-rays.md):
  // nothing is clustered, and the fits themselves must repeat.
  requireRepeatable(makeBuiltinModel("heart").value(), ProxyPrecomputeOptions{}, "heart", 0);
}

TEST_CASE("Precompute is repeatable: cap_lv_16 (EX files)", "[precompute][slow]") {
  const auto dir = std::filesystem::path(XIRAY_TEST_DATA_DIR) / "ex" / "cap_lv_16";
  auto model = loadModel((dir / "heartmodel.exnode").string() + "," +
                         (dir / "globalhermiteparam.exelem").string());
  if (!model) FAIL(model.error());
  // Default options: cap_lv_16's elements are not affine, so its proxies are clustered.
  requireRepeatable(*model, ProxyPrecomputeOptions{}, "cap_lv_16", 16);
}

TEST_CASE("Stations: two on an affine element, six to eight off the heart's apex, none at it",
          "[precompute]") {
  // An affine map has straight chords in ξ: the interpolant through two stations is exact.
  const ElementProxies affine = traceElementProxies(parallelepiped(), smallOptions());
  CHECK(affine.stations == 2);
  // A distorted tricubic element needs more than two, and fewer at a looser tolerance.
  std::mt19937 rng(11);
  const Element curved = test::distortedTricubic(rng, 0.1);
  ProxyTraceOptions o = smallOptions();
  const ElementProxies ep = traceElementProxies(curved, o);
  const int strict = chooseStationCount(curved, ep, o.facePoints, o.controlPoints, 1e-6);
  const int loose = chooseStationCount(curved, ep, o.facePoints, o.controlPoints, 1e-2);
  CAPTURE(strict, loose, ep.stations);
  CHECK(loose >= 3);
  CHECK((strict == 0 || strict > loose));
  CHECK(chooseStationCount(curved, ep, o.facePoints, o.controlPoints, 10.0) == 2);
  // The heart's chords between faces bend in ξ: Catmull-Rom through eight stations missed them
  // (the 99th percentile of the per-chord error was 0.0074 at eight on element 6), the
  // Hermite interpolant with exact derivatives serves them with six to eight at the default
  // tolerance, and fewer at a looser one. Element 1 touches the apex, where θ and so the
  // derivatives are undefined: the exact curve, 0.
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  ProxyTraceOptions h;
  h.steps = 16;
  const ElementProxies hp = traceElementProxies(heart->elements[5], h);
  CHECK(hp.stations >= 6);
  CHECK(hp.stations <= 8);
  const int coarse = chooseStationCount(heart->elements[5], hp, h.facePoints, h.controlPoints, 0.03);
  CAPTURE(hp.stations, coarse);
  CHECK(coarse >= 2);
  CHECK(coarse < hp.stations);
  CHECK(traceElementProxies(heart->elements[0], h).stations == 0);
}
