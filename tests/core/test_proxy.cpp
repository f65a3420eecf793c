// Proxy table lookup (docs/design.md §7): Catmull-Rom spline, blend weights, fallback, nearest,
// the stations' Hermite interpolant.
#include <catch2/catch.hpp>

#include <cstdio>
#include <random>

#include "core/builtin.h"
#include "core/element.h"
#include "core/newton.h"
#include "core/proxy.h"
#include "precompute/proxy_baseline_fit.h"
#include "tests/core/test_elements.h"
#include "shaders/shared/proxy_math.h"

using namespace xiray;

namespace {

/// A one-element table with k face points, C control points and one centroid per proxy,
/// filled by `fill(pIn, pOut, i)` (interior control point i).
template <typename Fill>
ProxyTable makeTable(int k, int c, Fill fill) {
  ProxyTable t;
  t.facePoints = k;
  t.controlPoints = c;
  t.elementCount = 1;
  t.degenerate.assign(6, 0);
  t.affine.assign(1, 0);
  t.baseline.assign(1, 0);
  t.baselineMatrix.assign(9, 0.0);
  t.stats.assign(1, {});
  const int p = t.pointsPerElement();
  t.cluster.resize(static_cast<size_t>(p) * p);
  for (int a = 0; a < p; ++a)
    for (int b = 0; b < p; ++b) {
      const uint32_t id = static_cast<uint32_t>(a * p + b);
      t.cluster[t.proxyIndex(0, a, b)] = id;
      for (int i = 0; i < c - 2; ++i) {
        const Eigen::Vector3d v = fill(a, b, i);
        for (int d = 0; d < 3; ++d) t.centroids.push_back(static_cast<float>(v[d]));
      }
    }
  REQUIRE(t.consistent());
  return t;
}

/// Over a chord's baseline: |b − proxyBaselineXi| and the derivative's error against central
/// differences (relative to max(1, |b'|)) at t = 0.2, 0.5, 0.8, and the largest error of the
/// 4- and 8-station interpolants against b on 65 samples.
struct BaselineJetErrors {
  double value = 0.0, derivative = 0.0, worst4 = 0.0, worst8 = 0.0;
};

void measureBaselineJet(const ProxySegmentBaseline& bl, const Eigen::Vector3d& xa,
                        const Eigen::Vector3d& xb, BaselineJetErrors& errors) {
  ProxyCurve affine;
  affine.kind = ProxyCurveKind::Affine;
  affine.controlPoints = 2;
  for (double t : {0.2, 0.5, 0.8}) {
    Eigen::Vector3d value, derivative;
    proxyBaselineJet(bl, t, xa + t * (xb - xa), xb - xa, value, derivative);
    const double h = 1e-5;
    const Eigen::Vector3d fd = (proxyBaselineXi(bl, t + h, xa + (t + h) * (xb - xa)) -
                                proxyBaselineXi(bl, t - h, xa + (t - h) * (xb - xa))) /
                               (2 * h);
    errors.derivative = std::max(errors.derivative, (derivative - fd).cwiseAbs().maxCoeff() /
                                                        std::max(1.0, fd.cwiseAbs().maxCoeff()));
    errors.value =
        std::max(errors.value, (value - proxyBaselineXi(bl, t, xa + t * (xb - xa))).norm());
  }
  const ProxyStations s4 = proxyStations(affine, bl, 4, xa, xb);
  const ProxyStations s8 = proxyStations(affine, bl, 8, xa, xb);
  for (int i = 0; i <= 64; ++i) {
    const double t = i / 64.0;
    const Eigen::Vector3d exact = proxyBaselineXi(bl, t, xa + t * (xb - xa));
    errors.worst4 = std::max(errors.worst4, (s4.at(t) - exact).cwiseAbs().maxCoeff());
    errors.worst8 = std::max(errors.worst8, (s8.at(t) - exact).cwiseAbs().maxCoeff());
  }
}

}  // namespace

