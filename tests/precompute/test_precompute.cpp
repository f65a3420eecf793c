// Proxy-ray precompute (docs/design.md §7): tracing, fitting, reversal, affine detection,
// degenerate faces and clustering (repeatability and station counts:
// test_precompute_repeatable.cpp).
#include <catch2/catch.hpp>

#include <filesystem>
#include <numbers>
#include <random>

#include "core/faces.h"
#include "core/proxy.h"
#include "precompute/proxy_baseline_fit.h"
#include "precompute/proxy_cluster.h"
#include "precompute/proxy_precompute.h"
#include "precompute/proxy_trace.h"
#include "precompute/proxy_validate.h"
#include "core/builtin.h"
#include "tests/core/geometry_models.h"
#include "tests/core/test_elements.h"
#include "tests/precompute/precompute_test_elements.h"

using namespace xiray;

using test::parallelepiped;
using test::smallOptions;
using test::trilinear;

namespace {
/// Element 6 of the heart alone: its endocardial face is concave, so chords between its points
/// cross the cavity and leave the element.
Model heartElement6(const Model& heart) {
  Model m;
  m.name = "heart element 6";
  m.elements.push_back(heart.elements[6]);
  return m;
}
}  // namespace

TEST_CASE("Trace stations hold the uniform steps and the control points", "[precompute]") {
  const std::vector<double> s = traceStations(64, 8);
  CHECK(s.front() == 0.0);
  CHECK(s.back() == 1.0);
  CHECK(s.size() == 65 + 6);  // c/7 for c = 1..6 are not multiples of 1/64
  for (size_t i = 1; i < s.size(); ++i) CHECK(s[i] > s[i - 1]);
  CHECK(traceStations(14, 8).size() == 15);  // every c/7 is a multiple of 1/14
}

TEST_CASE("The deviation of an affine element is zero and it is flagged affine", "[precompute]") {
  const Element e = parallelepiped();
  const ElementProxies ep = traceElementProxies(e, smallOptions());
  CHECK(ep.degenerateMask == 0);
  CHECK(ep.stats.invalidFraction == 0.0);
  CHECK(ep.maxDeviation <= 1e-12);
  CHECK(ep.affine);
  for (float v : ep.control) CHECK(std::abs(v) <= 1e-12f);

  std::mt19937 rng(5);
  Model m;
  m.name = "affine";
  m.elements = {e, test::distortedTricubic(rng, 0.1)};
  ProxyPrecomputeOptions o;
  o.trace = smallOptions();
  o.progress = false;
  o.threads = 2;
  ProxyPrecomputeReport r;
  auto t = precomputeProxyTable(m, o, &r);
  REQUIRE(t.ok());
  CHECK(t->affine[0] == 1);
  CHECK(t->affine[1] == 0);
  CHECK(r.affineElements == 1);
  // Valid proxies of the affine element index an all-zero centroid.
  const int p = t->pointsPerElement();
  for (int a = 0; a < p; ++a)
    for (int b = 0; b < p; ++b) {
      const uint32_t id = t->clusterOf(0, a, b);
      REQUIRE(id != kInvalidProxy);
      for (int i = 0; i < t->interiorControlPoints(); ++i)
        CHECK(t->centroidPoint(id, i).norm() == 0.0);
    }
}

