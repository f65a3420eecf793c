#include "precompute/proxy_trace.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "core/check.h"
#include "core/faces.h"
#include "precompute/proxy_baseline_fit.h"
#include "shaders/shared/proxy_math.h"

namespace xiray {

namespace {
/// ξ slack of "inside the element" for a traced station (traceChord's default box).
constexpr double kInsideSlack = 1e-6;
/// About this many chords per element decide its baseline (traceElementProxies pass 2).
constexpr size_t kBaselineSampleChords = 1024;
/// An extended chord whose max |δ| exceeds this many times the element's inside max |δ| (plus
/// the tolerance) is invalid (traceElementProxies).
constexpr double kExtendedDeviationFactor = 2.0;
}  // namespace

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
  // No polish: the residual tolerance (1e-10 of the diameter) is far below what the fit needs,
  // and a polish step that cannot improve on a converged point tries every halving of the
  // damped step (kNewtonHalvings evaluations) before it gives up: most of a station's cost.
  given.polishIterations = 0;
  given.xiSlack = xiSlack;
  NewtonOptions grid = given;
  grid.initialGuess = InitialGuess::BestOfGrid;

  xiAt[0] = xiIn;
  // The predictor ξ + J⁺Δx (predictXi) with the J that Newton left at the previous station.
  Eigen::Vector3d x;
  Eigen::Matrix3d jacobian;
  element.worldAndJacobian(xiIn, x, jacobian);
  for (size_t n = 1; n < stations.size(); ++n) {
    const Eigen::Vector3d target = xIn + stations[n] * dx;
    const Eigen::Vector3d guess =
        predictXi(jacobian, xiAt[n - 1], (stations[n] - stations[n - 1]) * dx);
    InverseResult r = inverseMap(element, target, given, guess);
    if (r.status != InverseStatus::Inside) r = inverseMap(element, target, grid);
    if (r.status != InverseStatus::Inside) return false;
    xiAt[n] = r.xi;
    jacobian = r.jacobian;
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
  // Least-squares fit of the interior control points to δ at every station: the spline's
  // value at station n is Σ_i basis(n, i)·P_i (the zero ends drop out), so the fit is one
  // fixed (C−2)×S matrix per element, applied to each traced curve.
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(s), interior);
  for (size_t n = 0; n < s; ++n) {
    int idx[4];
    double w[4];
    pm::catmullRomStencil(stations[n], c, idx[0], idx[1], idx[2], idx[3], w[0], w[1], w[2], w[3]);
    for (int j = 0; j < 4; ++j)
      if (idx[j] >= 1 && idx[j] <= c - 2) basis(static_cast<Eigen::Index>(n), idx[j] - 1) += w[j];
  }
  const Eigen::MatrixXd fitMatrix =
      (basis.transpose() * basis).ldlt().solve(basis.transpose());
  Eigen::MatrixXd deltaMatrix(static_cast<Eigen::Index>(s), 3);
  std::vector<Eigen::Vector3d> xiAt(s), delta(s), controlValues(c);
  std::vector<Eigen::Vector3d> pointXi(points), pointX(points);
  // Bit f: the point lies on degenerate face f (a collapsed edge of the faces around it).
  std::vector<uint8_t> onDegenerate(points, 0);
  for (int p = 0; p < points; ++p) {
    pointXi[p] = proxyPointXi(p, k);
    pointX[p] = element.worldFromXi(pointXi[p]);
    for (int f = 0; f < 6; ++f)
      if ((out.degenerateMask >> f & 1u) && pointXi[p][faceAxis(f)] == faceSide(f))
        onDegenerate[p] |= static_cast<uint8_t>(1u << f);
  }

  // Baselines to try: the ξ-chord, and for curvilinear elements the coordinate baseline too,
  // unless a face is collapsed: there the element touches the coordinates' own singular set
  // (the prolate axis μ = 0, the cylinder axis r = 0), where θ of a world point is undefined
  // and float and double would disagree on it.
  // The polynomial baseline takes q from the element's own coordinates at the chord's ends
  // and a closed form in between, so the collapsed face does not matter to it.
  const bool curvilinear =
      element.coordinates().type != CoordinateSystemType::RectangularCartesian &&
      out.degenerateMask == 0;
  std::vector<ProxyBaseline> kinds{ProxyBaseline::XiChord};
  if (curvilinear) kinds.push_back(ProxyBaseline::Coordinates);
  if (options.baselineDegree > 0) kinds.push_back(ProxyBaseline::Polynomial);
  if (options.baselineSpline > 0) kinds.push_back(ProxyBaseline::Spline);
  const int baselines = static_cast<int>(kinds.size());
  const Eigen::Matrix3d matrix =
      curvilinear ? proxyBaselineMatrix(element) : Eigen::Matrix3d::Zero().eval();
  ProxyBaselinePolynomial polynomial, spline;
  if (options.baselineDegree > 0)
    polynomial = fitProxyBaselinePolynomial(element, options.baselineDegree);
  if (options.baselineSpline > 0) spline = fitProxyBaselineSpline(element, options.baselineSpline);

