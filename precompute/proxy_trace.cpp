#include "precompute/proxy_trace.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/check.h"
#include "core/faces.h"

namespace xiray {

std::vector<double> traceStations(int steps, int controlPoints) {
  XIRAY_CHECK(steps >= 1 && controlPoints >= 2);
  std::vector<double> t;
  for (int m = 0; m <= steps; ++m) t.push_back(static_cast<double>(m) / steps);
  for (int c = 0; c < controlPoints; ++c) t.push_back(static_cast<double>(c) / (controlPoints - 1));
  std::sort(t.begin(), t.end());
  std::vector<double> merged;
  for (double v : t)
    if (merged.empty() || v - merged.back() > 1e-12) merged.push_back(v);
  merged.front() = 0.0;
  merged.back() = 1.0;
  return merged;
}

bool traceChord(const Element& element, const Eigen::Vector3d& xiIn,
                const Eigen::Vector3d& xiOut, std::span<const double> stations,
                std::span<Eigen::Vector3d> xiAt, double endTolerance, double xiSlack) {
  XIRAY_CHECK(stations.size() >= 2 && xiAt.size() >= stations.size());
  const Eigen::Vector3d xIn = element.worldFromXi(xiIn);
  const Eigen::Vector3d xOut = element.worldFromXi(xiOut);
  const Eigen::Vector3d dx = xOut - xIn;
  NewtonOptions given;
  given.initialGuess = InitialGuess::Given;
  given.polishIterations = 1;
  given.xiSlack = xiSlack;
  NewtonOptions grid = given;
  grid.initialGuess = InitialGuess::BestOfGrid;

  xiAt[0] = xiIn;
  for (size_t n = 1; n < stations.size(); ++n) {
    const Eigen::Vector3d target = xIn + stations[n] * dx;
    const Eigen::Vector3d guess =
        predictXi(element, xiAt[n - 1], (stations[n] - stations[n - 1]) * dx);
    InverseResult r = inverseMap(element, target, given, guess);
    if (r.status != InverseStatus::Inside) r = inverseMap(element, target, grid);
    if (r.status != InverseStatus::Inside) return false;
    xiAt[n] = r.xi;
  }
  return (xiAt[stations.size() - 1] - xiOut).cwiseAbs().maxCoeff() <= endTolerance;
}

bool proxyFaceDegenerate(const Element& element, int face) {
  return isDegenerateFace(element, face);
}

ElementProxies traceElementProxies(const Element& element, const ProxyTraceOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int k = options.facePoints, c = options.controlPoints;
  XIRAY_CHECK(k >= 2 && c >= 3 && c <= kMaxControlPoints && options.steps >= 1);
  const int points = 6 * k * k, interior = c - 2;
  const size_t pairs = static_cast<size_t>(points) * points;

  ElementProxies out;
  for (int f = 0; f < 6; ++f)
    if (proxyFaceDegenerate(element, f)) out.degenerateMask |= static_cast<uint8_t>(1u << f);
  out.valid.assign(pairs, 0);
  out.control.assign(pairs * interior * 3, 0.0f);

  const std::vector<double> stations = traceStations(options.steps, c);
  const size_t s = stations.size();
  // Station index of each control point c/(C−1).
  std::vector<size_t> controlStation(c);
  for (int i = 0; i < c; ++i) {
    const double t = static_cast<double>(i) / (c - 1);
    size_t best = 0;
    for (size_t n = 0; n < s; ++n)
      if (std::abs(stations[n] - t) < std::abs(stations[best] - t)) best = n;
    controlStation[i] = best;
  }
  std::vector<Eigen::Vector3d> xiAt(s), delta(s), controlValues(c);
  std::vector<Eigen::Vector3d> pointXi(points), pointX(points);
  for (int p = 0; p < points; ++p) {
    pointXi[p] = proxyPointXi(p, k);
    pointX[p] = element.worldFromXi(pointXi[p]);
  }

  // Baselines to try: the ξ-chord, and for curvilinear elements the coordinate baseline too,
  // unless a face is collapsed: there the element touches the coordinates' own singular set
  // (the prolate axis μ = 0, the cylinder axis r = 0), where θ of a world point is undefined
  // and float and double would disagree on it.
  const bool curvilinear =
      element.coordinates().type != CoordinateSystemType::RectangularCartesian &&
      out.degenerateMask == 0;
  const int baselines = curvilinear ? 2 : 1;
  const Eigen::Matrix3d matrix =
      curvilinear ? proxyBaselineMatrix(element) : Eigen::Matrix3d::Zero().eval();
  std::vector<float> coordinateControl;
  // Spline fit error of every proxy under each baseline (for the rejection below).
  std::vector<float> proxyFit[2];
  for (int base = 0; base < baselines; ++base) proxyFit[base].assign(pairs, 0.0f);
  if (curvilinear) coordinateControl.assign(pairs * interior * 3, 0.0f);
  double sumSquares[2] = {0.0, 0.0}, maxDeviation[2] = {0.0, 0.0};
  size_t stationCount = 0;

  size_t invalid = 0;
  for (int pIn = 0; pIn < points; ++pIn) {
    const bool inDegenerate = out.degenerateMask & (1u << (pIn / (k * k)));
    for (int pOut = pIn; pOut < points; ++pOut) {
      const bool outDegenerate = out.degenerateMask & (1u << (pOut / (k * k)));
      const size_t forward = static_cast<size_t>(pIn) * points + pOut;
      const size_t backward = static_cast<size_t>(pOut) * points + pIn;
      const size_t copies = pIn == pOut ? 1 : 2;
      if (inDegenerate || outDegenerate) {
        invalid += copies;
        continue;
      }
      if (pIn == pOut) {  // a point: δ ≡ 0
        out.valid[forward] = 1;
        continue;
      }
      const Eigen::Vector3d& a = pointXi[pIn];
      const Eigen::Vector3d& b = pointXi[pOut];
      if (!traceChord(element, a, b, stations, xiAt, options.endTolerance)) {
        if (options.extensionSlack <= 0.0 ||
            !traceChord(element, a, b, stations, xiAt, options.endTolerance,
                        options.extensionSlack)) {
          invalid += copies;
          continue;
        }
        out.extended += copies;
      }
      out.valid[forward] = out.valid[backward] = 1;
      stationCount += copies * s;
      for (int base = 0; base < baselines; ++base) {
        const ProxySegmentBaseline line = proxySegmentBaseline(
            static_cast<ProxyBaseline>(base), matrix, element, a, b, pointX[pIn], pointX[pOut]);
        for (size_t n = 0; n < s; ++n) {
          const Eigen::Vector3d x = pointX[pIn] + stations[n] * (pointX[pOut] - pointX[pIn]);
          delta[n] = xiAt[n] - proxyBaselineXi(line, stations[n], x);
        }
        for (int i = 0; i < c; ++i) controlValues[i] = delta[controlStation[i]];
        controlValues[0].setZero();
        controlValues[c - 1].setZero();
        double proxyFitError = 0.0;
        for (size_t n = 0; n < s; ++n) {
          const double d = delta[n].norm();
          maxDeviation[base] = std::max(maxDeviation[base], d);
          sumSquares[base] += copies * d * d;
          const Eigen::Vector3d fit = catmullRom(controlValues.data(), c, stations[n]);
          proxyFitError = std::max(proxyFitError, (fit - delta[n]).norm());
        }
        proxyFit[base][forward] = proxyFit[base][backward] = static_cast<float>(proxyFitError);
        float* control = base == 0 ? out.control.data() : coordinateControl.data();
        float* fw = &control[forward * interior * 3];
        float* bw = &control[backward * interior * 3];
        for (int i = 0; i < interior; ++i)
          for (int d = 0; d < 3; ++d) {
            const float v = static_cast<float>(controlValues[i + 1][d]);
            fw[i * 3 + d] = v;
            bw[(interior - 1 - i) * 3 + d] = v;
          }
      }
    }
  }
  const double count = static_cast<double>(std::max<size_t>(stationCount, 1));
  out.rmsDeviationXiChord = std::sqrt(sumSquares[0] / count);
  out.rmsDeviationCoordinates =
      curvilinear ? std::sqrt(sumSquares[1] / count) : out.rmsDeviationXiChord;
  int chosen = 0;
  if (curvilinear && sumSquares[1] < sumSquares[0]) {
    chosen = 1;
    out.baseline = ProxyBaseline::Coordinates;
    out.baselineMatrix = matrix;
    out.control = std::move(coordinateControl);
  }
  // A proxy whose spline misses its own traced curve by more than maxFitError (a chord that
  // sweeps round a collapsed edge, where ξ changes by O(1) over a short stretch) would put that
  // error into every blend it joins: it is invalid, and the segments it would serve fall back.
  double fitError = 0.0;
  for (size_t q = 0; q < pairs; ++q) {
    if (!out.valid[q]) continue;
    if (options.maxFitError > 0.0 && proxyFit[chosen][q] > options.maxFitError) {
      out.valid[q] = 0;
      ++out.rejected;
      ++invalid;
      continue;
    }
    fitError = std::max(fitError, static_cast<double>(proxyFit[chosen][q]));
  }
  out.maxDeviation = maxDeviation[chosen];
  out.affine = maxDeviation[chosen] < options.tolerance;
  out.stats.fitError = fitError;
  out.stats.invalidFraction = static_cast<double>(invalid) / static_cast<double>(pairs);
  out.stats.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace xiray