TEST_CASE("Traced chords satisfy X(xi(t)) = chord(t) on a curved element", "[precompute]") {
  std::mt19937 rng(21);
  const Element e = test::distortedTricubic(rng, 0.1);
  const std::vector<double> stations = traceStations(64, 8);
  std::vector<Eigen::Vector3d> xi(stations.size());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int traced = 0;
  double worst = 0.0, curvature = 0.0;
  for (int n = 0; n < 60; ++n) {
    const int fIn = n % 6, fOut = (n + 1 + n / 6) % 6;
    const Eigen::Vector3d a = faceXi(fIn, unit(rng), unit(rng));
    const Eigen::Vector3d b = faceXi(fOut, unit(rng), unit(rng));
    if (!traceChord(e, a, b, stations, xi)) continue;
    ++traced;
    const Eigen::Vector3d xa = e.worldFromXi(a), xb = e.worldFromXi(b);
    CHECK(xi.front() == a);
    CHECK((xi.back() - b).cwiseAbs().maxCoeff() <= 1e-6);
    for (size_t s = 0; s < stations.size(); ++s) {
      const Eigen::Vector3d chord = xa + stations[s] * (xb - xa);
      worst = std::max(worst, (e.worldFromXi(xi[s]) - chord).norm());
      curvature = std::max(curvature, (xi[s] - (a + stations[s] * (b - a))).norm());
    }
  }
  CAPTURE(traced, worst, curvature, e.diameter());
  CHECK(traced >= 40);
  CHECK(worst <= 1e-10 * e.diameter());  // traceChord's contract (no polish step)
  CHECK(curvature >= 1e-2);  // the element really bends the chords
}

TEST_CASE("Reversed pairs give the reversed curve", "[precompute]") {
  std::mt19937 rng(8);
  const Element e = test::distortedTricubic(rng, 0.1);
  const ProxyTraceOptions o = smallOptions();
  const ElementProxies ep = traceElementProxies(e, o);
  const int p = 6 * o.facePoints * o.facePoints, interior = o.controlPoints - 2;
  const std::vector<double> stations = traceStations(o.steps, o.controlPoints);
  std::vector<Eigen::Vector3d> xi(stations.size());
  int checked = 0;
  for (int a = 0; a < p; a += 5)
    for (int b = 0; b < p; b += 7) {
      if (a == b) continue;
      const size_t ab = static_cast<size_t>(a) * p + b, ba = static_cast<size_t>(b) * p + a;
      REQUIRE(ep.valid[ab] == ep.valid[ba]);
      if (!ep.valid[ab]) continue;
      // Stored: reversed polygons.
      for (int i = 0; i < interior; ++i)
        for (int d = 0; d < 3; ++d)
          CHECK(ep.control[(ab * interior + i) * 3 + d] ==
                ep.control[(ba * interior + interior - 1 - i) * 3 + d]);
      // Traced independently in the other direction: δ_ba(t) = δ_ab(1 − t).
      const Eigen::Vector3d xa = proxyPointXi(a, o.facePoints), xb = proxyPointXi(b, o.facePoints);
      // (Extended proxies leave the element: trace them in the same continued box.)
      REQUIRE(traceChord(e, xb, xa, stations, xi, o.endTolerance, o.extensionSlack));
      // The stored spline of δ_ab, read at 1 − t, is the traced δ_ba(t) up to the fit error
      // (a least-squares fit, so not exact at the control points).
      std::vector<Eigen::Vector3d> polygon(o.controlPoints, Eigen::Vector3d::Zero());
      for (int i = 0; i < interior; ++i)
        for (int d = 0; d < 3; ++d) polygon[i + 1][d] = ep.control[(ab * interior + i) * 3 + d];
      double worst = 0.0, size = 0.0;
      for (size_t s = 0; s < stations.size(); ++s) {
        const double t = stations[s];
        const Eigen::Vector3d deltaBa = xi[s] - (xb + t * (xa - xb));
        worst = std::max(worst,
                         (deltaBa - catmullRom(polygon.data(), o.controlPoints, 1.0 - t)).norm());
        size = std::max(size, deltaBa.norm());
      }
      CAPTURE(a, b, worst, size, ep.stats.fitError);
      CHECK(worst <= ep.stats.fitError + 1e-6);  // float storage of δ_ab
      ++checked;
    }
  CHECK(checked >= 25);
}

