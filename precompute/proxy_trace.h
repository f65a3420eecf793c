#pragma once
/// Proxy-ray shooting and fitting for one element (docs/design.md §7): every ordered pair of face
/// grid points is a chord, straight in world space, traced in ξ by Newton continuation in
/// double; its deviation from the element's baseline (core/proxy.h ProxyBaseline) is fitted
/// by least squares with C uniform Catmull-Rom control points. Every element tries the
/// ξ-chord, the polynomial and (by default, ProxyTraceOptions) the spline baseline,
/// curvilinear elements without a collapsed face also the affine coordinate baseline, and
/// each keeps the one with the smallest root-mean-square deviation.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/element.h"
#include "core/newton.h"
#include "core/proxy.h"

namespace xiray {

struct ProxyTraceOptions {
  int facePoints = 5;       ///< k: k×k points per face
  int controlPoints = 8;    ///< C: uniform Catmull-Rom control points, ends included
  /// M: uniform continuation steps along each chord. 32: the stations {m/M} ∪ {c/(C−1)} (39
  /// for C = 8) fit the same splines as 64 did (docs/benchmarks.md "Precompute cost").
  int steps = 32;
  double tolerance = 1e-3;  ///< ξ: elements whose |δ| stays below it are flagged affine
  /// A traced chord must end within this distance (ξ, max norm) of its exit point's ξ;
  /// otherwise Newton followed another preimage (collapsed edges) and the proxy is invalid.
  double endTolerance = 1e-6;
  /// A chord that leaves the element is traced again through the analytic continuation of
  /// the element's map, in the box [−s, 1 + s]³ with s = extensionSlack, and kept as an
  /// *extended* proxy: never a segment of its own, but a smooth neighbour in the blend of the
  /// segments next to it (without it, every segment near a concave face renormalises onto
  /// far neighbours or falls back). 0 = chords that leave the element are invalid.
  double extensionSlack = 0.5;
  /// A proxy whose spline misses its traced curve by more than this (ξ) is invalid; 0 = keep
  /// every traced proxy.
  double maxFitError = 0.01;
  /// Total degree of the polynomial baseline (core/proxy.h ProxyBaseline::Polynomial), tried
  /// on every element; 0 = only the ξ-chord and the affine coordinate baseline.
  int baselineDegree = 5;
  /// Control points per axis of the spline baseline (ProxyBaseline::Spline), tried on every
  /// element beside the polynomial; 0 = none.
  int baselineSpline = 10;
  /// ξ (largest component): each element gets the fewest run-time stations (core/proxy.h
  /// ProxyStations, 2 to kProxyMaxStations) whose Hermite interpolant stays this close to its proxies'
  /// curves b(t) + δ(t), or 0 (exact per sample) when none does (chooseStationCount).
  double stationTolerance = 2.5e-4;
};

/// The stations t at which a chord is traced: the M+1 uniform steps m/M and the C control
/// points c/(C−1), sorted, duplicates merged. Starts at 0, ends at 1.
std::vector<double> traceStations(int steps, int controlPoints);

/// Traces the chord from X(xiIn) to X(xiOut) at the given stations (stations[0] = 0) by
/// Newton continuation: predictor ξ + J⁺Δx from the previous station, then Newton to
/// |X(ξ) − x(t)| ≤ 1e-10·diameter, retried from the best of a 3³ grid if that fails.
/// Writes ξ(t) into xiAt[0..stations.size()). Returns false (invalid proxy) if any station is
/// not Inside the box [−xiSlack, 1 + xiSlack]³ or the chord does not end at xiOut. No
/// allocation.
bool traceChord(const Element& element, const Eigen::Vector3d& xiIn,
                const Eigen::Vector3d& xiOut, std::span<const double> stations,
                std::span<Eigen::Vector3d> xiAt, double endTolerance = 1e-6,
                double xiSlack = 1e-6);

/// All proxies of one element.
struct ElementProxies {
  uint8_t degenerateMask = 0;  ///< bit f: face f degenerate
  bool affine = false;
  ProxyBaseline baseline = ProxyBaseline::XiChord;
  Eigen::Matrix3d baselineMatrix = Eigen::Matrix3d::Zero();  ///< M (Coordinates only)
  ProxyBaselinePolynomial baselinePolynomial;  ///< G (Polynomial or Spline only)
  /// max |ξ − G(q(ξ))| over the element (Polynomial or Spline; proxyBaselinePolynomialResidual).
  double polynomialResidual = 0.0;
  /// Max |δ(t)| over valid proxies and stations (ξ units), for the chosen baseline.
  double maxDeviation = 0.0;
  /// RMS of |δ(t)| over valid proxies and stations under each baseline that was tried
  /// (0 for one that was not).
  double rmsDeviationXiChord = 0.0, rmsDeviationCoordinates = 0.0,
         rmsDeviationPolynomial = 0.0, rmsDeviationSpline = 0.0;
  /// [P·P] 1 = valid inside the element, 2 = valid extended (a chord that leaves it), 0 =
  /// invalid; index p_in·P + p_out.
  std::vector<uint8_t> valid;
  size_t rejected = 0;  ///< traced proxies made invalid by ProxyTraceOptions::maxFitError
  size_t extended = 0;  ///< valid proxies that leave the element (ProxyTraceOptions::extensionSlack)
  /// Proxies that leave the element made invalid because their δ exceeds twice the largest
  /// inside it (plus the tolerance): the baseline extrapolates there (traceElementProxies).
  size_t extendedDropped = 0;
  /// [P·P·(C−2)·3] interior control points δ(t_c), c = 1..C−2 (zero for invalid proxies).
  std::vector<float> control;
  ProxyElementStats stats;  ///< fitError, invalidFraction, seconds (clusterError later)
  /// Run-time stations per segment, 0 = exact per sample (chooseStationCount).
  int stations = 0;
};

/// The fewest stations (2 to kProxyMaxStations) whose Hermite interpolant (core/proxy.h
/// ProxyStations) stays within `tolerance` (ξ, largest component) of b(t) + δ(t) on a
/// deterministic sample of up to 512 of the element's valid proxies (33 points each), with
/// the element's own fitted δ (the table's clustered δ differs by the cluster error, which the
/// stations do not change), judged by the 99th percentile of the per-chord errors; 0 (exact
/// per sample) when no count is within tolerance. Needs `proxies` complete but for
/// `stations`.
int chooseStationCount(const Element& element, const ElementProxies& proxies, int facePoints,
                       int controlPoints, double tolerance);

/// Whether face `face` of `element` is degenerate (docs/design.md §2); one call, so the rule lives
/// in one place (core/faces.h).
bool proxyFaceDegenerate(const Element& element, int face);

/// Traces every proxy of the element. Only pairs p_in < p_out are traced; the reversed pair
/// takes the reversed control polygon, δ_ji(t) = δ_ij(1 − t). The baseline is chosen on an
/// even sample of about 1,024 of the traced chords (the rmsDeviation* of the baselines not
/// chosen are over that sample); the chosen one's statistics, the affine flag and the fits
/// are over every chord.
ElementProxies traceElementProxies(const Element& element, const ProxyTraceOptions& options);

}  // namespace xiray
