#include "precompute/proxy_precompute.h"

#include <cstdio>

#include <algorithm>
#include <chrono>

#include "core/model_hash.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/timestamp.h"

namespace xiray {

Status checkProxyPrecomputeOptions(const Model& model, const ProxyPrecomputeOptions& options) {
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
  if (to.baselineDegree < 0 || to.baselineDegree > kProxyMaxBaselineDegree)
    return Error{"baseline degree: expected 0.." + std::to_string(kProxyMaxBaselineDegree) +
                 ", found " + std::to_string(to.baselineDegree)};
  if (to.baselineSpline != 0 &&
      (to.baselineSpline < kProxyMinBaselineSpline || to.baselineSpline > kProxyMaxBaselineSpline))
    return Error{"baseline spline: expected 0 or " + std::to_string(kProxyMinBaselineSpline) +
                 ".." + std::to_string(kProxyMaxBaselineSpline) + " control points, found " +
                 std::to_string(to.baselineSpline)};
  if (options.cluster.mode == ClusterMode::Fixed && options.cluster.clusters < 1)
    return Error{"clusters: expected at least 1"};
  if (model.elements.empty()) return Error{"model '" + model.name + "' has no elements"};
  return Ok{};
}

ProxyTable makeProxyTableHeader(const Model& model, const ProxyPrecomputeOptions& options,
                                int rows) {
  const ProxyTraceOptions& to = options.trace;
  const size_t points = 6 * to.facePoints * to.facePoints, pairs = points * points;
  ProxyTable table;
  table.modelHash = modelGeometryHashString(model);
  table.generator = options.generator;
  table.created = isoTimestampUtc();
  table.facePoints = to.facePoints;
  table.controlPoints = to.controlPoints;
  table.steps = to.steps;
  table.tolerance = to.tolerance;
  table.elementCount = rows;
  table.degenerate.assign(static_cast<size_t>(rows) * 6, 0);
  table.affine.assign(rows, 0);
  table.baseline.assign(rows, 0);
  table.baselineMatrix.assign(static_cast<size_t>(rows) * 9, 0.0);
  table.baselineDegree = to.baselineDegree;
  table.baselineSplineSize = to.baselineSpline;
  if (to.baselineDegree > 0 || to.baselineSpline > 0)
    table.baselineDomain.assign(static_cast<size_t>(rows) * 6, 0.0);
  if (to.baselineDegree > 0)
    table.baselinePolynomial.assign(
        static_cast<size_t>(rows) * proxyPolynomialTerms(to.baselineDegree) * 3, 0.0);
  const size_t splinePoints =
      static_cast<size_t>(to.baselineSpline) * to.baselineSpline * to.baselineSpline;
  table.baselineSpline.assign(static_cast<size_t>(rows) * splinePoints * 3, 0.0);
  table.cluster.assign(static_cast<size_t>(rows) * pairs, kInvalidProxy);
  table.stats.assign(rows, {});
  table.stations.assign(rows, static_cast<uint8_t>(kProxyDefaultStations));
  return table;
}

std::vector<ElementProxies> traceProxyElements(const Model& model, int first, int count,
                                               const ProxyPrecomputeOptions& options) {
  XIRAY_CHECK(first >= 0 && count >= 0 &&
              static_cast<size_t>(first) + count <= model.elements.size());
  const int k = options.trace.facePoints;
  const size_t points = 6 * k * k, pairs = points * points;
  std::vector<ElementProxies> traced(count);
  ProgressBar bar("tracing " + std::to_string(static_cast<size_t>(count) * pairs) + " proxies",
                  count, options.progress);
  parallelFor(count, options.threads, [&](size_t i) {
    traced[i] = traceElementProxies(model.elements[first + i], options.trace);
    // An affine element's proxies all take the zero centroid: its control points are not
    // needed, and holding them would make memory grow with the whole model.
    if (traced[i].affine) std::vector<float>().swap(traced[i].control);
    bar.advance();
  });
  bar.finish();
  return traced;
}

DeviationVectors collectDeviationVectors(std::vector<ElementProxies>& traced, ProxyTable& table,
                                         ProxyPrecomputeReport& r) {
  const int rows = static_cast<int>(traced.size());
  XIRAY_CHECK(rows == table.elementCount);
  const size_t pairs = static_cast<size_t>(table.pointsPerElement()) * table.pointsPerElement();
  const size_t dim = static_cast<size_t>(table.interiorControlPoints()) * 3;
  DeviationVectors out;
  r.proxies = static_cast<size_t>(rows) * pairs;
  // Sized once, so that the copy never holds twice its size while it grows.
  size_t vectorCount = 0;
  for (const ElementProxies& ep : traced)
    if (!ep.affine)
      for (size_t q = 0; q < pairs; ++q) vectorCount += ep.valid[q] != 0;
  out.data.reserve(vectorCount * dim);
  out.owner.reserve(vectorCount);
  for (int i = 0; i < rows; ++i) {
    ElementProxies& ep = traced[i];
    for (int f = 0; f < 6; ++f) table.degenerate[i * 6 + f] = (ep.degenerateMask >> f) & 1u;
    table.affine[i] = ep.affine ? 1 : 0;
    table.baseline[i] = static_cast<uint8_t>(ep.baseline);
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 3; ++col)
        table.baselineMatrix[i * 9 + row * 3 + col] = ep.baselineMatrix(row, col);
    if (ep.baseline == ProxyBaseline::Polynomial || ep.baseline == ProxyBaseline::Spline) {
      const ProxyBaselinePolynomial& g = ep.baselinePolynomial;
      for (int d = 0; d < 3; ++d) {
        table.baselineDomain[i * 6 + d] = g.centre[d];
        table.baselineDomain[i * 6 + 3 + d] = g.halfWidth[d];
      }
      if (ep.baseline == ProxyBaseline::Polynomial) {
        XIRAY_CHECK(g.degree == table.baselineDegree);
        const size_t n = static_cast<size_t>(proxyPolynomialTerms(g.degree)) * 3;
        std::copy(g.coefficients.begin(), g.coefficients.begin() + n,
                  table.baselinePolynomial.begin() + i * n);
      } else {
        XIRAY_CHECK(g.splineSize == table.baselineSplineSize);
        std::copy(g.spline.begin(), g.spline.end(),
                  table.baselineSpline.begin() + i * g.spline.size());
      }
    }
    table.stats[i] = ep.stats;
    table.stations[i] = static_cast<uint8_t>(ep.stations);
    r.affineElements += ep.affine ? 1 : 0;
    r.extendedProxies += ep.extended;
    r.rejectedProxies += ep.rejected;
    r.droppedExtendedProxies += ep.extendedDropped;
    r.maxFitError = std::max(r.maxFitError, ep.stats.fitError);
    for (size_t q = 0; q < pairs; ++q) {
      if (!ep.valid[q]) continue;
      ++r.validProxies;
      if (ep.affine) continue;
      out.data.insert(out.data.end(), ep.control.begin() + q * dim,
                      ep.control.begin() + (q + 1) * dim);
      out.owner.push_back(static_cast<size_t>(i) * pairs + q);
    }
    std::vector<float>().swap(ep.control);  // copied: released element by element
  }
  r.clusteredVectors = out.owner.size();
  return out;
}