TEST_CASE("Proxies ending on a degenerate face are invalid", "[precompute]") {
  // A wedge: face 0 (ξ1 = 0) collapsed onto an edge.
  std::array<Eigen::Vector3d, 8> corners;
  for (int n = 0; n < 8; ++n)
    corners[n] = {static_cast<double>(n & 1), static_cast<double>((n >> 1) & 1),
                  static_cast<double>((n >> 2) & 1)};
  corners[2] = corners[0];  // (0,1,0) → (0,0,0)
  corners[6] = corners[4];  // (0,1,1) → (0,0,1)
  const Element e = trilinear(corners);
  REQUIRE(isDegenerateFace(e, 0));
  const ProxyTraceOptions o = smallOptions();
  const ElementProxies ep = traceElementProxies(e, o);
  CHECK(ep.degenerateMask == 1);
  const int kk = o.facePoints * o.facePoints, p = 6 * kk;
  for (int a = 0; a < kk; ++a)
    for (int b = 0; b < p; ++b) {
      CHECK(ep.valid[static_cast<size_t>(a) * p + b] == 0);
      CHECK(ep.valid[static_cast<size_t>(b) * p + a] == 0);
    }
  CHECK(ep.stats.invalidFraction >= 1.0 - (5.0 / 6.0) * (5.0 / 6.0) - 1e-12);
  CHECK(ep.stats.invalidFraction < 0.6);
}

TEST_CASE("Spline fit and clustering errors stay within the tolerance", "[precompute]") {
  std::mt19937 rng(13);
  Model m;
  m.name = "curved";
  for (int n = 0; n < 3; ++n) m.elements.push_back(test::distortedTricubic(rng, 0.08));
  ProxyPrecomputeOptions o;
  o.trace = smallOptions();
  o.progress = false;
  o.threads = 2;
  ProxyPrecomputeReport r;
  auto t = precomputeProxyTable(m, o, &r);
  REQUIRE(t.ok());
  CAPTURE(r.maxFitError, r.maxClusterError, r.clusters, r.treeClusters, r.exactClusters,
          r.validProxies, r.clusteredVectors);
  CHECK(r.affineElements == 0);
  CHECK(r.maxFitError > 0.0);
  CHECK(r.maxFitError < 5e-3);
  CHECK(r.rmsClusterError <= 1e-3);
  CHECK(r.rmsClusterError > 0.0);
  CHECK(r.maxClusterError >= r.rmsClusterError);
  CHECK(r.clusters < r.clusteredVectors / 2);  // clustering compresses

  // Max criterion: every curve within the tolerance.
  o.cluster.criterion = ClusterCriterion::Max;
  auto strict = precomputeProxyTable(m, o, &r);
  REQUIRE(strict.ok());
  CHECK(r.maxClusterError <= 1e-3);
  o.cluster.criterion = ClusterCriterion::Rms;
  CHECK(t->modelHash.rfind("fnv1a64:", 0) == 0);

  // Unclustered: exact.
  o.cluster.mode = ClusterMode::None;
  auto exact = precomputeProxyTable(m, o, &r);
  REQUIRE(exact.ok());
  CHECK(r.maxClusterError == 0.0);
  CHECK(r.clusters == r.clusteredVectors);
  // Fixed K: at most K centroids.
  o.cluster.mode = ClusterMode::Fixed;
  o.cluster.clusters = 40;
  auto fixed = precomputeProxyTable(m, o, &r);
  REQUIRE(fixed.ok());
  CHECK(r.clusters <= 40);
  CHECK(r.clusters >= 16);
  CHECK(r.maxClusterError > 1e-3);  // too few clusters for the tolerance
}

TEST_CASE("Clustering assigns every vector to a centroid within the reported error",
          "[precompute]") {
  std::mt19937 rng(4);
  std::normal_distribution<float> noise(0.0f, 1e-4f);
  // 40 well-separated groups of 6-D vectors (2 control points × 3).
  const int dim = 6, groups = 40, per = 50;
  std::vector<float> data;
  for (int g = 0; g < groups; ++g)
    for (int n = 0; n < per; ++n)
      for (int d = 0; d < dim; ++d) data.push_back(0.05f * ((g * 7 + d * 3) % 11) + noise(rng));
  ClusterOptions o;
  o.criterion = ClusterCriterion::Max;
  o.tolerance = 2e-3;
  const ClusterOutcome c = clusterDeviations(data, dim, o);
  CAPTURE(c.treeClusters, c.exactClusters, c.maxError);
  CHECK(c.maxError <= 2e-3);
  CHECK(c.centroids.size() / dim < 400u);
  for (size_t i = 0; i < c.assignment.size(); ++i) {
    const float* v = &data[i * dim];
    const float* m = &c.centroids[c.assignment[i] * dim];
    double worst = 0.0;
    for (int d = 0; d < dim; d += 3)
      worst = std::max(worst, std::sqrt(double(v[d] - m[d]) * (v[d] - m[d]) +
                                        double(v[d + 1] - m[d + 1]) * (v[d + 1] - m[d + 1]) +
                                        double(v[d + 2] - m[d + 2]) * (v[d + 2] - m[d + 2])));
    CHECK(worst == Approx(c.error[i]).margin(1e-6));
  }
}

