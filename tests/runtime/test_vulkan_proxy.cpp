// The `proxy` mode on the Vulkan device (lavapipe here): (a) the GLSL lookup
// (shaders/proxy.glsl) against core/proxy.cpp lookupProxyCurve + proxyXi on seeded segments;
// (b) images against the CPU reference renderer (runtime/reference_renderer.h) on builtin:heart
// and a tongue; (c) the 16-proxy blend closer to the reference than the seed's nearest proxy.
// Proxy tables come from precomputeProxyTable (k = 5, C = 8) once per executable.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/check.h"
#include "core/element.h"
#include "core/image.h"
#include "core/proxy.h"
#include "formats/resample_grid_build.h"
#include "precompute/proxy_precompute.h"
#include "runtime/gpu_direct.h"
#include "runtime/gpu_proxy.h"
#include "runtime/gpu_resample.h"
#include "runtime/reference_renderer.h"
#include "shaders/shared/proxy.h"
#include "tests/runtime/gpu_test_context.h"
#include "tests/runtime/silhouette_camera.h"

using namespace xiray;

namespace {

// k = 5, C = 8 (the defaults); M = 16 continuation steps instead of 64 (the control points are
// traced stations either way, M only sets the continuation's step) and a fixed cut of K = 4096
// clusters instead of the automatic search, so that a table costs seconds, not a minute.
// `baselineDegree` and `baselineSpline` 0: the ξ-chord and affine coordinate baselines (so that
// the blend, not the baseline, carries the accuracy); otherwise the fitted baselines with a
// tolerance of 1e-5, so that proxies sit on top (at the default 1e-3 the heart's elements are
// all affine).
ProxyTable precomputeTestTable(const Model& model, int baselineDegree, int baselineSpline) {
  ProxyPrecomputeOptions o;
  o.trace.baselineDegree = baselineDegree;
  o.trace.baselineSpline = baselineSpline;
  if (baselineDegree > 0 || baselineSpline > 0) o.trace.tolerance = 1e-5;
  o.trace.steps = 16;
  o.cluster.mode = ClusterMode::Fixed;
  o.cluster.clusters = 4096;
  o.progress = false;
  o.threads = 2;
  ProxyPrecomputeReport report;
  const auto start = std::chrono::steady_clock::now();
  Result<ProxyTable> t = precomputeProxyTable(model, o, &report);
  if (!t) FAIL(t.error());
  std::printf("proxy table for %s: %zu valid of %zu proxies, K = %zu, max cluster error %.4f, "
              "%.1f s\n",
              model.name.c_str(), report.validProxies, report.proxies, report.clusters,
              report.maxClusterError,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return std::move(*t);
}

const Model& heartModel() {
  static const Model m = [] {
    Result<Model> r = makeBuiltinModel("heart");
    XIRAY_CHECK(r.ok());
    return std::move(*r);
  }();
  return m;
}

// The tongue's fields are nodal tricubic (Bernstein) fields, which the GPU packer does not
// take yet (runtime/gpu_model.h): the test adds a 9×9×9 grid copy of component 0 of its first
// field, and every renderer (the reference included) samples that copy.
Model tongueWithGridField(const std::string& name) {
  Result<Model> r = makeBuiltinModel(name);
  XIRAY_CHECK(r.ok());
  Model m = std::move(*r);
  XIRAY_CHECK(!m.fields.empty());
  const Field& source = m.fields[0];
  Field grid;
  grid.name = "fibre_grid";
  grid.components = 1;
  grid.representation = FieldRepresentation::Grid;
  std::vector<double> value(source.components);
  for (int e = 0; e < static_cast<int>(m.elements.size()); ++e) {
    GridSamples g;
    g.n = {9, 9, 9};
    for (int c = 0; c < 9; ++c)
      for (int b = 0; b < 9; ++b)
        for (int a = 0; a < 9; ++a) {
          XIRAY_CHECK(source.evaluate(e, Eigen::Vector3d(a / 8.0, b / 8.0, c / 8.0), value.data()));
          g.values.push_back(value[0]);
        }
    grid.grid.push_back(std::move(g));
  }
  m.fields.push_back(std::move(grid));
  return m;
}

const Model& tongueModel(const std::string& name) {
  static std::map<std::string, Model> models;
  auto it = models.find(name);
  if (it == models.end()) it = models.emplace(name, tongueWithGridField(name)).first;
  return it->second;
}

const ProxyTable& tableFor(const Model& model, int baselineDegree = 0, int baselineSpline = 0) {
  static std::map<std::tuple<const Model*, int, int>, ProxyTable> tables;
  const auto key = std::make_tuple(&model, baselineDegree, baselineSpline);
  auto it = tables.find(key);
  if (it == tables.end())
    it = tables.emplace(key, precomputeTestTable(model, baselineDegree, baselineSpline)).first;
  return it->second;
}

struct ModeErrors {
  ImageDifference blend, nearest, direct;
  ProxyStatistics blendStats, nearestStats;
};

// Renders `model` in the reference, direct and proxy (blend, nearest) modes and compares.
// The camera (orbit 35°, 25°), field and transfer function of the image tests.
struct TestScene {
  Camera camera;
  ScalarFieldRef field;
  TransferFunction tf;
};
TestScene sceneFor(const Model& model, const char* fieldSpec, const char* preset) {
  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  TestScene scene{orbitCamera(model.bounds(), orbit), {}, {}};
  Result<ScalarFieldRef> field = resolveScalarField(model, fieldSpec);
  if (!field) FAIL(field.error());
  Result<TransferFunction> tf = transferFunctionPreset(preset);
  if (!tf) FAIL(tf.error());
  scene.field = *field;
  scene.tf = *tf;
  return scene;
}

ModeErrors renderAndCompare(const Model& model, const char* fieldSpec, const char* preset,
                            int size, int baselineDegree = 0, int baselineSpline = 0) {
  VulkanContext& ctx = test::gpuTestContext();
  const TestScene scene = sceneFor(model, fieldSpec, preset);
  const Camera& camera = scene.camera;
  const ScalarFieldRef* field = &scene.field;
  const TransferFunction* tf = &scene.tf;

  ReferenceRenderer reference(model);
  Result<Image> expected = reference.render(camera, size, size, *field, *tf, ReferenceOptions{});
  if (!expected) FAIL(expected.error());

  // Direct and proxy both peel the inflated exterior surface (runtime/depth_peeling.h) by
  // default: the same silhouettes, so the two differ by their mapping only.
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, model, *field);
  if (!direct) FAIL(direct.error());
  Result<Image> directImage = (*direct)->render(camera, size, size, *tf, DirectOptions{});
  if (!directImage) FAIL(directImage.error());

  Result<std::unique_ptr<ProxyRenderer>> proxy =
      ProxyRenderer::create(ctx, model, *field, tableFor(model, baselineDegree, baselineSpline));
  if (!proxy) FAIL(proxy.error());
  ModeErrors out;
  ProxyOptions options;
  Result<Image> blend = (*proxy)->render(camera, size, size, *tf, options, &out.blendStats);
  if (!blend) FAIL(blend.error());
  options.lookup = ProxyLookupMode::Nearest;
  Result<Image> nearest = (*proxy)->render(camera, size, size, *tf, options, &out.nearestStats);
  if (!nearest) FAIL(nearest.error());

  out.blend = compareImages(*blend, *expected, 0.05, true);
  out.nearest = compareImages(*nearest, *expected, 0.05, true);
  out.direct = compareImages(*directImage, *expected, 0.05, true);
  const auto line = [&](const char* mode, const ImageDifference& d, const ProxyStatistics* s) {
    std::printf("%-8s vs reference, %s %s / %s, %dx%d: RMSE %.4f, max %.3f, %.2f %% > 0.05",
                mode, model.name.c_str(), fieldSpec, preset, size, size, d.rmse, d.maxAbsError,
                100.0 * d.fractionAboveThreshold);
    if (s)
      std::printf("; %lld segments, %.2f %% fallback, %lld samples, peel %.2f ms, integrate "
                  "%.2f ms",
                  (long long)s->segments, 100.0 * s->fallbackFraction(), (long long)s->samples,
                  s->peelMs, s->integrateMs);
    std::printf("\n");
  };
  line("direct", out.direct, nullptr);
  line("blend", out.blend, &out.blendStats);
  line("nearest", out.nearest, &out.nearestStats);
  return out;
}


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

TEST_CASE("Proxy mode: refuses a table of other geometry", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const Model& heart = heartModel();
  Result<ScalarFieldRef> field = resolveScalarField(heart, "circumferential_strain");
  REQUIRE(field.ok());
  ProxyTable table = tableFor(heart);
  table.modelHash = "fnv1a64:0000000000000000";
  Result<std::unique_ptr<ProxyRenderer>> r = ProxyRenderer::create(ctx, heart, *field, table);
  REQUIRE_FALSE(r.ok());
  CAPTURE(r.error());
  CHECK(r.error().find("fnv1a64:0000000000000000") != std::string::npos);
  table = tableFor(heart);
  table.cluster[7] = static_cast<uint32_t>(table.clusterCount());
  r = ProxyRenderer::create(ctx, heart, *field, table);
  REQUIRE_FALSE(r.ok());
  CAPTURE(r.error());
  CHECK(r.error().find("not below K") != std::string::npos);
}

TEST_CASE("Proxy mode: 128² heart matches the CPU reference; blend beats nearest", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ModeErrors e = renderAndCompare(heartModel(), "circumferential_strain", "cool-warm", 128);
  CAPTURE(e.blend.rmse, e.blend.maxAbsError, e.blend.fractionAboveThreshold, e.nearest.rmse,
          e.direct.rmse, e.blendStats.segments, e.blendStats.fallbackSegments,
          e.nearestStats.fallbackSegments, e.blendStats.samples);
  REQUIRE(e.blendStats.samples > 10000);
  REQUIRE(e.blendStats.segments > 1000);
  REQUIRE(e.blendStats.peelMs > 0.0);
  REQUIRE(e.blendStats.integrateMs > 0.0);
  // Stated thresholds (k = 5, C = 8, K = 4096, float; measured RMSE 0.0008, max 0.015, 1.9 %
  // fallback): RMSE over RGBA <= 0.0015 and no pixel off by more than 0.05 in some channel (on
  // the flat peeling, before the inflated one, 2 rays that enter the endocardium below the base
  // and leave through the base face next to its rim got no fragment: RMSE 0.0039, 3 pixels);
  // fallbacks below 2.5 % of the segments: the heart's invalid proxies (the collapsed apex and
  // chords that leave the element, 0.7 %) and the segments with an unconfirmed end next to the
  // exterior surface (runtime/gpu_proxy.h "Silhouettes").
  REQUIRE(e.blend.rmse <= 0.0015);
  REQUIRE(e.blend.fractionAboveThreshold == 0.0);
  REQUIRE(e.blendStats.fallbackFraction() < 0.025);
  // (c) the blend is closer to the reference than the seed's nearest proxy.
  REQUIRE(e.blend.rmse < e.nearest.rmse);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Proxy mode: with the fitted baselines the 128² heart is as close as direct",
          "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ModeErrors e =
      renderAndCompare(heartModel(), "circumferential_strain", "cool-warm", 128, 5, 10);
  CAPTURE(e.blend.rmse, e.blend.maxAbsError, e.nearest.rmse, e.direct.rmse,
          e.blendStats.segments, e.blendStats.fallbackSegments, e.blendStats.samples);
  REQUIRE(e.blendStats.samples > 10000);
  // On the same (inflated) peeling as direct's, the image is as close to the reference as
  // direct's (on the flat peeling both had RMSE 0.0014, its silhouettes; the ξ-chord/coordinate
  // table's 0.0016).
  std::printf("fitted baselines, 128² heart RMSE vs reference: blend %.2g, nearest %.2g, "
              "direct %.2g\n", e.blend.rmse, e.nearest.rmse, e.direct.rmse);
  REQUIRE(e.blend.rmse <= 1.1 * e.direct.rmse + 5e-5);
  REQUIRE(e.nearest.rmse <= 1.1 * e.direct.rmse + 5e-5);
  // Measured 1.4 %: 0.11 % lookup fallbacks, the rest segments with an unconfirmed end next to
  // the exterior surface (runtime/gpu_proxy.h "Silhouettes").
  REQUIRE(e.blendStats.fallbackFraction() < 0.02);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Proxy mode: the blend beats resample at 256³ on the 128² heart", "[gpu][slow]") {
  // docs/design.md §9 / issue 6: at the same camera, field and size, proxy (blend) must be
  // closer to the reference than resample at 256³ (and than nearest).
  VulkanContext& ctx = test::gpuTestContext();
  const Model& heart = heartModel();
  const int size = 128;
  const ModeErrors e = renderAndCompare(heart, "circumferential_strain", "cool-warm", size);
  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  const Camera camera = orbitCamera(heart.bounds(), orbit);
  Result<ScalarFieldRef> field = resolveScalarField(heart, "circumferential_strain");
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset("cool-warm");
  REQUIRE(tf.ok());
  Result<std::pair<double, double>> range = scalarFieldRange(heart, *field);
  REQUIRE(range.ok());
  ReferenceRenderer reference(heart);
  Result<Image> expected = reference.render(camera, size, size, *field, *tf, ReferenceOptions{});
  REQUIRE(expected.ok());
  ResampleOptions options;
  options.samples = 256;
  options.progress = false;
  Result<ResampleGrid> grid = buildResampleGrid(heart, *field, options);
  if (!grid) FAIL(grid.error());
  Result<std::unique_ptr<ResampleRenderer>> renderer =
      ResampleRenderer::create(ctx, *grid, heart.bounds());
  if (!renderer) FAIL(renderer.error());
  Result<Image> image = (*renderer)->render(camera, size, size,
                                            tf->rescaledTo(range->first, range->second),
                                            ResampleRenderOptions{});
  if (!image) FAIL(image.error());
  const ImageDifference resample = compareImages(*image, *expected, 0.05, true);
  CAPTURE(e.blend.rmse, e.nearest.rmse, resample.rmse);
  std::printf("128² heart RMSE vs reference: blend %.5f, nearest %.5f, resample 256³ %.5f\n",
              e.blend.rmse, e.nearest.rmse, resample.rmse);
  CHECK(e.blend.rmse < resample.rmse);
  CHECK(e.blend.rmse < e.nearest.rmse);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Proxy mode: rays that graze the exterior surface match the reference",
          "[gpu][silhouette]") {
  // The direct mode's case (tests/runtime/test_vulkan_direct.cpp) for the proxy mode, which
  // peels the same inflated exterior surface (runtime/gpu_proxy.h "Silhouettes"), with the
  // fitted baselines, whose lookup error (RMSE ~1e-5 on the 128² heart) leaves the
  // silhouettes: no pixel off by more than 0.1 (measured RMSE 2.2e-4 and 2.4e-4). The flat
  // peeling, on the same table, loses rays that graze the surface (3 heart and 2 tongue:2
  // pixels here, RMSE 0.002 and 0.0037; 19 heart pixels at 512²); the inflated one, while the
  // proxy took unconfirmed interior ends at face value and sampled its curves outside the
  // element, had 13 heart pixels at 512² and 0.17 on one tongue:2 pixel at 64² (orbit 35,25,
  // the 64² tongue:2 case).
  VulkanContext& ctx = test::gpuTestContext();
  struct Case {
    const Model* model;
    const char *spec, *preset;
    int size;
  };
  for (const Case& c : {Case{&heartModel(), "radial_strain", "three-band", 256},
                        Case{&tongueModel("tongue:2"), "fibre_grid", "cool-warm", 128}}) {
    const Model& model = *c.model;
    CAPTURE(model.name, c.spec, c.preset, c.size);
    const Camera camera = test::silhouetteCamera(model);
    const TestScene scene = sceneFor(model, c.spec, c.preset);
    ReferenceRenderer reference(model);
    Result<Image> expected =
        reference.render(camera, c.size, c.size, scene.field, scene.tf, ReferenceOptions{});
    REQUIRE(expected.ok());
    long above[2] = {0, 0};  // the default (inflated) peeling, the flat one
    for (int flat = 0; flat < 2; ++flat) {
      // The flat peeling at the coarser tessellation of before (17; the automatic one's
      // finer triangles lie closer to the faces and lose fewer rays).
      Result<std::unique_ptr<ProxyRenderer>> proxy =
          flat ? ProxyRenderer::create(ctx, model, scene.field, tableFor(model, 5, 10),
                                       DepthPeelingOptions{.tessellation = 17})
               : ProxyRenderer::create(ctx, model, scene.field, tableFor(model, 5, 10));
      if (!proxy) FAIL(proxy.error());
      ProxyStatistics stats;
      Result<Image> image =
          (*proxy)->render(camera, c.size, c.size, scene.tf, ProxyOptions{}, &stats);
      if (!image) FAIL(image.error());
      const ImageDifference diff = compareImages(*image, *expected, 0.1);
      above[flat] = std::lround(diff.fractionAboveThreshold * c.size * c.size);
      std::printf("proxy (%s peeling) vs reference, %s %s / %s, %dx%d, orbit 30,20: RMSE %.2g, "
                  "max %.3f, %ld pixels > 0.1; %lld segments, %.2f %% fallback\n",
                  flat ? "flat" : "inflated", model.name.c_str(), c.spec, c.preset, c.size,
                  c.size, diff.rmse, diff.maxAbsError, above[flat], (long long)stats.segments,
                  100.0 * stats.fallbackFraction());
      if (flat) continue;
      CAPTURE(diff.rmse, diff.maxAbsError, stats.fallbackSegments, stats.segments);
      CHECK(above[0] == 0);
      CHECK(diff.maxAbsError <= 0.1);
      CHECK(diff.rmse <= 5e-4);
      CHECK(stats.fallbackFraction() < 0.03);
    }
    // The view has silhouette rays that the flat peeling loses.
    CHECK(above[1] > 0);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Proxy mode: 64² tongue:2 matches the CPU reference; blend beats nearest", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ModeErrors e = renderAndCompare(tongueModel("tongue:2"), "fibre_grid", "cool-warm", 64);
  CAPTURE(e.blend.rmse, e.blend.maxAbsError, e.blend.fractionAboveThreshold, e.nearest.rmse,
          e.direct.rmse, e.blendStats.segments, e.blendStats.fallbackSegments,
          e.blendStats.samples);
  REQUIRE(e.blendStats.samples > 10000);
  // Stated thresholds (k = 5, C = 8, K = 4096, float; measured RMSE 0.00016, 0.7 % fallback):
  // RMSE <= 0.0004, no pixel off by more than 0.05, fallbacks below 1 % (the tongue has no
  // collapsed faces: they are the segments with an unconfirmed end next to the exterior
  // surface, runtime/gpu_proxy.h "Silhouettes"; one such end, on an interior face's extension,
  // taken at face value put a pixel 0.17 off, RMSE 0.0021).
  REQUIRE(e.blend.rmse <= 0.0004);
  REQUIRE(e.blend.fractionAboveThreshold == 0.0);
  REQUIRE(e.blendStats.fallbackFraction() < 0.01);
  REQUIRE(e.blend.rmse < e.nearest.rmse);
  test::requireNoValidationErrors(ctx);
}

namespace {

// Renders `model` per pixel in every layer and over the segment work list
// (runtime/segment_list.h), proxy (with the table's stations and with stations forced on
// every other element, so both sampling paths run) and direct, and requires the same images
// and sample counts.
// Returns the direct mode's segments that took the retry pass (DirectStatistics::retrySegments).
int64_t requireWorkListEqualsPerLayer(const Model& model, const char* fieldSpec,
                                      const char* preset, int size) {
  VulkanContext& ctx = test::gpuTestContext();
  const TestScene scene = sceneFor(model, fieldSpec, preset);
  const Camera& camera = scene.camera;
  const ScalarFieldRef* field = &scene.field;
  const TransferFunction* tf = &scene.tf;
  ProxyTable mixed = tableFor(model, 5, 10);
  mixed.stations.assign(mixed.elementCount, 0);
  for (int e = 0; e < mixed.elementCount; e += 2) mixed.stations[e] = 6;
  const ProxyTable* tables[] = {&tableFor(model, 5, 10), &mixed};
  for (const ProxyTable* table : tables) {
    Result<std::unique_ptr<ProxyRenderer>> proxy =
        ProxyRenderer::create(ctx, model, *field, *table);
    if (!proxy) FAIL(proxy.error());
    ProxyOptions options;
    ProxyStatistics listStats, layerStats;
    Result<Image> list = (*proxy)->render(camera, size, size, *tf, options, &listStats);
    options.workList = false;
    Result<Image> layers = (*proxy)->render(camera, size, size, *tf, options, &layerStats);
    if (!list) FAIL(list.error());
    if (!layers) FAIL(layers.error());
    const ImageDifference d = compareImages(*list, *layers, 1e-5, true);
    std::printf("proxy work list vs per layer, %s %dx%d (%s stations): max %.2e, %lld segments, "
                "%lld fallbacks, %lld samples\n",
                model.name.c_str(), size, size, table == &mixed ? "mixed" : "table's",
                d.maxAbsError, (long long)listStats.segments,
                (long long)listStats.fallbackSegments, (long long)listStats.samples);
    CAPTURE(d.maxAbsError, listStats.samples, layerStats.samples);
    REQUIRE(listStats.samples > 1000);
    REQUIRE(d.maxAbsError <= 1e-5);
    REQUIRE(listStats.samples == layerStats.samples);
    REQUIRE(listStats.segments == layerStats.segments);
    REQUIRE(listStats.fallbackSegments == layerStats.fallbackSegments);
  }
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, model, *field);
  if (!direct) FAIL(direct.error());
  DirectOptions options;
  DirectStatistics listStats, layerStats;
  Result<Image> list = (*direct)->render(camera, size, size, *tf, options, &listStats);
  options.workList = false;
  Result<Image> layers = (*direct)->render(camera, size, size, *tf, options, &layerStats);
  if (!list) FAIL(list.error());
  if (!layers) FAIL(layers.error());
  const ImageDifference d = compareImages(*list, *layers, 1e-5, true);
  std::printf("direct work list vs per layer, %s %dx%d: max %.2e, %lld retry segments, %lld "
              "samples\n",
              model.name.c_str(), size, size, d.maxAbsError, (long long)listStats.retrySegments,
              (long long)listStats.samples);
  CAPTURE(d.maxAbsError, listStats.samples, layerStats.samples, listStats.retrySegments);
  REQUIRE(listStats.samples > 1000);
  REQUIRE(d.maxAbsError <= 1e-5);
  REQUIRE(listStats.samples == layerStats.samples);
  // The retry pass places the samples the inline retry places.
  REQUIRE(listStats.samplesOutside == layerStats.samplesOutside);
  REQUIRE(listStats.newtonFailures == layerStats.newtonFailures);
  REQUIRE(layerStats.retrySegments == 0);
  test::requireNoValidationErrors(ctx);
  return listStats.retrySegments;
}

}  // namespace

TEST_CASE("Segment work list: the same images as per-layer integration, heart and tongue",
          "[gpu]") {
  // The heart's direct mode takes the retry pass (shaders/direct.comp XIRAY_DIRECT_RETRY).
  REQUIRE(requireWorkListEqualsPerLayer(heartModel(), "radial_strain", "three-band", 96) > 0);
  requireWorkListEqualsPerLayer(tongueModel("tongue:2"), "fibre_grid", "cool-warm", 64);
}

TEST_CASE("Proxy mode: 64² full builtin:tongue matches the CPU reference", "[gpu][slow]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ModeErrors e = renderAndCompare(tongueModel("tongue"), "fibre_grid", "cool-warm", 64);
  CAPTURE(e.blend.rmse, e.blend.maxAbsError, e.blend.fractionAboveThreshold, e.nearest.rmse,
          e.blendStats.fallbackSegments, e.blendStats.segments);
  // Stated thresholds (measured RMSE 0.0001, max 0.002, 0.8 % fallback): RMSE <= 0.002, no
  // pixel off by more than 0.05, fallbacks below 5 %.
  REQUIRE(e.blend.rmse <= 0.002);
  REQUIRE(e.blend.fractionAboveThreshold == 0.0);
  REQUIRE(e.blendStats.fallbackFraction() < 0.05);
  REQUIRE(e.blend.rmse < e.nearest.rmse);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Proxy mode: frame times of direct and proxy at 128² and 512²", "[gpu][slow]") {
  VulkanContext& ctx = test::gpuTestContext();
  const Model& heart = heartModel();
  Result<ScalarFieldRef> field = resolveScalarField(heart, "circumferential_strain");
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset("cool-warm");
  REQUIRE(tf.ok());
  const Camera camera = orbitCamera(heart.bounds(), OrbitParameters{});
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, heart, *field);
  Result<std::unique_ptr<ProxyRenderer>> proxy =
      ProxyRenderer::create(ctx, heart, *field, tableFor(heart));
  if (!direct) FAIL(direct.error());
  if (!proxy) FAIL(proxy.error());
  const auto seconds = [](auto&& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  for (int size : {128, 512}) {
    DirectStatistics ds;
    ProxyStatistics ps;
    double directS = 1e30, proxyS = 1e30;
    for (int repeat = 0; repeat < 2; ++repeat) {  // the best of two (the machine is shared)
      directS = std::min(directS, seconds([&] {
        REQUIRE((*direct)->render(camera, size, size, *tf, DirectOptions{}, &ds).ok());
      }));
      proxyS = std::min(proxyS, seconds([&] {
        REQUIRE((*proxy)->render(camera, size, size, *tf, ProxyOptions{}, &ps).ok());
      }));
    }
    const double directIntegrate = ds.peel.consumerMs(), directPeel = ds.peel.peelMs();
    std::printf("%dx%d heart: direct %.1f ms (peel %.1f, integrate %.1f GPU ms), proxy %.1f ms "
                "(peel %.1f, integrate %.1f GPU ms, %.2f %% fallback segments)\n",
                size, size, 1e3 * directS, directPeel, directIntegrate, 1e3 * proxyS,
                ps.peelMs, ps.integrateMs, 100.0 * ps.fallbackFraction());
    // The same sample positions in both modes: the counts agree but for fallback failures
    // and silhouette pixels.
    CAPTURE(ds.samples, ps.samples);
    REQUIRE(std::abs(double(ds.samples - ps.samples)) <= 0.02 * double(ds.samples));
  }
  test::requireNoValidationErrors(ctx);
}