  // Pass 1: trace every chord once (pIn < pOut), keeping ξ at its stations.
  struct Chord {
    int pIn, pOut;
    bool inside;
  };
  std::vector<Chord> chords;
  chords.reserve(pairs / 2);
  std::vector<Eigen::Vector3d> traces;
  traces.reserve(pairs / 2 * s);
  size_t invalid = 0;
  for (int pIn = 0; pIn < points; ++pIn) {
    const bool inDegenerate = out.degenerateMask & (1u << (pIn / (k * k)));
    for (int pOut = pIn; pOut < points; ++pOut) {
      const bool outDegenerate = out.degenerateMask & (1u << (pOut / (k * k)));
      const size_t forward = static_cast<size_t>(pIn) * points + pOut;
      const size_t backward = static_cast<size_t>(pOut) * points + pIn;
      const size_t copies = pIn == pOut ? 1 : 2;
      // A chord between two points of one collapsed face lies in its image (a line or a
      // point), where ξ along the collapse is undefined: no segment runs there.
      if (inDegenerate || outDegenerate || (onDegenerate[pIn] & onDegenerate[pOut])) {
        invalid += copies;
        continue;
      }
      if (pIn == pOut) {  // a point: δ ≡ 0
        out.valid[forward] = 1;
        continue;
      }
      const Eigen::Vector3d& a = pointXi[pIn];
      const Eigen::Vector3d& b = pointXi[pOut];
      // One trace in the extended box: a chord that stays in the element follows the same
      // continuation there (the box only stops clamping Newton at the faces), and one that
      // leaves it is an extended proxy without a second, failed trace first.
      bool inside;
      if (options.extensionSlack > 0.0) {
        if (!traceChord(element, a, b, stations, xiAt, options.endTolerance,
                        options.extensionSlack)) {
          invalid += copies;
          continue;
        }
        inside = std::all_of(xiAt.begin(), xiAt.begin() + static_cast<std::ptrdiff_t>(s),
                             [](const Eigen::Vector3d& xi) {
                               return (xi.array() >= -kInsideSlack).all() &&
                                      (xi.array() <= 1.0 + kInsideSlack).all();
                             });
      } else {
        inside = traceChord(element, a, b, stations, xiAt, options.endTolerance);
        if (!inside) {
          invalid += copies;
          continue;
        }
      }
      if (!inside) out.extended += copies;
      out.valid[forward] = out.valid[backward] = inside ? 1 : 2;
      chords.push_back({pIn, pOut, inside});
      traces.insert(traces.end(), xiAt.begin(), xiAt.begin() + static_cast<std::ptrdiff_t>(s));
    }
  }

  // δ of chord n under baseline `base` at every station; adds its statistics (chords inside
  // the element only: segments are, and an extended chord only ever serves as a blend
  // neighbour) to sumSquares/maxDeviation/stationCount.
  std::vector<double> sumSquares(baselines, 0.0), maxDeviation(baselines, 0.0);
  std::vector<size_t> stationCount(baselines, 0);
  auto deviation = [&](size_t n, int base) {
    const Chord& chord = chords[n];
    const Eigen::Vector3d& a = pointXi[chord.pIn];
    const Eigen::Vector3d& b = pointXi[chord.pOut];
    const ProxySegmentBaseline line = proxySegmentBaseline(
        kinds[base], matrix, kinds[base] == ProxyBaseline::Spline ? spline : polynomial, element,
        a, b, pointX[chord.pIn], pointX[chord.pOut]);
    const Eigen::Vector3d* xi = &traces[n * s];
    for (size_t m = 0; m < s; ++m) {
      const Eigen::Vector3d x =
          pointX[chord.pIn] + stations[m] * (pointX[chord.pOut] - pointX[chord.pIn]);
      delta[m] = xi[m] - proxyBaselineXi(line, stations[m], x);
    }
    // Zero at the ends, as the spline is: the end stations differ from the baselines' exact
    // ends only by the trace's end tolerance.
    delta[0].setZero();
    delta[s - 1].setZero();
    if (!chord.inside) return;
    for (size_t m = 0; m < s; ++m) {
      const double d = delta[m].norm();
      maxDeviation[base] = std::max(maxDeviation[base], d);
      sumSquares[base] += 2.0 * d * d;  // the chord and its reverse
    }
    stationCount[base] += 2 * s;
  };