TEST_CASE("Blend lookup error falls with the face grid and beats nearest", "[precompute]") {
  std::mt19937 rng(17);
  Model m;
  m.name = "mild";
  m.elements.push_back(test::distortedTricubic(rng, 0.04));
  double blendMax[2], nearestMean[2], blendMean[2];
  const int grids[2] = {3, 6};
  for (int g = 0; g < 2; ++g) {
    ProxyPrecomputeOptions o;
    o.trace.facePoints = grids[g];
    o.trace.steps = 16;
    o.trace.controlPoints = 6;
    o.trace.baselineDegree = 0;  // the interpolation of δ itself is under test
    o.trace.baselineSpline = 0;
    o.cluster.mode = ClusterMode::None;
    o.progress = false;
    o.threads = 2;
    auto t = precomputeProxyTable(m, o);
    REQUIRE(t.ok());
    ValidationOptions vo;
    vo.pairsPerElement = 300;
    vo.progress = false;
    const ValidationReport v = validateProxyTable(m, *t, vo);
    CAPTURE(grids[g], v.blend.maxXi, v.blend.meanXi, v.nearest.maxXi, v.nearest.meanXi,
            v.blend.fallbackRate());
    CHECK(v.blend.segments == 300);
    CHECK(v.blend.fallbackRate() < 0.3);  // mostly entry and exit on one face: grazing chords
    blendMax[g] = v.blend.maxXi;
    blendMean[g] = v.blend.meanXi;
    nearestMean[g] = v.nearest.meanXi;
    CHECK(v.blend.meanXi < v.nearest.meanXi);
  }
  CAPTURE(blendMax[0], blendMax[1], blendMean[0], blendMean[1], nearestMean[0], nearestMean[1]);
  CHECK(blendMean[1] < 0.5 * blendMean[0]);
  CHECK(blendMax[1] < 5e-3);
}

TEST_CASE("The coordinate baseline is exact on an element trilinear in its coordinates",
          "[precompute]") {
  // A quarter of a cylindrical shell: (r, θ, z) trilinear in ξ, so every world chord is a
  // curve in ξ (deviation from the ξ-chord of order 0.1) that the coordinate baseline
  // reproduces exactly.
  const Model shell = test::cylindricalShell(4, 1);
  const Element& e = shell.elements[0];
  ProxyTraceOptions o = smallOptions();
  o.extensionSlack = 0.0;
  const ElementProxies ep = traceElementProxies(e, o);
  CAPTURE(ep.rmsDeviationXiChord, ep.rmsDeviationCoordinates, ep.maxDeviation);
  CHECK(ep.baseline == ProxyBaseline::Coordinates);
  CHECK(ep.rmsDeviationXiChord > 0.02);
  CHECK(ep.rmsDeviationCoordinates < 1e-9);
  CHECK(ep.maxDeviation < 1e-8);
  CHECK(ep.affine);
  // M is the exact inverse of the coordinate map's linear part: ξ1 = r − 1, ξ2 = θ/(π/2), ξ3 = z/2.
  CHECK(std::abs(ep.baselineMatrix(0, 0) - 1.0) < 1e-12);
  CHECK(std::abs(ep.baselineMatrix(1, 1) - 2.0 / std::numbers::pi) < 1e-12);
  CHECK(std::abs(ep.baselineMatrix(2, 2) - 0.5) < 1e-12);
  // The runtime baseline alone then gives ξ(t) on a chord that is not a proxy.
  const Eigen::Vector3d a{0.2, 0.1, 0.0}, b{0.7, 0.95, 1.0};
  const Eigen::Vector3d xa = e.worldFromXi(a), xb = e.worldFromXi(b);
  const std::vector<double> stations = traceStations(32, 8);
  std::vector<Eigen::Vector3d> xi(stations.size());
  REQUIRE(traceChord(e, a, b, stations, xi));
  const ProxySegmentBaseline line =
      proxySegmentBaseline(ProxyBaseline::Coordinates, ep.baselineMatrix, {}, e, a, b, xa, xb);
  double worst = 0.0, chordWorst = 0.0;
  for (size_t n = 0; n < stations.size(); ++n) {
    const Eigen::Vector3d x = xa + stations[n] * (xb - xa);
    worst = std::max(worst, (proxyBaselineXi(line, stations[n], x) - xi[n]).norm());
    chordWorst = std::max(chordWorst, (a + stations[n] * (b - a) - xi[n]).norm());
  }
  CAPTURE(worst, chordWorst);
  CHECK(worst < 1e-9);
  CHECK(chordWorst > 0.05);
}