TEST_CASE("Catmull-Rom spline interpolates its control points", "[core]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int c : {2, 3, 4, 8, 13}) {
    std::vector<Eigen::Vector3d> p(c);
    for (auto& v : p) v = {u(rng), u(rng), u(rng)};
    for (int i = 0; i < c; ++i) {
      const double t = static_cast<double>(i) / (c - 1);
      CAPTURE(c, i);
      CHECK((catmullRom(p.data(), c, t) - p[i]).norm() <= 1e-14);
    }
    // Reflected phantom points keep linear data linear everywhere.
    std::vector<Eigen::Vector3d> line(c);
    const Eigen::Vector3d a{0.3, -0.2, 0.7}, b{-1.1, 0.4, 0.25};
    for (int i = 0; i < c; ++i) line[i] = a + (static_cast<double>(i) / (c - 1)) * b;
    for (double t = 0.0; t <= 1.0; t += 0.0371) {
      CAPTURE(c, t);
      CHECK((catmullRom(line.data(), c, t) - (a + t * b)).norm() <= 1e-14);
    }
    // The reversed polygon is the reversed curve.
    std::vector<Eigen::Vector3d> reversed(p.rbegin(), p.rend());
    for (double t = 0.0; t <= 1.0; t += 0.0437) {
      CAPTURE(c, t);
      CHECK((catmullRom(reversed.data(), c, 1.0 - t) - catmullRom(p.data(), c, t)).norm() <=
            1e-14);
    }
  }
}

TEST_CASE("Catmull-Rom stencil weights sum to one and fold the phantoms in range", "[core]") {
  for (int c : {2, 3, 8}) {
    for (double t = 0.0; t <= 1.0; t += 0.01) {
      int i[4];
      double w[4];
      pm::catmullRomStencil(t, c, i[0], i[1], i[2], i[3], w[0], w[1], w[2], w[3]);
      CAPTURE(c, t);
      CHECK(w[0] + w[1] + w[2] + w[3] == Approx(1.0).margin(1e-15));
      for (int n = 0; n < 4; ++n) CHECK((i[n] >= 0 && i[n] < c));
    }
  }
  // Midpoint of an interior segment: the classic weights (−1, 9, 9, −1)/16.
  double w0, w1, w2, w3;
  pm::catmullRomWeights(0.5, w0, w1, w2, w3);
  CHECK(w0 == -1.0 / 16);
  CHECK(w1 == 9.0 / 16);
  CHECK(w2 == 9.0 / 16);
  CHECK(w3 == -1.0 / 16);
}

TEST_CASE("Proxy point indexing p = f k^2 + b k + a", "[core]") {
  const int k = 5;
  for (int f = 0; f < 6; ++f)
    for (int b = 0; b < k; ++b)
      for (int a = 0; a < k; ++a) {
        const int p = pm::proxyPointIndex(f, a, b, k);
        CHECK(p == f * 25 + b * 5 + a);
        int face;
        double u, v;
        proxyPointFaceUv(p, k, face, u, v);
        CHECK(face == f);
        CHECK(u == a / 4.0);
        CHECK(v == b / 4.0);
        CHECK((proxyPointXi(p, k) - faceXi(f, u, v)).norm() == 0.0);
      }
}