  // Pass 2: the baseline. The smallest RMS deviation wins, judged on an even sample of the
  // chords (the choice needs no more, and every baseline evaluated on every chord was most of
  // the precompute); a baseline other than the ξ-chord must halve it, so that an element the
  // ξ-chord already serves exactly (affine) keeps the cheapest baseline.
  const size_t stride = std::max<size_t>(1, chords.size() / kBaselineSampleChords);
  for (int base = 0; base < baselines; ++base)
    for (size_t n = 0; n < chords.size(); n += stride) deviation(n, base);
  int chosen = 0;
  for (int base = 1; base < baselines; ++base)
    if (sumSquares[base] < (chosen == 0 ? 0.25 : 1.0) * sumSquares[chosen]) chosen = base;
  auto rmsOf = [&](int base) {
    return std::sqrt(sumSquares[base] / static_cast<double>(std::max<size_t>(stationCount[base], 1)));
  };
  auto recordRms = [&](int base) {
    const double rms = rmsOf(base);
    switch (kinds[base]) {
      case ProxyBaseline::XiChord: out.rmsDeviationXiChord = rms; break;
      case ProxyBaseline::Coordinates: out.rmsDeviationCoordinates = rms; break;
      case ProxyBaseline::Polynomial: out.rmsDeviationPolynomial = rms; break;
      case ProxyBaseline::Spline: out.rmsDeviationSpline = rms; break;
    }
  };
  for (int base = 0; base < baselines; ++base) recordRms(base);