TEST_CASE("On the heart the coordinate baseline takes most of the curvature out of δ",
          "[precompute]") {
  const Model heart = makeBuiltinModel("heart").value();
  ProxyTraceOptions o = smallOptions();
  const ElementProxies ep = traceElementProxies(heart.elements[6], o);  // away from the apex
  CAPTURE(ep.rmsDeviationXiChord, ep.rmsDeviationCoordinates);
  CHECK(ep.baseline == ProxyBaseline::Coordinates);
  CHECK(ep.rmsDeviationCoordinates < 0.1 * ep.rmsDeviationXiChord);
}

TEST_CASE("Extended proxies cut fallbacks next to concave faces; bad fits are rejected",
          "[precompute]") {
  // One heart element (its endocardial face is concave: chords between its points cross the
  // cavity and leave the element), validated with and without extension.
  const Model heart = makeBuiltinModel("heart").value();
  const Model m = heartElement6(heart);
  double fallback[2], mean[2];
  size_t extended[2];
  for (int run = 0; run < 2; ++run) {
    ProxyPrecomputeOptions po;
    po.trace = smallOptions();
    po.trace.facePoints = 4;
    po.trace.extensionSlack = run == 0 ? 0.0 : 0.5;
    po.cluster.mode = ClusterMode::None;
    po.progress = false;
    ProxyPrecomputeReport report;
    auto t = precomputeProxyTable(m, po, &report);
    REQUIRE(t.ok());
    extended[run] = report.extendedProxies;
    ValidationOptions vo;
    vo.pairsPerElement = 400;
    vo.progress = false;
    const ValidationReport v = validateProxyTable(m, *t, vo);
    fallback[run] = v.blend.fallbackRate();
    mean[run] = v.blend.meanXi;
  }
  CAPTURE(fallback[0], fallback[1], mean[0], mean[1], extended[0], extended[1]);
  CHECK(extended[0] == 0);
  CHECK(extended[1] > 1000);
  CHECK(fallback[0] > 0.02);
  CHECK(fallback[1] < 0.5 * fallback[0]);
  CHECK(mean[1] < 2.0 * mean[0]);  // the segments it takes on are harder, but still served

  // Fit rejection: an apex element has chords that sweep round the collapsed edge; with the
  // rejection every kept proxy fits within the bound, without it some do not.
  ProxyTraceOptions keep = smallOptions(), reject = smallOptions();
  keep.maxFitError = 0.0;
  reject.maxFitError = 0.01;
  const ElementProxies all = traceElementProxies(heart.elements[1], keep);
  const ElementProxies kept = traceElementProxies(heart.elements[1], reject);
  CAPTURE(all.stats.fitError, kept.stats.fitError, kept.rejected);
  CHECK(all.stats.fitError > 0.05);
  CHECK(all.rejected == 0);
  CHECK(kept.rejected > 0);
  CHECK(kept.stats.fitError <= 0.01);
}