TEST_CASE("Blend weights sum to one and the blend reproduces multilinear data", "[core]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int n = 0; n < 200; ++n) {
    double w00, w10, w01, w11;
    pm::proxyBilinearWeights(unit(rng), unit(rng), w00, w10, w01, w11);
    CHECK(w00 + w10 + w01 + w11 == Approx(1.0).margin(1e-15));
  }
  // Centroids that are affine in (u_in, v_in, u_out, v_out) for each face pair: the 4-D
  // multilinear blend reproduces them exactly (to float storage).
  const int k = 5;
  auto value = [](int face, double u, double v, int face2, double u2, double v2, int i) {
    return Eigen::Vector3d(0.01 * face + 0.1 * u - 0.05 * v + 0.02 * face2 + 0.03 * u2,
                           0.2 * v2 - 0.1 * u + 0.001 * i, 0.07 * v - 0.04 * v2);
  };
  ProxyTable t = makeTable(k, 8, [&](int a, int b, int i) {
    int fa, fb;
    double ua, va, ub, vb;
    proxyPointFaceUv(a, k, fa, ua, va);
    proxyPointFaceUv(b, k, fb, ub, vb);
    return value(fa, ua, va, fb, ub, vb, i);
  });
  for (int n = 0; n < 300; ++n) {
    const int fIn = n % 6, fOut = (n / 6) % 6;
    const Eigen::Vector2d uvIn{unit(rng), unit(rng)}, uvOut{unit(rng), unit(rng)};
    const ProxyCurve c = lookupProxyCurve(t, 0, fIn, uvIn, fOut, uvOut);
    REQUIRE(c.kind == ProxyCurveKind::Curve);
    CHECK(c.validWeight == Approx(1.0).margin(1e-14));
    for (int i = 0; i < 6; ++i) {
      const Eigen::Vector3d expected = value(fIn, uvIn[0], uvIn[1], fOut, uvOut[0], uvOut[1], i);
      CAPTURE(n, i);
      CHECK((c.control[i + 1] - expected).norm() <= 1e-6);
    }
    CHECK(c.control[0].norm() == 0.0);
    CHECK(c.control[7].norm() == 0.0);
    // Ends exact by construction.
    const Eigen::Vector3d xiIn = faceXi(fIn, uvIn[0], uvIn[1]);
    const Eigen::Vector3d xiOut = faceXi(fOut, uvOut[0], uvOut[1]);
    CHECK((proxyXi(c, xiIn, xiOut, 0.0) - xiIn).norm() == 0.0);
    CHECK((proxyXi(c, xiIn, xiOut, 1.0) - xiOut).norm() == 0.0);
  }
}

TEST_CASE("Invalid proxies are renormalised away, and below half the weight fall back", "[core]") {
  const int k = 5;
  const Eigen::Vector3d constant{0.01, -0.02, 0.03};
  ProxyTable t = makeTable(k, 6, [&](int, int, int) { return constant; });
  // Invalidate entry grid point (a=1, b=1) on face 2 for every exit.
  const int p = t.pointsPerElement();
  const int bad = pm::proxyPointIndex(2, 1, 1, k);
  for (int o = 0; o < p; ++o) t.cluster[t.proxyIndex(0, bad, o)] = kInvalidProxy;
  // (u, v) = (0.3, 0.3): cell (1,1), fractions (0.2, 0.2): corner (1,1) has weight 0.64.
  const ProxyCurve mostlyBad = lookupProxyCurve(t, 0, 2, {0.3, 0.3}, 4, {0.5, 0.5});
  CHECK(mostlyBad.kind == ProxyCurveKind::Fallback);
  CHECK(mostlyBad.validWeight == Approx(0.36).margin(1e-12));
  // (u, v) = (0.45, 0.45): fractions (0.8, 0.8): the bad corner weighs 0.04.
  const ProxyCurve fine = lookupProxyCurve(t, 0, 2, {0.45, 0.45}, 4, {0.5, 0.5});
  REQUIRE(fine.kind == ProxyCurveKind::Curve);
  CHECK(fine.validWeight == Approx(0.96).margin(1e-12));
  for (int i = 1; i <= 4; ++i) CHECK((fine.control[i] - constant).norm() <= 1e-7);
  // Nearest: the nearest entry point of (0.3, 0.3) is (1, 1), invalid.
  CHECK(lookupProxyCurve(t, 0, 2, {0.3, 0.3}, 4, {0.5, 0.5}, ProxyLookupMode::Nearest).kind ==
        ProxyCurveKind::Fallback);
  // Affine elements give the baseline alone, also where the proxies would fall back: the
  // baseline serves any chord inside the element.
  t.affine[0] = 1;
  const ProxyCurve affine = lookupProxyCurve(t, 0, 2, {0.45, 0.45}, 4, {0.5, 0.5});
  CHECK(affine.kind == ProxyCurveKind::Affine);
  CHECK(proxyDeviation(affine, 0.4).norm() == 0.0);
  for (ProxyLookupMode mode : {ProxyLookupMode::Blend, ProxyLookupMode::Nearest})
    CHECK(lookupProxyCurve(t, 0, 2, {0.3, 0.3}, 4, {0.5, 0.5}, mode).kind ==
          ProxyCurveKind::Affine);
}