void applyClusterAssignment(const DeviationVectors& vectors,
                            const std::vector<uint32_t>& assignment,
                            const std::vector<float>& error, uint32_t offset, ProxyTable& table) {
  XIRAY_CHECK(assignment.size() == vectors.owner.size() && error.size() == assignment.size());
  const size_t pairs = static_cast<size_t>(table.pointsPerElement()) * table.pointsPerElement();
  for (size_t v = 0; v < vectors.owner.size(); ++v) {
    table.cluster[vectors.owner[v]] = assignment[v] + offset;
    auto& st = table.stats[vectors.owner[v] / pairs];
    st.clusterError = std::max(st.clusterError, static_cast<double>(error[v]));
  }
}

bool assignAffineProxies(const std::vector<ElementProxies>& traced, uint32_t zeroCentroid,
                         ProxyTable& table) {
  const size_t pairs = static_cast<size_t>(table.pointsPerElement()) * table.pointsPerElement();
  bool used = false;
  for (size_t i = 0; i < traced.size(); ++i) {
    if (!traced[i].affine) continue;
    for (size_t q = 0; q < pairs; ++q)
      if (traced[i].valid[q]) {
        table.cluster[i * pairs + q] = zeroCentroid;
        used = true;
      }
    table.stats[i].clusterError = traced[i].maxDeviation;
  }
  return used;
}

Result<ProxyTable> precomputeProxyTable(const Model& model, const ProxyPrecomputeOptions& options,
                                        ProxyPrecomputeReport* report) {
  if (auto s = checkProxyPrecomputeOptions(model, options); !s) return Error{s.error()};
  const ProxyTraceOptions& to = options.trace;
  const int e = static_cast<int>(model.elements.size());
  const int dim = (to.controlPoints - 2) * 3;

  ProxyTable table = makeProxyTableHeader(model, options, e);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ElementProxies> traced = traceProxyElements(model, 0, e, options);
  const auto t1 = std::chrono::steady_clock::now();

  ProxyPrecomputeReport r;
  const DeviationVectors vectors = collectDeviationVectors(traced, table, r);

  ClusterOptions co = options.cluster;
  co.tolerance = to.tolerance;
  co.threads = options.threads;
  ClusterOutcome clustered;
  {
    ProgressBar bar("clustering " + std::to_string(vectors.owner.size()) + " curves", 1,
                    options.progress);
    clustered = clusterDeviations(vectors.data, dim, co);
    bar.advance();
    bar.finish();
  }
  const auto t2 = std::chrono::steady_clock::now();

  table.centroids = std::move(clustered.centroids);
  applyClusterAssignment(vectors, clustered.assignment, clustered.error, 0, table);
  // Valid proxies of affine elements index an all-zero centroid (the runtime reads the affine
  // flag first; a reader that does not still gets δ ≡ 0).
  if (r.affineElements > 0 &&
      assignAffineProxies(traced, static_cast<uint32_t>(table.centroids.size() / dim), table))
    table.centroids.insert(table.centroids.end(), dim, 0.0f);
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
  std::snprintf(line, sizeof line, "%8s %6s %11s %8s %10s %10s %9s %9s %s\n", "element",
                "affine", "baseline", "stations", "fit err", "clust err", "invalid", "seconds",
                "degenerate faces");
  out += line;
  for (int e = 0; e < t.elementCount; ++e) {
    std::string faces;
    for (int f = 0; f < 6; ++f)
      if (t.degenerate[e * 6 + f]) {
        if (!faces.empty()) faces += ",";
        faces += std::to_string(f);
      }
    const auto& s = t.stats[e];
    std::snprintf(line, sizeof line, "%8d %6s %11s %8d %10.3g %10.3g %8.2f%% %9.3f %s\n", e + 1,
                  t.affine[e] ? "yes" : "no", toString(t.baselineOf(e)), t.stationsOf(e),
                  s.fitError, s.clusterError,
                  100.0 * s.invalidFraction, s.seconds, faces.empty() ? "-" : faces.c_str());
    out += line;
  }
  return out;
}

}  // namespace xiray
