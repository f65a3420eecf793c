#include "precompute/proxy_precompute.h"

#include <cstdio>

#include <chrono>
#include <ctime>

#include "core/model_hash.h"
#include "core/parallel.h"
#include "core/progress.h"

namespace xiray {

std::string isoTimestampUtc() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

Result<ProxyTable> precomputeProxyTable(const Model& model, const ProxyPrecomputeOptions& options,
                                        ProxyPrecomputeReport* report) {
  const ProxyTraceOptions& to = options.trace;
  if (to.facePoints < 2 || to.facePoints > 64)
    return Error{"face points: expected 2..64, found " + std::to_string(to.facePoints)};
  if (to.controlPoints < 3 || to.controlPoints > kMaxControlPoints)
    return Error{"control points: expected 3.." + std::to_string(kMaxControlPoints) +
                 ", found " + std::to_string(to.controlPoints)};
  if (to.steps < 1)
    return Error{"steps: expected at least 1, found " + std::to_string(to.steps)};
  if (!(to.tolerance > 0.0))
    return Error{"tolerance: expected a positive ξ tolerance, found " +
                 std::to_string(to.tolerance)};
  if (options.cluster.mode == ClusterMode::Fixed && options.cluster.clusters < 1)
    return Error{"clusters: expected at least 1"};
  if (model.elements.empty()) return Error{"model '" + model.name + "' has no elements"};

  const int e = static_cast<int>(model.elements.size());
  const int k = to.facePoints, c = to.controlPoints, interior = c - 2, dim = interior * 3;
  const size_t points = 6 * k * k, pairs = points * points;

  ProxyTable table;
  table.modelHash = modelGeometryHashString(model);
  table.generator = options.generator;
  table.created = isoTimestampUtc();
  table.facePoints = k;
  table.controlPoints = c;
  table.steps = to.steps;
  table.tolerance = to.tolerance;
  table.elementCount = e;
  table.degenerate.assign(static_cast<size_t>(e) * 6, 0);
  table.affine.assign(e, 0);
  table.cluster.assign(static_cast<size_t>(e) * pairs, kInvalidProxy);
  table.stats.assign(e, {});

  // Tracing.
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ElementProxies> traced(e);
  {
    ProgressBar bar("tracing " + std::to_string(static_cast<size_t>(e) * pairs) + " proxies",
                    e, options.progress);
    parallelFor(e, options.threads, [&](size_t i) {
      traced[i] = traceElementProxies(model.elements[i], to);
      bar.advance();
    });
    bar.finish();
  }
  const auto t1 = std::chrono::steady_clock::now();

  // Gather the vectors of non-affine elements.
  std::vector<float> data;
  std::vector<size_t> owner;  // proxy index (e·P² + pair) of each vector
  ProxyPrecomputeReport r;
  r.proxies = static_cast<size_t>(e) * pairs;
  for (int i = 0; i < e; ++i) {
    const ElementProxies& ep = traced[i];
    for (int f = 0; f < 6; ++f) table.degenerate[i * 6 + f] = (ep.degenerateMask >> f) & 1u;
    table.affine[i] = ep.affine ? 1 : 0;
    table.stats[i] = ep.stats;
    r.affineElements += ep.affine ? 1 : 0;
    r.maxFitError = std::max(r.maxFitError, ep.stats.fitError);
    for (size_t q = 0; q < pairs; ++q) {
      if (!ep.valid[q]) continue;
      ++r.validProxies;
      if (ep.affine) continue;
      data.insert(data.end(), ep.control.begin() + q * dim, ep.control.begin() + (q + 1) * dim);
      owner.push_back(static_cast<size_t>(i) * pairs + q);
    }
  }
  r.clusteredVectors = owner.size();

  ClusterOptions co = options.cluster;
  co.tolerance = to.tolerance;
  co.threads = options.threads;
  ClusterOutcome clustered;
  {
    ProgressBar bar("clustering " + std::to_string(owner.size()) + " curves", 1,
                    options.progress);
    clustered = clusterDeviations(data, dim, co);
    bar.advance();
    bar.finish();
  }
  const auto t2 = std::chrono::steady_clock::now();

  table.centroids = std::move(clustered.centroids);
  for (size_t v = 0; v < owner.size(); ++v) {
    table.cluster[owner[v]] = clustered.assignment[v];
    auto& st = table.stats[owner[v] / pairs];
    st.clusterError = std::max(st.clusterError, static_cast<double>(clustered.error[v]));
  }
  // Valid proxies of affine elements index an all-zero centroid (the runtime reads the affine
  // flag first; a reader that does not still gets δ ≡ 0).
  if (r.affineElements > 0) {
    const uint32_t zero = static_cast<uint32_t>(table.centroids.size() / dim);
    bool used = false;
    for (int i = 0; i < e; ++i) {
      if (!traced[i].affine) continue;
      for (size_t q = 0; q < pairs; ++q)
        if (traced[i].valid[q]) {
          table.cluster[static_cast<size_t>(i) * pairs + q] = zero;
          used = true;
        }
      // Reconstruction error of an affine element: its deviation, which the chord drops.
      table.stats[i].clusterError = traced[i].maxDeviation;
    }
    if (used) table.centroids.insert(table.centroids.end(), dim, 0.0f);
  }
  r.clusters = table.clusterCount();
  r.treeClusters = clustered.treeClusters;
  r.exactClusters = clustered.exactClusters;
  for (const auto& st : table.stats) r.maxClusterError = std::max(r.maxClusterError, st.clusterError);
  r.meanClusterError = clustered.meanError;
  r.rmsClusterError = clustered.rmsError;
  r.traceSeconds = std::chrono::duration<double>(t1 - t0).count();
  r.clusterSeconds = std::chrono::duration<double>(t2 - t1).count();
  if (report) *report = r;
  XIRAY_CHECK(table.consistent());
  return table;
}

std::string formatProxyElementTable(const ProxyTable& t) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%8s %6s %10s %10s %9s %9s %s\n", "element", "affine",
                "fit err", "clust err", "invalid", "seconds", "degenerate faces");
  out += line;
  for (int e = 0; e < t.elementCount; ++e) {
    std::string faces;
    for (int f = 0; f < 6; ++f)
      if (t.degenerate[e * 6 + f]) {
        if (!faces.empty()) faces += ",";
        faces += std::to_string(f);
      }
    const auto& s = t.stats[e];
    std::snprintf(line, sizeof line, "%8d %6s %10.3g %10.3g %8.2f%% %9.3f %s\n", e,
                  t.affine[e] ? "yes" : "no", s.fitError, s.clusterError,
                  100.0 * s.invalidFraction, s.seconds, faces.empty() ? "-" : faces.c_str());
    out += line;
  }
  return out;
}

}  // namespace xiray
