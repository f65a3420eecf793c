// Pre-integrated classification (core/preintegration.h): the table's means against direct
// numerical integration of the transfer function, and the property pre-integration exists for:
// an interval split into pieces composites to the same opacity as the whole, where sampling
// does not.
#include <cmath>

#include <catch2/catch.hpp>

#include "core/integral.h"
#include "core/preintegration.h"
#include "core/transfer_function.h"

using namespace xiray;

namespace {

// −ln(1 − a(v)) and its colour-weighted versions by the midpoint rule on n points.
Eigen::Vector4d numericMean(const TransferFunction& tf, double v0, double v1, int n = 200000) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (int i = 0; i < n; ++i) {
    const double v = v0 + (i + 0.5) / n * (v1 - v0);
    const Eigen::Vector4d c = tf.lookup(v);
    const double tau = -std::log(1.0 - c[3]);
    sum += Eigen::Vector4d(tau, tau * c[0], tau * c[1], tau * c[2]);
  }
  return sum / n;
}

// A single narrow band: opacity 0.3 on [0.40, 0.43] of [0, 1], red.
TransferFunction narrowBand() {
  TransferFunction tf;
  tf.name = "band";
  tf.points = {{0.0, 1, 0, 0, 0},   {0.40, 1, 0, 0, 0}, {0.40, 1, 0, 0, 0.3},
               {0.43, 1, 0, 0, 0.3}, {0.43, 1, 0, 0, 0}, {1.0, 1, 0, 0, 0}};
  return tf;
}

}  // namespace

TEST_CASE("pre-integration table: means agree with numerical integration") {
  TransferFunction warm = coolWarmPreset().rescaledTo(-2.0, 3.0);
  const PreintegrationTable table = buildPreintegrationTable(warm);
  REQUIRE(table.cellMean.size() == gpu::kPreintegrationCells);
  REQUIRE(table.prefix.size() == gpu::kPreintegrationCells + 1);
  for (auto [v0, v1] : {std::pair{-1.9, 2.7}, std::pair{0.3, 0.31}, std::pair{2.5, -1.0},
                        std::pair{-3.0, -2.5}, std::pair{2.9, 4.0}}) {
    CAPTURE(v0, v1);
    const Eigen::Vector4d got = table.mean(v0, v1);
    const Eigen::Vector4d want = numericMean(warm, v0, v1);
    // Densities are constant per cell (5 / 1020 wide): the slope of τ over a cell bounds it.
    REQUIRE((got - want).cwiseAbs().maxCoeff() <= 2e-4);
  }
  // The band's edges are steps: exact integrals, not sampled ones.
  const TransferFunction band = narrowBand();
  const PreintegrationTable bandTable = buildPreintegrationTable(band);
  const double tau = -std::log(0.7);
  CHECK(bandTable.mean(0.0, 1.0)[0] == Approx(0.03 * tau).epsilon(2e-3));
  CHECK(bandTable.mean(0.38, 0.45)[0] == Approx(0.03 / 0.07 * tau).epsilon(2e-3));
  CHECK(bandTable.mean(0.45, 0.38)[1] == Approx(0.03 / 0.07 * tau).epsilon(2e-3));
  CHECK(bandTable.mean(0.2, 0.3)[0] == 0.0);
  CHECK(std::isnan(bandTable.mean(std::nan(""), 0.3)[0]));
}

TEST_CASE("pre-integration: a constant field composites as the sampled opacity correction") {
  const TransferFunction warm = coolWarmPreset().rescaledTo(0.0, 1.0);
  const PreintegrationTable table = buildPreintegrationTable(warm);
  for (double v : {0.1, 0.5, 0.77}) {
    for (double ratio : {0.25, 1.0, 3.0}) {
      Eigen::Vector4d pre = Eigen::Vector4d::Zero(), sampled = Eigen::Vector4d::Zero();
      compositeInterval(pre, table, v, v, ratio);
      compositeSample(sampled, warm.lookup(v), ratio);
      CAPTURE(v, ratio, pre.transpose(), sampled.transpose());
      // The table's density is the cell's mean: τ changes by 0.13 per unit of v here, over a
      // cell of 1/1020, so by up to 6.5e-5 from the value at v, and α by that × the ratio.
      REQUIRE((pre - sampled).cwiseAbs().maxCoeff() <= 1e-4 * ratio);
    }
  }
}

TEST_CASE("pre-integration: splitting an interval keeps its opacity, sampling does not") {
  // A ray through a linear ramp from 0.2 to 0.6 over 10 reference steps crosses the band.
  const TransferFunction band = narrowBand();
  const PreintegrationTable table = buildPreintegrationTable(band);
  auto preintegrated = [&](int pieces) {
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    for (int i = 0; i < pieces; ++i) {
      const double v0 = 0.2 + 0.4 * i / pieces, v1 = 0.2 + 0.4 * (i + 1) / pieces;
      compositeInterval(acc, table, v0, v1, 10.0 / pieces);
    }
    return acc;
  };
  auto sampled = [&](int samples, double offset) {
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    for (int i = 0; i < samples; ++i)
      compositeSample(acc, band.lookup(0.2 + 0.4 * (i + offset) / samples), 10.0 / samples);
    return acc;
  };
  // Exact: depth = 10 steps × (0.03 / 0.4 of the ramp in the band) × τ.
  const double exact = 1.0 - std::exp(-10.0 * 0.03 / 0.4 * -std::log(0.7));
  const Eigen::Vector4d one = preintegrated(1);
  CHECK(one[3] == Approx(exact).epsilon(2e-3));
  for (int pieces : {2, 7, 10, 40}) {
    CAPTURE(pieces);
    REQUIRE(std::abs(preintegrated(pieces)[3] - one[3]) <= 1e-9);
  }
  // Ten samples 0.04 apart: where they fall decides whether the 0.03-wide band is seen at all
  // (v = 0.40 is in it at offset 0; at offset 0.85 the samples 0.394 and 0.434 straddle it).
  const double lo = sampled(10, 0.85)[3], hi = sampled(10, 0.0)[3];
  CAPTURE(lo, hi, exact);
  CHECK(std::abs(lo - hi) > 0.1);
}

TEST_CASE("integration method names") {
  for (IntegrationMethod m : {IntegrationMethod::Preintegrated, IntegrationMethod::Sampled}) {
    Result<IntegrationMethod> back = parseIntegrationMethod(integrationMethodName(m));
    REQUIRE(back.ok());
    CHECK(*back == m);
  }
  Result<IntegrationMethod> bad = parseIntegrationMethod("exact");
  REQUIRE(!bad.ok());
  CHECK(bad.error().find("preintegrated, sampled") != std::string::npos);
}
