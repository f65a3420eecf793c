// The GLSL proxy lookup (shaders/proxy.glsl) against core/proxy.cpp on seeded segments of the
// heart's tables: lookupProxyCurve (blend and nearest), proxyXi with each baseline form, and the
// stations' Hermite interpolant (ProxyStations), in float on the Vulkan device (lavapipe here).
// The image tests of the proxy mode are in test_vulkan_proxy.cpp.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/element.h"
#include "core/proxy.h"
#include "runtime/gpu_proxy.h"
#include "shaders/shared/proxy.h"
#include "tests/runtime/gpu_test_context.h"
#include "tests/runtime/proxy_test_tables.h"

using namespace xiray;
using test::heartModel;
using test::tableFor;

namespace {

struct LookupCounts {
  int kinds[3] = {0, 0, 0};
  int nearestCurves = 0;
  int baselines[4] = {0, 0, 0, 0};  // per ProxyBaseline of the non-fallback segments
  int stationSamples = 0;           // ProxyStations points compared
};

// Runs the GLSL lookup on 4000 seeded segments of `source` (one element flagged affine) and
// requires it to equal core/proxy.cpp's.
LookupCounts compareLookups(const ProxyTable& source, uint32_t seed) {
  VulkanContext& ctx = test::gpuTestContext();
  const Model& heart = heartModel();
  // A copy with one element flagged affine, so that the Affine branch is exercised too.
  ProxyTable table = source;
  const int affineElement = 5;
  table.affine[affineElement] = 1;
  Result<GpuProxyTable> gpuTable = GpuProxyTable::upload(ctx, table);
  if (!gpuTable) FAIL(gpuTable.error());

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> element(0, table.elementCount - 1), face(0, 5);
  const int k = table.facePoints;
  // u on grid lines, on the box edges and anywhere; rounded to float as the GPU sees it.
  const auto randomU = [&] {
    const double r = unit(rng);
    double u = unit(rng);
    if (r < 0.15) u = std::floor(u * k) / (k - 1);
    if (r > 0.9) u = r > 0.95 ? 0.0 : 1.0;
    return static_cast<double>(static_cast<float>(std::min(u, 1.0)));
  };
  const int count = 4000;
  std::vector<gpu::ProxyLookupItem> items(count);
  for (int n = 0; n < count; ++n) {
    gpu::ProxyLookupItem& it = items[n];
    it.ids = {gpu::uint(element(rng)), gpu::uint(face(rng)), gpu::uint(face(rng)),
              n % 2 == 0 ? gpu::kProxyLookupBlend : gpu::kProxyLookupNearest};
    it.uv = {float(randomU()), float(randomU()), float(randomU()), float(randomU())};
    const Eigen::Vector3d in = faceXi(int(it.ids.y), it.uv.x, it.uv.y);
    const Eigen::Vector3d out = faceXi(int(it.ids.z), it.uv.z, it.uv.w);
    it.xiIn = {float(in[0]), float(in[1]), float(in[2]), float(2 + n % (kProxyMaxStations - 1))};
    it.xiOut = {float(out[0]), float(out[1]), float(out[2]), 0};
    it.t = {0.0f, float(unit(rng)), float(unit(rng)), 1.0f};
    const Element& el = heart.elements[it.ids.x];
    const Eigen::Vector3d xIn = el.worldFromXi(in), xOut = el.worldFromXi(out);
    it.xIn = {float(xIn[0]), float(xIn[1]), float(xIn[2]), float(el.coordinates().focus)};
    it.xOut = {float(xOut[0]), float(xOut[1]), float(xOut[2]),
               float(static_cast<int>(el.coordinates().type))};
  }

  std::vector<ResourceBinding> bindings(std::begin(kProxyTableBindings),
                                        std::end(kProxyTableBindings));
  bindings.push_back({gpu::kBindingProxyLookupItems, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  bindings.push_back({gpu::kBindingProxyLookupResults, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  Result<ComputeKernel> kernel =
      ComputeKernel::create(ctx, "proxy_lookup", bindings, sizeof(gpu::ProxyPush));
  if (!kernel) FAIL(kernel.error());
  Result<GpuBuffer> in = GpuBuffer::fromSpan(ctx, std::span<const gpu::ProxyLookupItem>(items));
  Result<GpuBuffer> out = GpuBuffer::create(ctx, count * sizeof(gpu::ProxyLookupResult),
                                            VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  REQUIRE(in.ok());
  REQUIRE(out.ok());
  gpuTable->bindTo(kernel->resources());
  kernel->resources().setBuffer(gpu::kBindingProxyLookupItems, *in);
  kernel->resources().setBuffer(gpu::kBindingProxyLookupResults, *out);
  gpu::ProxyPush push{};
  push.facePoints = gpu::uint(table.facePoints);
  push.controlPoints = gpu::uint(table.controlPoints);
  push.clusterCount = gpu::uint(table.clusterCount());
  push.baselineDegree = gpu::uint(table.baselineDegree);
  push.baselineSpline = gpu::uint(table.baselineSplineSize);
  Status ran = ctx.submitAndWait([&](VkCommandBuffer cmd) {
    kernel->record(cmd, &push, (count + 63) / 64);
  });
  if (!ran) FAIL(ran.error());
  const std::vector<gpu::ProxyLookupResult> results = out->read<gpu::ProxyLookupResult>();

  LookupCounts counts;
  double worstXi = 0.0;
  for (int n = 0; n < count; ++n) {
    const gpu::ProxyLookupItem& it = items[n];
    const ProxyLookupMode mode =
        it.ids.w == gpu::kProxyLookupBlend ? ProxyLookupMode::Blend : ProxyLookupMode::Nearest;
    const ProxyCurve curve =
        lookupProxyCurve(table, int(it.ids.x), int(it.ids.y), {it.uv.x, it.uv.y},
                         int(it.ids.z), {it.uv.z, it.uv.w}, mode);
    const gpu::ProxyLookupResult& r = results[n];
    CAPTURE(n, it.ids.x, it.ids.y, it.ids.z, it.ids.w, it.uv.x, it.uv.y, it.uv.z, it.uv.w,
            curve.validWeight, r.info.y);
    // float vs double weights (measured 2.4e-7): the kind may differ only right at the ½
    // threshold.
    REQUIRE(std::abs(r.info.y - curve.validWeight) <= 1e-6);
    if (std::abs(curve.validWeight - 0.5) < 1e-6) continue;
    REQUIRE(int(r.info.x) == int(curve.kind));
    ++counts.kinds[int(curve.kind)];
    if (curve.kind == ProxyCurveKind::Fallback) continue;
    if (mode == ProxyLookupMode::Nearest && curve.kind == ProxyCurveKind::Curve)
      ++counts.nearestCurves;
    const Eigen::Vector3d xiIn(it.xiIn.x, it.xiIn.y, it.xiIn.z);
    const Eigen::Vector3d xiOut(it.xiOut.x, it.xiOut.y, it.xiOut.z);
    const Eigen::Vector3d xIn(it.xIn.x, it.xIn.y, it.xIn.z), xOut(it.xOut.x, it.xOut.y, it.xOut.z);
    const ProxySegmentBaseline baseline = proxySegmentBaseline(
        table, int(it.ids.x), heart.elements[it.ids.x], xiIn, xiOut, xIn, xOut);
    // The GLSL polynomial baseline takes q of the world end points, C++ the element's own
    // coordinates at ξ: the two differ only where the end lies on a collapsed face (the
    // coordinates' axis, where θ of a world point is undefined).
    if (baseline.kind == ProxyBaseline::Polynomial || baseline.kind == ProxyBaseline::Spline) {
      bool onAxis = false;
      for (int f = 0; f < 6; ++f)
        if (table.degenerate[it.ids.x * 6 + f])
          onAxis = onAxis || xiIn[faceAxis(f)] == faceSide(f) || xiOut[faceAxis(f)] == faceSide(f);
      if (onAxis) continue;
    }
    const bool coordinates = baseline.kind != ProxyBaseline::XiChord;
    ++counts.baselines[int(baseline.kind)];
    const float ts[4] = {it.t.x, it.t.y, it.t.z, it.t.w};
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d x = xIn + double(ts[i]) * (xOut - xIn);
      const Eigen::Vector3d expected = proxyXi(curve, baseline, ts[i], x);
      const Eigen::Vector3d got(r.xi[i].x, r.xi[i].y, r.xi[i].z);
      CAPTURE(i, ts[i], coordinates, expected.transpose(), got.transpose());
      // Float: centroids are float already; the blend of ≤ 16 curves and the spline add
      // rounding of a few 1e-7 on |ξ| ≤ ~2. The coordinate baselines add float coordinates
      // (λ, μ, θ to ~2e-7 each) times M or ∂G/∂q (up to ~6 ξ per unit λ on the heart).
      // The polynomial's Chebyshev sum adds a few float roundings of terms of order one.
      const double bound = baseline.kind == ProxyBaseline::Polynomial ||
                                   baseline.kind == ProxyBaseline::Spline
                               ? 3e-5
                           : coordinates                              ? 1e-5
                                                                      : 2e-6;
      REQUIRE((got - expected).cwiseAbs().maxCoeff() <= bound);
      worstXi = std::max(worstXi, (got - expected).cwiseAbs().maxCoeff());
    }
    // The stations' Hermite interpolant (core/proxy.h ProxyStations): the same ξ and ξ' at the
    // stations (ξ' through proxyBaselineJet and proxyDeviationDerivative), then weights |w0| + |w2| = 1 on the values and at
    // most 4h/27 each on the tangents. The tangents' float error is relative to their size
    // (and grows towards the coordinates' axis, where q' does), so the bound scales with the
    // largest h|ξ'| where that exceeds 1 (chords next to the heart's apex, whose interpolant
    // reaches far outside the unit cube).
    const ProxyStations stations = proxyStations(curve, baseline, int(it.xiIn.w), xIn, xOut);
    double tangentScale = 1.0;
    for (int j = 0; j < stations.count; ++j)
      tangentScale = std::max(tangentScale,
                              stations.tangent[j].cwiseAbs().maxCoeff() / (stations.count - 1));
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d expected = stations.at(ts[i]);
      const Eigen::Vector3d got(r.stationXi[i].x, r.stationXi[i].y, r.stationXi[i].z);
      CAPTURE(i, ts[i], int(it.xiIn.w), tangentScale, expected.transpose(), got.transpose());
      const double bound = tangentScale * (baseline.kind == ProxyBaseline::Polynomial ||
                                                   baseline.kind == ProxyBaseline::Spline
                                               ? 4e-5
                                           : coordinates ? 1.5e-5
                                                         : 3e-6);
      REQUIRE((got - expected).cwiseAbs().maxCoeff() <= bound);
      ++counts.stationSamples;
    }
  }
  std::printf("proxy lookup (baseline degree %d, spline %d): %d curves, %d affine, %d "
              "fallbacks; baselines %d xi-chord, %d coordinates, %d polynomial, %d spline; "
              "worst |Δξ| %.2e\n",
              table.baselineDegree, table.baselineSplineSize, counts.kinds[0], counts.kinds[1],
              counts.kinds[2], counts.baselines[0], counts.baselines[1], counts.baselines[2],
              counts.baselines[3], worstXi);
  test::requireNoValidationErrors(ctx);
  return counts;
}

}  // namespace

TEST_CASE("Proxy lookup: GLSL blend and nearest equal core/proxy.cpp on seeded segments",
          "[gpu]") {
  const LookupCounts c = compareLookups(tableFor(heartModel()), 20261213);
  // The seeds must reach every branch.
  CHECK(c.kinds[0] > 200);
  CHECK(c.kinds[1] > 10);
  CHECK(c.kinds[2] > 200);
  CHECK(c.nearestCurves > 100);
  CHECK(c.stationSamples > 4 * 1000);
  CHECK(c.baselines[1] > 1000);
}

TEST_CASE("Proxy lookup: GLSL polynomial baseline equals core/proxy.cpp", "[gpu]") {
  const LookupCounts c = compareLookups(tableFor(heartModel(), 5, 0), 20261214);
  CHECK(c.kinds[0] > 200);
  CHECK(c.baselines[2] > 2000);  // every element has it, the apex ones included
  CHECK(c.baselines[1] == 0);
}

TEST_CASE("Proxy lookup: GLSL spline baseline equals core/proxy.cpp", "[gpu]") {
  const LookupCounts c = compareLookups(tableFor(heartModel(), 5, 10), 20261215);
  CHECK(c.kinds[0] + c.kinds[1] > 2000);
  CHECK(c.baselines[3] > 2000);  // the spline wins on every element
  CHECK(c.baselines[2] == 0);
}
