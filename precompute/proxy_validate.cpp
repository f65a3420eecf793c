#include "precompute/proxy_validate.h"

#include <algorithm>
#include <random>

#include "core/parallel.h"
#include "core/progress.h"
#include "precompute/proxy_trace.h"

namespace xiray {

void LookupErrors::merge(const LookupErrors& o) {
  const size_t total = samples + o.samples;
  if (total > 0) {
    meanXi = (meanXi * samples + o.meanXi * o.samples) / total;
    meanWorld = (meanWorld * samples + o.meanWorld * o.samples) / total;
  }
  segments += o.segments;
  fallbacks += o.fallbacks;
  samples = total;
  maxXi = std::max(maxXi, o.maxXi);
  maxWorld = std::max(maxWorld, o.maxWorld);
  maxWorldRelative = std::max(maxWorldRelative, o.maxWorldRelative);
  segmentMaxXi.insert(segmentMaxXi.end(), o.segmentMaxXi.begin(), o.segmentMaxXi.end());
}

double LookupErrors::segmentQuantile(double q) const {
  if (segmentMaxXi.empty()) return 0.0;
  std::vector<float> sorted = segmentMaxXi;
  const size_t i = std::min(sorted.size() - 1, static_cast<size_t>(q * (sorted.size() - 1) + 0.5));
  std::nth_element(sorted.begin(), sorted.begin() + i, sorted.end());
  return sorted[i];
}

double LookupErrors::fractionWithin(double bound) const {
  if (segmentMaxXi.empty()) return 0.0;
  size_t n = 0;
  for (float e : segmentMaxXi) n += e <= bound;
  return static_cast<double>(n) / segmentMaxXi.size();
}

namespace {

void compare(const Element& element, const ProxyTable& table, int e, int faceIn,
             const Eigen::Vector2d& uvIn, int faceOut, const Eigen::Vector2d& uvOut,
             ProxyLookupMode mode, const std::vector<double>& stations,
             const std::vector<Eigen::Vector3d>& traced, LookupErrors& errors) {
  ++errors.segments;
  const ProxyCurve curve = lookupProxyCurve(table, e, faceIn, uvIn, faceOut, uvOut, mode);
  if (curve.kind == ProxyCurveKind::Fallback) {
    ++errors.fallbacks;
    return;
  }
  const Eigen::Vector3d xiIn = traced.front(), xiOut = traced.back();
  const Eigen::Vector3d xIn = element.worldFromXi(xiIn), xOut = element.worldFromXi(xiOut);
  const ProxySegmentBaseline baseline =
      proxySegmentBaseline(table, e, element, xiIn, xiOut, xIn, xOut);
  double sumXi = 0.0, sumWorld = 0.0, segmentMax = 0.0, worldMax = 0.0;
  for (size_t s = 0; s < stations.size(); ++s) {
    const Eigen::Vector3d x = xIn + stations[s] * (xOut - xIn);
    const Eigen::Vector3d xi = proxyXi(curve, baseline, stations[s], x);
    const double dXi = (xi - traced[s]).norm();
    const double dWorld = (element.worldFromXi(xi) - x).norm();
    sumXi += dXi;
    sumWorld += dWorld;
    segmentMax = std::max(segmentMax, dXi);
    worldMax = std::max(worldMax, dWorld);
  }
  const size_t n = stations.size();
  errors.meanXi = (errors.meanXi * errors.samples + sumXi) / (errors.samples + n);
  errors.meanWorld = (errors.meanWorld * errors.samples + sumWorld) / (errors.samples + n);
  errors.samples += n;
  errors.maxXi = std::max(errors.maxXi, segmentMax);
  errors.maxWorld = std::max(errors.maxWorld, worldMax);
  errors.maxWorldRelative = std::max(errors.maxWorldRelative, worldMax / element.diameter());
  errors.segmentMaxXi.push_back(static_cast<float>(segmentMax));
}

}  // namespace

ValidationReport validateProxyTable(const Model& model, const ProxyTable& table,
                                    const ValidationOptions& options) {
  XIRAY_CHECK(static_cast<int>(model.elements.size()) == table.elementCount);
  ValidationReport report;
  report.elements.resize(table.elementCount);
  const std::vector<double> stations = traceStations(table.steps, table.controlPoints);
  ProgressBar bar("validating", table.elementCount, options.progress);
  parallelFor(table.elementCount, options.threads, [&](size_t ei) {
    const int e = static_cast<int>(ei);
    const Element& element = model.elements[e];
    ElementValidation& v = report.elements[e];
    v.element = e;
    std::vector<int> faces;
    for (int f = 0; f < 6; ++f)
      if (!table.degenerate[e * 6 + f]) faces.push_back(f);
    if (faces.empty()) return;
    std::mt19937_64 rng(options.seed * 0x9e3779b97f4a7c15ull + e);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<size_t> pick(0, faces.size() - 1);
    std::vector<Eigen::Vector3d> traced(stations.size());
    int done = 0;
    const size_t maxDraws =
        static_cast<size_t>(options.pairsPerElement) * options.maxTriesPerPair;
    while (done < options.pairsPerElement && v.drawn < maxDraws) {
      ++v.drawn;
      const int fIn = faces[pick(rng)], fOut = faces[pick(rng)];
      const Eigen::Vector2d uvIn{unit(rng), unit(rng)}, uvOut{unit(rng), unit(rng)};
      const Eigen::Vector3d a = faceXi(fIn, uvIn[0], uvIn[1]), b = faceXi(fOut, uvOut[0], uvOut[1]);
      if (!traceChord(element, a, b, stations, traced)) continue;
      ++done;
      compare(element, table, e, fIn, uvIn, fOut, uvOut, ProxyLookupMode::Blend, stations,
              traced, v.blend);
      compare(element, table, e, fIn, uvIn, fOut, uvOut, ProxyLookupMode::Nearest, stations,
              traced, v.nearest);
    }
    bar.advance();
  });
  bar.finish();
  for (const auto& v : report.elements) {
    report.blend.merge(v.blend);
    report.nearest.merge(v.nearest);
  }
  return report;
}

}  // namespace xiray