TEST_CASE("The polynomial and spline baselines fit the inverse map and converge",
          "[precompute]") {
  // A cylindrical shell is trilinear in (r, θ, z): degree 1 is exact.
  const Model shell = test::cylindricalShell(4, 1);
  const ProxyBaselinePolynomial linear = fitProxyBaselinePolynomial(shell.elements[0], 1);
  CHECK(proxyBaselinePolynomialResidual(shell.elements[0], linear) < 1e-10);
  // The heart's Hermite elements are not: the residual falls with the degree, on an apex
  // element (one face collapsed onto the axis) as elsewhere.
  const Model heart = makeBuiltinModel("heart").value();
  for (int e : {0, 6}) {
    double residual[3];
    for (int d = 0; d < 3; ++d)
      residual[d] = proxyBaselinePolynomialResidual(
          heart.elements[e], fitProxyBaselinePolynomial(heart.elements[e], 1 + 2 * d));
    CAPTURE(e, residual[0], residual[1], residual[2]);
    CHECK(residual[0] > 5e-3);
    CHECK(residual[1] < 0.5 * residual[0]);
    CHECK(residual[2] < 0.2 * residual[1]);
    CHECK(residual[2] < 5e-4);
    // The spline's local support does better still, and gains with its control points.
    const double spline6 = proxyBaselinePolynomialResidual(
        heart.elements[e], fitProxyBaselineSpline(heart.elements[e], 6));
    const double spline10 = proxyBaselinePolynomialResidual(
        heart.elements[e], fitProxyBaselineSpline(heart.elements[e], 10));
    CAPTURE(spline6, spline10);
    CHECK(spline10 < 0.5 * spline6);
    CHECK(spline10 < 0.1 * residual[2]);
  }
  // Degree 1 of the spline reproduces a trilinear-in-coordinates element too: cubic B-splines
  // hold every linear function.
  CHECK(proxyBaselinePolynomialResidual(shell.elements[0],
                                        fitProxyBaselineSpline(shell.elements[0], 4)) < 1e-8);
}

TEST_CASE("On the heart the polynomial baseline leaves δ below the tolerance, apex included",
          "[precompute]") {
  const Model heart = makeBuiltinModel("heart").value();
  ProxyTraceOptions o = smallOptions();
  o.baselineDegree = 5;
  for (int e : {0, 6}) {
    const ElementProxies ep = traceElementProxies(heart.elements[e], o);
    CAPTURE(e, ep.rmsDeviationXiChord, ep.rmsDeviationCoordinates, ep.rmsDeviationPolynomial,
            ep.maxDeviation, ep.polynomialResidual);
    CHECK(ep.baseline == ProxyBaseline::Polynomial);
    CHECK(ep.rmsDeviationPolynomial < 1e-3 * ep.rmsDeviationXiChord);  // measured 2.8e-4
    CHECK(ep.maxDeviation < 1e-3);
    CHECK(ep.affine);
    CHECK(ep.polynomialResidual < 5e-4);
  }
  // The spline baseline, tried beside it, wins on both, with δ two orders smaller.
  ProxyTraceOptions both = o;
  both.baselineSpline = 10;
  for (int e : {0, 6}) {
    const ElementProxies ep = traceElementProxies(heart.elements[e], both);
    CAPTURE(e, ep.rmsDeviationPolynomial, ep.rmsDeviationSpline, ep.maxDeviation);
    CHECK(ep.baseline == ProxyBaseline::Spline);
    CHECK(ep.rmsDeviationSpline < 0.1 * ep.rmsDeviationPolynomial);
    CHECK(ep.maxDeviation < 1e-4);
    CHECK(ep.affine);
  }
  // Chords between two points of the collapsed face lie on the axis: invalid.
  const Element& apex = heart.elements[0];
  const ElementProxies ep = traceElementProxies(apex, o);
  REQUIRE(ep.degenerateMask != 0);
  const int k = o.facePoints, points = 6 * k * k;
  int onAxisPairs = 0;
  for (int a = 0; a < points; ++a)
    for (int b = 0; b < points; ++b) {
      const Eigen::Vector3d xa = proxyPointXi(a, k), xb = proxyPointXi(b, k);
      for (int f = 0; f < 6; ++f) {
        if (!(ep.degenerateMask >> f & 1u) || a / (k * k) == f || b / (k * k) == f) continue;
        if (xa[faceAxis(f)] != faceSide(f) || xb[faceAxis(f)] != faceSide(f)) continue;
        ++onAxisPairs;
        CHECK(ep.valid[static_cast<size_t>(a) * points + b] == 0);
      }
    }
  CHECK(onAxisPairs > 20);
}