TEST_CASE("Nearest lookup returns the proxy of the nearest grid points", "[core]") {
  const int k = 5;
  ProxyTable t = makeTable(k, 4, [&](int a, int b, int i) {
    return Eigen::Vector3d(a, b, i);
  });
  const ProxyCurve c =
      lookupProxyCurve(t, 0, 3, {0.13, 0.62}, 5, {0.9, 0.37}, ProxyLookupMode::Nearest);
  REQUIRE(c.kind == ProxyCurveKind::Curve);
  const int pIn = pm::proxyPointIndex(3, 1, 2, k), pOut = pm::proxyPointIndex(5, 4, 1, k);
  CHECK(c.control[1] == Eigen::Vector3d(pIn, pOut, 0));
  CHECK(c.control[2] == Eigen::Vector3d(pIn, pOut, 1));
}

TEST_CASE("Proxy stations: Hermite reproduces cubics, δ' and the heart's spline baseline at "
          "fourth order",
          "[core]") {
  // A cubic curve with its exact derivative at the stations: reproduced exactly.
  const auto cubic = [](double t) {
    return Eigen::Vector3d(1 + 2 * t - 3 * t * t + 4 * t * t * t, -0.5 + t * t * t,
                           0.25 - t + 0.5 * t * t - 2 * t * t * t);
  };
  const auto cubicDerivative = [](double t) {
    return Eigen::Vector3d(2 - 6 * t + 12 * t * t, 3 * t * t, -1 + t - 6 * t * t);
  };
  for (int count = 2; count <= kProxyMaxStations; ++count) {
    ProxyStations st;
    st.count = count;
    for (int j = 0; j < count; ++j) {
      st.xi[j] = cubic(double(j) / (count - 1));
      st.tangent[j] = cubicDerivative(double(j) / (count - 1));
    }
    for (int i = 0; i <= 100; ++i) {
      CAPTURE(count, i);
      CHECK((st.at(i / 100.0) - cubic(i / 100.0)).cwiseAbs().maxCoeff() <= 1e-13);
    }
  }

  // δ is a C¹ piecewise cubic on t_i = i/(C−1): stations on the same knots reproduce the
  // ξ-chord plus δ exactly, with δ' from proxyDeviationDerivative.
  {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    ProxyCurve curve;
    curve.kind = ProxyCurveKind::Curve;
    curve.controlPoints = kProxyMaxStations;
    curve.validWeight = 1.0;
    for (Eigen::Vector3d& v : curve.control) v.setZero();
    for (int i = 1; i + 1 < curve.controlPoints; ++i) curve.control[i] = {u(rng), u(rng), u(rng)};
    ProxySegmentBaseline chord;
    chord.xiIn = {0.1, 0.2, 0.3};
    chord.rest = {0.5, 0.6, -0.2};
    const ProxyStations st = proxyStations(curve, chord, kProxyMaxStations, {0, 0, 0}, {1, 1, 1});
    for (int i = 0; i <= 100; ++i) {
      const double t = i / 100.0;
      CAPTURE(i);
      CHECK((st.at(t) - proxyXi(curve, chord, t, {t, t, t})).cwiseAbs().maxCoeff() <= 1e-13);
    }
  }

  // The heart's spline baseline (an element off the apex): b' agrees with central differences,
  // and the error of the stations falls as h⁴ from 4 to 8 stations: (7/3)⁴ ≈ 30 asymptotically,
  // about 20 measured; third order (Catmull-Rom tangents) would give at most (7/3)³ ≈ 12.7, a
  // wrong or missing derivative O(h), about 2.3.
  const Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  for (int e : {6, 10}) {
    const Element& el = heart->elements[e];
    const ProxyBaselinePolynomial g = fitProxyBaselineSpline(el, 10);
    std::mt19937 rng(7 + e);
    std::uniform_real_distribution<double> u(0.15, 0.85);
    BaselineJetErrors jet;
    int chords = 0;
    for (int chord = 0; chord < 48; ++chord) {
      const int fa = chord % 6, fb = (chord / 6 + 1 + fa) % 6;
      Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
      a[fa / 2] = fa % 2;
      b[fb / 2] = fb % 2;
      const Eigen::Vector3d xa = el.worldFromXi(a), xb = el.worldFromXi(b);
      // Chords inside the element only, as the precompute's (one that leaves it reaches G's
      // clamped margin, where G is not smooth).
      bool inside = true;
      Eigen::Vector3d guess = a;
      for (int i = 1; i < 64 && inside; ++i) {
        const InverseResult r = inverseMap(el, xa + (i / 64.0) * (xb - xa), {}, guess);
        inside = r.status == InverseStatus::Inside;
        guess = r.xi;
      }
      if (!inside) continue;
      ++chords;
      const ProxySegmentBaseline bl = proxySegmentBaseline(
          ProxyBaseline::Spline, Eigen::Matrix3d::Zero(), g, el, a, b, xa, xb);
      measureBaselineJet(bl, xa, xb, jet);
    }
    std::printf("heart element %d spline baseline, %d chords: stations 4 %.2e, 8 %.2e (ratio "
                "%.1f), derivative vs differences %.1e\n",
                e + 1, chords, jet.worst4, jet.worst8, jet.worst4 / jet.worst8, jet.derivative);
    CAPTURE(e, chords, jet.worst4, jet.worst8, jet.derivative, jet.value);
    CHECK(chords >= 8);
    CHECK(jet.value <= 1e-14);
    CHECK(jet.derivative <= 1e-6);
    CHECK(jet.worst8 <= 2.5e-4);
    CHECK(jet.worst4 / jet.worst8 >= 15.0);
  }
}