  // Pass 3: every chord under the chosen baseline: its statistics over all chords, the fitted
  // control points and the fit error of every proxy.
  sumSquares[chosen] = maxDeviation[chosen] = 0.0;
  stationCount[chosen] = 0;
  std::vector<float> proxyFit(pairs, 0.0f);
  std::vector<double> extendedDeviation(chords.size(), 0.0);  // max |δ| of extended chords
  for (size_t n = 0; n < chords.size(); ++n) {
    deviation(n, chosen);
    if (!chords[n].inside)
      for (size_t m = 0; m < s; ++m)
        extendedDeviation[n] = std::max(extendedDeviation[n], delta[m].norm());
    for (size_t m = 0; m < s; ++m) deltaMatrix.row(static_cast<Eigen::Index>(m)) = delta[m];
    const Eigen::MatrixXd fitted = fitMatrix * deltaMatrix;
    controlValues[0].setZero();
    controlValues[c - 1].setZero();
    for (int i = 0; i < interior; ++i) controlValues[i + 1] = fitted.row(i).transpose();
    double proxyFitError = 0.0;
    for (size_t m = 0; m < s; ++m) {
      const Eigen::Vector3d fit = catmullRom(controlValues.data(), c, stations[m]);
      proxyFitError = std::max(proxyFitError, (fit - delta[m]).norm());
    }
    const size_t forward = static_cast<size_t>(chords[n].pIn) * points + chords[n].pOut;
    const size_t backward = static_cast<size_t>(chords[n].pOut) * points + chords[n].pIn;
    proxyFit[forward] = proxyFit[backward] = static_cast<float>(proxyFitError);
    float* fw = &out.control[forward * interior * 3];
    float* bw = &out.control[backward * interior * 3];
    for (int i = 0; i < interior; ++i)
      for (int d = 0; d < 3; ++d) {
        const float v = static_cast<float>(controlValues[i + 1][d]);
        fw[i * 3 + d] = v;
        bw[(interior - 1 - i) * 3 + d] = v;
      }
  }
  recordRms(chosen);  // now over every chord
  out.baseline = kinds[chosen];
  if (out.baseline == ProxyBaseline::Coordinates) out.baselineMatrix = matrix;
  if (out.baseline == ProxyBaseline::Polynomial || out.baseline == ProxyBaseline::Spline) {
    out.baselinePolynomial = out.baseline == ProxyBaseline::Spline ? spline : polynomial;
    out.polynomialResidual = proxyBaselinePolynomialResidual(element, out.baselinePolynomial);
  }
  // A proxy whose spline misses its own traced curve by more than maxFitError (a chord that
  // sweeps round a collapsed edge, where ξ changes by O(1) over a short stretch) would put that
  // error into every blend it joins: it is invalid, and the segments it would serve fall back.
  double fitError = 0.0;
  for (size_t q = 0; q < pairs; ++q) {
    if (!out.valid[q]) continue;
    if (options.maxFitError > 0.0 && proxyFit[q] > options.maxFitError) {
      out.valid[q] = 0;
      ++out.rejected;
      ++invalid;
      continue;
    }
    fitError = std::max(fitError, static_cast<double>(proxyFit[q]));
  }
  // An extended chord whose δ is far larger than any inside the element is measured against
  // the baseline where it extrapolates (a fitted G beyond the element: in the cavity of a
  // heart, beyond its endocardium); blended into the segments next to a concave face it would
  // move them by that error, where the baseline alone is exact. It is invalid: those segments
  // renormalise onto the inside proxies, or fall back.
  const double extendedLimit =
      kExtendedDeviationFactor * maxDeviation[chosen] + options.tolerance;
  for (size_t n = 0; n < chords.size(); ++n) {
    if (chords[n].inside || extendedDeviation[n] <= extendedLimit) continue;
    const size_t forward = static_cast<size_t>(chords[n].pIn) * points + chords[n].pOut;
    const size_t backward = static_cast<size_t>(chords[n].pOut) * points + chords[n].pIn;
    if (!out.valid[forward]) continue;  // already rejected by its fit
    out.valid[forward] = out.valid[backward] = 0;
    out.extended -= 2;
    out.extendedDropped += 2;
    invalid += 2;
  }
  out.maxDeviation = maxDeviation[chosen];
  out.affine = maxDeviation[chosen] < options.tolerance;
  out.stats.fitError = fitError;
  out.stats.invalidFraction = static_cast<double>(invalid) / static_cast<double>(pairs);
  out.stations = chooseStationCount(element, out, k, c, options.stationTolerance);
  out.stats.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

int chooseStationCount(const Element& element, const ElementProxies& proxies, int facePoints,
                       int controlPoints, double tolerance) {
  const int points = 6 * facePoints * facePoints, interior = controlPoints - 2;
  const size_t pairs = static_cast<size_t>(points) * points;
  const size_t stride = std::max<size_t>(1, pairs / 512);
  // Per count, every sampled chord's largest error.
  std::array<std::vector<double>, kProxyMaxStations + 1> errors;
  for (size_t q = 0; q < pairs; q += stride) {
    // Extended proxies (2: chords that leave the element) are never a segment of their own.
    if (proxies.valid[q] != 1) continue;
    const int pIn = static_cast<int>(q / points), pOut = static_cast<int>(q % points);
    if (pIn == pOut) continue;
    ProxyCurve curve;
    curve.kind = proxies.affine ? ProxyCurveKind::Affine : ProxyCurveKind::Curve;
    curve.controlPoints = controlPoints;
    curve.validWeight = 1.0;
    for (Eigen::Vector3d& v : curve.control) v.setZero();
    for (int i = 0; i < interior; ++i)
      for (int d = 0; d < 3; ++d)
        curve.control[i + 1][d] = proxies.control[(q * interior + i) * 3 + d];
    const Eigen::Vector3d xiIn = proxyPointXi(pIn, facePoints);
    const Eigen::Vector3d xiOut = proxyPointXi(pOut, facePoints);
    const Eigen::Vector3d xIn = element.worldFromXi(xiIn), xOut = element.worldFromXi(xiOut);
    const ProxySegmentBaseline baseline =
        proxySegmentBaseline(proxies.baseline, proxies.baselineMatrix, proxies.baselinePolynomial,
                             element, xiIn, xiOut, xIn, xOut);
    std::array<Eigen::Vector3d, 33> exact;
    for (int i = 0; i < 33; ++i) {
      const double t = i / 32.0;
      exact[i] = proxyXi(curve, baseline, t, xIn + t * (xOut - xIn));
    }
    for (int count = 2; count <= kProxyMaxStations; ++count) {
      const ProxyStations st = proxyStations(curve, baseline, count, xIn, xOut);
      double worst = 0.0;
      for (int i = 0; i < 33; ++i) {
        const Eigen::Vector3d miss = st.at(i / 32.0) - exact[i];
        // A derivative that is not finite (a station on the coordinates' axis) fails the count.
        worst = miss.allFinite() ? std::max(worst, miss.cwiseAbs().maxCoeff())
                                 : std::numeric_limits<double>::infinity();
      }
      errors[count].push_back(worst);
    }
  }
  if (errors[2].empty()) return 0;
  // The 99th percentile, not the maximum: a chord from a point on a collapsed edge (the
  // apex of a prolate heart, where the baseline's θ is undefined) misses any spline by O(1)
  // at its first sample, and one such chord must not cost every segment of the element.
  for (int count = 2; count <= kProxyMaxStations; ++count) {
    std::vector<double>& e = errors[count];
    const size_t rank = std::min(e.size() - 1, static_cast<size_t>(0.99 * double(e.size())));
    std::nth_element(e.begin(), e.begin() + rank, e.end());
    if (e[rank] <= tolerance) return count;
  }
  return 0;
}

}  // namespace xiray