TEST_CASE("Extended proxies that the fitted baseline extrapolates for are dropped",
          "[precompute]") {
  // Heart element 6 with the fitted baselines and a tolerance below their residual, so that
  // proxies sit on top: chords across the cavity leave the element, where the polynomial G
  // extrapolates and their δ is far above the element's own. Blended into the segments next
  // to the endocardium they moved them by that error (a 0.21 pixel of the 256² silhouette
  // test, tests/runtime/test_vulkan_proxy.cpp); dropped, those segments take the inside proxies.
  const Model m = heartElement6(makeBuiltinModel("heart").value());
  ProxyPrecomputeOptions po;
  po.trace.tolerance = 1e-5;
  po.trace.steps = 16;
  po.cluster.mode = ClusterMode::None;
  po.progress = false;
  ProxyPrecomputeReport report;
  auto t = precomputeProxyTable(m, po, &report);
  REQUIRE(t.ok());
  REQUIRE(t->affine[0] == 0);
  ValidationOptions vo;
  vo.pairsPerElement = 2000;
  vo.progress = false;
  const ValidationReport v = validateProxyTable(m, *t, vo);
  CAPTURE(report.extendedProxies, report.droppedExtendedProxies, v.blend.maxXi, v.blend.meanXi,
          v.blend.fallbackRate());
  std::printf("heart element 6, fitted baseline, tolerance 1e-5: %zu extended kept, %zu dropped; "
              "blend max ξ %.3g, mean %.3g, fallback %.2f %%\n",
              report.extendedProxies, report.droppedExtendedProxies, v.blend.maxXi,
              v.blend.meanXi, 100.0 * v.blend.fallbackRate());
  CHECK(report.droppedExtendedProxies > 1000);
  CHECK(report.extendedProxies > 1000);  // those whose δ continues the inside ones stay
  CHECK(v.blend.maxXi <= 1e-3);  // measured 3.6e-5; 0.014 with every extended proxy kept
  CHECK(v.blend.fallbackRate() < 0.02);
}

TEST_CASE("Heart, default precompute: blend max ξ error within 1e-3, no fallback", "[precompute]") {
  // The acceptance figure of the proxy table (k = 5, C = 8, all defaults), on fewer pairs
  // than `xiray-inspect --validate 2000`.
  const Model heart = makeBuiltinModel("heart").value();
  ProxyPrecomputeOptions o;
  o.progress = false;
  o.threads = 2;
  ProxyPrecomputeReport report;
  auto t = precomputeProxyTable(heart, o, &report);
  REQUIRE(t.ok());
  CHECK(t->baselineDegree == 5);
  CHECK(t->baselineSplineSize == 10);
  ValidationOptions vo;
  vo.pairsPerElement = 300;
  vo.progress = false;
  const ValidationReport v = validateProxyTable(heart, *t, vo);
  CAPTURE(report.affineElements, v.blend.maxXi, v.blend.meanXi, v.blend.fallbackRate(),
          v.nearest.maxXi);
  CHECK(v.blend.segments == 16 * 300);
  CHECK(v.blend.fallbackRate() == 0.0);
  CHECK(v.blend.maxXi <= 1e-3);
  CHECK(v.blend.meanXi < 1e-5);
}
