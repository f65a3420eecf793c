// The `proxy` mode on the Vulkan device (lavapipe here): (a) images against the CPU reference
// renderer (runtime/reference_renderer.h) on builtin:heart and a tongue; (b) the 16-proxy blend
// closer to the reference than the seed's nearest proxy; (c) the segment work list against
// per-layer integration, and frame times; (d) every GPU mode follows the classification
// (pre-integrated or sampled). The GLSL lookup against core/proxy.cpp is in
// test_vulkan_proxy_lookup.cpp; the proxy tables (tests/runtime/proxy_test_tables.h) are built
// once per executable.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/element.h"
#include "core/image.h"
#include "core/proxy.h"
#include "formats/resample_grid_build.h"
#include "runtime/gpu_direct.h"
#include "runtime/gpu_proxy.h"
#include "runtime/gpu_resample.h"
#include "runtime/reference_renderer.h"
#include "shaders/shared/proxy.h"
#include "tests/runtime/gpu_test_context.h"
#include "tests/runtime/proxy_test_tables.h"
#include "tests/runtime/silhouette_camera.h"

using namespace xiray;
using test::heartModel;
using test::tableFor;
using test::tongueModel;

namespace {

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

}  // namespace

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

TEST_CASE("Proxy mode: a ray that crosses the epicardium just beyond the base's rim",
          "[gpu][silhouette]") {
  // The demo's view (512², orbit 30,20,0, long axis up). The rays of pixels (166, 123) and
  // (342, 124) pass 1e-4 (in ξ2) above the flat base's rim, crossing the epicardium's surface
  // beyond its edge, and enter through the base 1.8 further on. The face refinement confirmed
  // such a crossing within 1e-4 of the rim and clamped it onto it, so the proxy integrated
  // its curve over the 1.8 outside (off by 0.42 and 0.34; the direct mode, locating every
  // sample, was right). An exterior crossing is now confirmed within 1e-5 of the face, and
  // the segment goes to the Newton fallback.
  VulkanContext& ctx = test::gpuTestContext();
  const Model& model = heartModel();
  OrbitParameters orbit;
  orbit.up = Eigen::Vector3d(-1, 0, 0);
  const Camera camera = orbitCamera(model.bounds(), orbit);
  const TestScene scene = sceneFor(model, "radial_strain", "three-band-context");
  const int size = 512;
  ReferenceRenderer reference(model);
  Result<Image> expected =
      reference.render(camera, size, size, scene.field, scene.tf, ReferenceOptions{});
  REQUIRE(expected.ok());
  Result<std::unique_ptr<ProxyRenderer>> proxy =
      ProxyRenderer::create(ctx, model, scene.field, tableFor(model, 5, 10));
  if (!proxy) FAIL(proxy.error());
  Result<Image> image = (*proxy)->render(camera, size, size, scene.tf, ProxyOptions{});
  if (!image) FAIL(image.error());
  for (auto [px, py] : std::vector<std::pair<int, int>>{{166, 123}, {342, 124}}) {
    const Rgba got = image->at(px, py), want = expected->at(px, py);
    CAPTURE(px, py, got.g, want.g, got.b, want.b);
    CHECK(std::abs(got.g - want.g) <= 0.03);
    CHECK(std::abs(got.b - want.b) <= 0.03);
  }
  const ImageDifference diff = compareImages(*image, *expected, 0.1);
  CAPTURE(diff.rmse, diff.maxAbsError);
  CHECK(diff.maxAbsError <= 0.1);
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

TEST_CASE("Every GPU mode follows the classification: pre-integrated and sampled",
          "[gpu]") {
  // The seed's narrow bands, where the two classifications differ most: each GPU mode's image
  // of one classification matches the reference's of the same one, and not the other's (the
  // kernels are specialised to it, kSpecIntegration).
  VulkanContext& ctx = test::gpuTestContext();
  const Model& model = heartModel();
  const TestScene scene = sceneFor(model, "radial_strain", "three-band");
  const int size = 96;
  const ReferenceRenderer reference(model);
  Result<std::unique_ptr<DirectRenderer>> direct =
      DirectRenderer::create(ctx, model, scene.field);
  if (!direct) FAIL(direct.error());
  Result<std::unique_ptr<ProxyRenderer>> proxy =
      ProxyRenderer::create(ctx, model, scene.field, tableFor(model));
  if (!proxy) FAIL(proxy.error());
  ResampleOptions gridOptions;
  gridOptions.samples = 128;
  Result<ResampleGrid> grid = buildResampleGrid(model, scene.field, gridOptions);
  if (!grid) FAIL(grid.error());
  Result<std::unique_ptr<ResampleRenderer>> resample =
      ResampleRenderer::create(ctx, *grid, model.bounds());
  if (!resample) FAIL(resample.error());
  const IntegrationMethod methods[] = {IntegrationMethod::Preintegrated,
                                       IntegrationMethod::Sampled};
  Image references[2], directs[2], proxies[2], resampled[2];
  for (int m = 0; m < 2; ++m) {
    ReferenceOptions ro;
    ro.integral.method = methods[m];
    Result<Image> r = reference.render(scene.camera, size, size, scene.field, scene.tf, ro);
    DirectOptions dOptions;
    dOptions.integral.method = methods[m];
    Result<Image> d = (*direct)->render(scene.camera, size, size, scene.tf, dOptions);
    ProxyOptions pOptions;
    pOptions.integral.method = methods[m];
    Result<Image> p = (*proxy)->render(scene.camera, size, size, scene.tf, pOptions);
    ResampleRenderOptions sOptions;
    sOptions.integral.method = methods[m];
    Result<Image> g = (*resample)->render(scene.camera, size, size, scene.tf, sOptions);
    for (const Result<Image>* image : {&r, &d, &p, &g})
      if (!*image) FAIL(image->error());
    references[m] = std::move(*r);
    directs[m] = std::move(*d);
    proxies[m] = std::move(*p);
    resampled[m] = std::move(*g);
  }
  const double between = compareImages(references[0], references[1], 1.0).rmse;
  for (int m = 0; m < 2; ++m) {
    const double directSame = compareImages(directs[m], references[m], 1.0).rmse;
    const double directOther = compareImages(directs[m], references[1 - m], 1.0).rmse;
    const double proxySame = compareImages(proxies[m], references[m], 1.0).rmse;
    const double proxyOther = compareImages(proxies[m], references[1 - m], 1.0).rmse;
    const double resampleSame = compareImages(resampled[m], references[m], 1.0).rmse;
    CAPTURE(integrationMethodName(methods[m]), between, directSame, directOther, proxySame,
            proxyOther, resampleSame);
    std::printf("%s: reference vs the other classification RMSE %.2g; direct %.2g (other "
                "%.2g), proxy %.2g (other %.2g), resample 128³ %.2g\n",
                integrationMethodName(methods[m]), between, directSame, directOther, proxySame,
                proxyOther, resampleSame);
    // Direct is the reference's mapping in float (RMSE ~4e-6); the proxy's own mapping error
    // (~1.5e-3 with the test table) is of the order of the classifications' difference, so it
    // is compared with its distance to the other one (measured 3.4e-3 against 1.3e-2). The
    // 128³ grid blurs the bands where they touch the walls (the blue cup meets the
    // endocardium at the base): measured 0.039, a bound for the resample kernels' own
    // classification, not their accuracy.
    CHECK(directSame <= 0.05 * between);
    CHECK(directOther >= 0.5 * between);
    CHECK(proxySame <= 0.6 * proxyOther);
    CHECK(resampleSame <= 0.05);
  }
  // The resample kernels differ as the reference's classifications do.
  CHECK(compareImages(resampled[0], resampled[1], 1.0).rmse >= 0.3 * between);
  test::requireNoValidationErrors(ctx);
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