TEST_CASE("Proxy stations: the polynomial baseline's derivative, and its stations at fourth order",
          "[core]") {
  // A distorted tricubic element (rectangular coordinates: q(t) linear) and a heart element off
  // the apex (prolate spheroidal: q(t) curved), each with its degree-5 Chebyshev baseline.
  std::mt19937 rng(21);
  const Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Element tricubic = test::distortedTricubic(rng, 0.1);
  for (const Element* el : {&tricubic, &heart->elements[6]}) {
    const ProxyBaselinePolynomial g = fitProxyBaselinePolynomial(*el, 5);
    REQUIRE(g.splineSize == 0);
    std::uniform_real_distribution<double> u(0.15, 0.85);
    BaselineJetErrors jet;
    for (int chord = 0; chord < 24; ++chord) {
      const int fa = chord % 6, fb = (chord / 6 + 1 + fa) % 6;
      Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
      a[fa / 2] = fa % 2;
      b[fb / 2] = fb % 2;
      const Eigen::Vector3d xa = el->worldFromXi(a), xb = el->worldFromXi(b);
      const ProxySegmentBaseline bl = proxySegmentBaseline(
          ProxyBaseline::Polynomial, Eigen::Matrix3d::Zero(), g, *el, a, b, xa, xb);
      measureBaselineJet(bl, xa, xb, jet);
    }
    CAPTURE(el == &tricubic, jet.worst4, jet.worst8, jet.derivative, jet.value);
    // The value is evaluate's (the same basis products in the same order); the derivative
    // agrees with central differences; the stations converge as h⁴ ((7/3)⁴ ≈ 30; Catmull-Rom
    // tangents, third order, would give at most 12.7).
    CHECK(jet.value <= 1e-14);
    CHECK(jet.derivative <= 1e-6);
    CHECK(jet.worst4 / jet.worst8 >= 15.0);
  }
}
