// The `direct` mode on the Vulkan device (lavapipe here) against the CPU reference renderer
// (runtime/reference_renderer.h) on builtin:heart: same camera, field, transfer function and
// sample positions; the difference is the float Newton and the peeling's silhouettes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/image.h"
#include "core/segments.h"
#include "formats/model_io.h"
#include "runtime/depth_peeling.h"
#include "runtime/gpu_direct.h"
#include "runtime/gpu_model.h"
#include "runtime/reference_renderer.h"
#include "tests/runtime/gpu_test_context.h"
#include "tests/runtime/silhouette_camera.h"

using namespace xiray;

namespace {

// Renders `spec` with `preset` in the reference and the direct mode at size² and checks the
// stated thresholds.
void checkDirectAgainstReference(VulkanContext& ctx, const Model& model, const Camera& camera,
                                 const char* spec, const char* preset, int size) {
  CAPTURE(model.name, spec, preset);
  Result<ScalarFieldRef> field = resolveScalarField(model, spec);
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset(preset);
  REQUIRE(tf.ok());

  ReferenceRenderer reference(model);
  ReferenceOptions refOptions;
  Result<Image> expected = reference.render(camera, size, size, *field, *tf, refOptions);
  REQUIRE(expected.ok());

  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, model, *field);
  if (!direct) FAIL(direct.error());
  DirectStatistics stats;
  Result<Image> image = (*direct)->render(camera, size, size, *tf, DirectOptions{}, &stats);
  if (!image) FAIL(image.error());

  const ImageDifference diff = compareImages(*image, *expected, 0.05, true);
  CAPTURE(diff.rmse, diff.maxAbsError, diff.fractionAboveThreshold, stats.samples,
          stats.newtonFailures, stats.peel.layers);
  std::printf("direct vs reference, %s %s / %s, %dx%d: RMSE %.4f, max %.3f, %.2f %% of pixels "
              "> 0.05; %lld samples, %lld Newton failures, %d layers\n",
              model.name.c_str(), spec, preset, size, size, diff.rmse, diff.maxAbsError,
              100.0 * diff.fractionAboveThreshold, (long long)stats.samples,
              (long long)stats.newtonFailures, stats.peel.layers);
  // Stated thresholds (float Newton): RMSE over RGBA <= 0.02 and at most 1 % of the pixels off
  // by more than 0.05 in some channel; Newton fails on at most 0.01 % of the samples (measured
  // 0.005 % at most; the samples between the inflated exterior surface and the elements are
  // DirectStatistics::samplesOutside, not failures).
  REQUIRE(stats.samples > 10000);
  REQUIRE(stats.newtonFailures <= stats.samples / 10000);
  // Newton from the ray-coherence predictor: about 1.4 iterations per sample on the CPU.
  CAPTURE(stats.newtonIterations);
  REQUIRE(stats.newtonIterations >= stats.samples / 2);
  REQUIRE(stats.newtonIterations <= 8 * stats.samples);
  REQUIRE(diff.rmse <= 0.02);
  REQUIRE(diff.fractionAboveThreshold <= 0.01);
}

Camera testCamera(const Model& model) {
  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  return orbitCamera(model.bounds(), orbit);
}

// builtin:heart (prolate spheroidal) and builtin:tongue:2 (rectangular cartesian, moved beside
// the heart) in one model without fields: no single coordinate system to specialise to.
Model mixedCoordinateModel() {
  Result<Model> heart = makeBuiltinModel("heart");
  Result<Model> tongue = makeBuiltinModel("tongue:2");
  REQUIRE(heart.ok());
  REQUIRE(tongue.ok());
  Model mixed;
  mixed.name = "heart+tongue:2";
  mixed.elements = heart->elements;
  const double shift = heart->bounds().hi.x() - tongue->bounds().lo.x() + 10.0;
  for (const Element& e : tongue->elements) {
    BernsteinVolume geometry = e.geometry();
    std::span<double> c = geometry.coeffs();
    for (size_t n = 0; n < c.size(); n += 3) c[n] += shift;
    mixed.elements.emplace_back(e.coordinates(), std::move(geometry));
  }
  return mixed;
}

// modelSpecialisations of `model` with the field `spec` as (coordinates, field kind).
std::pair<uint32_t, uint32_t> specialisationsOf(const Model& model, const char* spec,
                                                uint32_t* components = nullptr,
                                                uint32_t* degrees = nullptr,
                                                uint32_t* fieldSize = nullptr) {
  Result<ScalarFieldRef> field = resolveScalarField(model, spec);
  REQUIRE(field.ok());
  Result<GpuModelData> data = packModel(model, &*field);
  REQUIRE(data.ok());
  const std::vector<Specialisation> s = modelSpecialisations(data->elements);
  REQUIRE(s.size() == 5);
  REQUIRE(s[0].id == gpu::kSpecCoordinates);
  REQUIRE(s[1].id == gpu::kSpecFieldKind);
  REQUIRE(s[2].id == gpu::kSpecFieldComponents);
  REQUIRE(s[3].id == gpu::kSpecDegrees);
  REQUIRE(s[4].id == gpu::kSpecFieldSize);
  if (components) *components = s[2].value;
  if (degrees) *degrees = s[3].value;
  if (fieldSize) *fieldSize = s[4].value;
  return {s[0].value, s[1].value};
}

// The direct mode's image (default options) and the CPU reference's of `model` at size².
std::pair<Image, Image> directAndReference(VulkanContext& ctx, const Model& model,
                                           const Camera& camera, int size,
                                           const ScalarFieldRef& field,
                                           const TransferFunction& tf) {
  ReferenceRenderer reference(model);
  Result<Image> expected = reference.render(camera, size, size, field, tf, ReferenceOptions{});
  if (!expected) FAIL(expected.error());
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, model, field);
  if (!direct) FAIL(direct.error());
  Result<Image> image = (*direct)->render(camera, size, size, tf, DirectOptions{});
  if (!image) FAIL(image.error());
  return {std::move(*image), std::move(*expected)};
}

double largestChannelError(const Rgba& a, const Rgba& b) {
  return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b),
                   std::abs(a.a - b.a)});
}

// Every pixel's peeled layers (16 at most) of `model` at size², the inflated peeling of the
// direct mode (runtime/depth_peeling.h LayerRecorder).
std::vector<std::vector<gpu::LayerRecord>> peeledLayers(VulkanContext& ctx, const Model& model,
                                                        const Camera& camera, int size) {
  Result<std::unique_ptr<DepthPeeler>> peeler =
      DepthPeeler::create(ctx, model, DepthPeelingOptions{.inflateBoundary = true});
  if (!peeler) FAIL(peeler.error());
  Result<std::unique_ptr<LayerRecorder>> recorder =
      LayerRecorder::create(ctx, **peeler, camera, size, size, 16);
  if (!recorder) FAIL(recorder.error());
  if (Result<PeelStatistics> peel = (*peeler)->peel(camera, size, size, **recorder); !peel)
    FAIL(peel.error());
  return (*recorder)->lists();
}

}  // namespace

TEST_CASE("Kernel specialisations: the model's coordinate system, field kind and degrees, "
          "generic when elements differ", "[gpu]") {
  Result<Model> heart = makeBuiltinModel("heart");
  Result<Model> tongue = makeBuiltinModel("tongue:2");
  REQUIRE(heart.ok());
  REQUIRE(tongue.ok());
  using P = std::pair<uint32_t, uint32_t>;
  CHECK(specialisationsOf(*heart, "radial_strain") == P{gpu::kCoordinateProlate, gpu::kFieldGrid});
  CHECK(specialisationsOf(*heart, "fibre_angle") ==
        P{gpu::kCoordinateProlate, gpu::kFieldBernstein});
  CHECK(specialisationsOf(*heart, "xi3") == P{gpu::kCoordinateProlate, gpu::kFieldXi});
  CHECK(specialisationsOf(*heart, "detJ") == P{gpu::kCoordinateProlate, gpu::kFieldDetJ});
  CHECK(specialisationsOf(*tongue, "fibre_longitudinal[2]") ==
        P{gpu::kCoordinateRectangular, gpu::kFieldBernstein});
  CHECK(specialisationsOf(mixedCoordinateModel(), "xi3") == P{gpu::kSpecGeneric, gpu::kFieldXi});
  // Values per field point: one for a stored scalar or one component, three for a magnitude
  // (the one-component kernels keep a scalar accumulator, shaders/grid_field.glsl); none to
  // specialise to for ξ and det J.
  uint32_t components = 0;
  specialisationsOf(*heart, "radial_strain", &components);
  CHECK(components == 1u);
  specialisationsOf(*tongue, "fibre_transverse:magnitude", &components);
  CHECK(components == 3u);
  specialisationsOf(*heart, "xi3", &components);
  CHECK(components == gpu::kSpecGeneric);
  // Degrees p1 | p2 << 4 | p3 << 8: the heart's bicubic-linear elements, the tongue's tricubic
  // ones; the mixed model's differ (its kernels read them per element: the generic loops of
  // shaders/element.glsl, which the mixed-model render below checks against the reference).
  uint32_t degrees = 0;
  specialisationsOf(*heart, "radial_strain", &components, &degrees);
  CHECK(degrees == (3u | 3u << 4 | 1u << 8));
  specialisationsOf(*tongue, "fibre_longitudinal[2]", &components, &degrees);
  CHECK(degrees == (3u | 3u << 4 | 3u << 8));
  specialisationsOf(mixedCoordinateModel(), "xi3", &components, &degrees);
  CHECK(degrees == gpu::kSpecGeneric);
  // Field sizes n1 | n2 << 8 | n3 << 16: the tongue's tricubic Bernstein fibre field (degree + 1
  // per axis); none for ξ.
  uint32_t fieldSize = 0;
  specialisationsOf(*tongue, "fibre_longitudinal[2]", &components, &degrees, &fieldSize);
  CHECK(fieldSize == (4u | 4u << 8 | 4u << 16));
  specialisationsOf(*heart, "xi3", &components, &degrees, &fieldSize);
  CHECK(fieldSize == gpu::kSpecGeneric);
  // No element with a field: nothing to specialise the field kind to.
  Result<GpuModelData> bare = packModel(*tongue);
  REQUIRE(bare.ok());
  CHECK(modelSpecialisations(bare->elements)[1].value == gpu::kSpecGeneric);
}

TEST_CASE("Direct mode: a model of mixed coordinate systems (the generic kernel) matches the CPU "
          "reference", "[gpu]") {
  // The specialised kernels of heart (prolate) and tongue (rectangular) are the cases above
  // and below; a wrong pick here would map one half of the model in the wrong system.
  VulkanContext& ctx = test::gpuTestContext();
  const Model mixed = mixedCoordinateModel();
  const Camera camera = testCamera(mixed);
  checkDirectAgainstReference(ctx, mixed, camera, "xi3", "cool-warm", 96);
  checkDirectAgainstReference(ctx, mixed, camera, "detJ", "viridis", 96);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode: 128² heart matches the CPU reference", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Camera camera = testCamera(*heart);
  // A smooth rescaled map and the seed's narrow three-band preset on grid fields (docs/design.md
  // §11), a nodal Bernstein field, and a derived field (ξ3, transmural depth).
  checkDirectAgainstReference(ctx, *heart, camera, "circumferential_strain", "cool-warm", 128);
  checkDirectAgainstReference(ctx, *heart, camera, "radial_strain", "three-band", 128);
  checkDirectAgainstReference(ctx, *heart, camera, "fibre_angle", "viridis", 128);
  checkDirectAgainstReference(ctx, *heart, camera, "xi3", "cool-warm", 128);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode: 128² tongue fibre fields match the CPU reference", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> tongue = makeBuiltinModel("tongue");
  REQUIRE(tongue.ok());
  const Camera camera = testCamera(*tongue);
  // One component of a nodal tricubic vector field, and the magnitude of another.
  checkDirectAgainstReference(ctx, *tongue, camera, "fibre_longitudinal[2]", "cool-warm", 128);
  checkDirectAgainstReference(ctx, *tongue, camera, "fibre_transverse:magnitude", "viridis", 128);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode: rays that graze the exterior surface match the reference",
          "[gpu][silhouette]") {
  // The orbit camera 30,20 of docs/benchmarks.md at 192²: a few pixel rays graze the heart's
  // endocardium near the base or the tongue's surface, crossing an element over 0.3–7 mm
  // (chord 2√(2Rh)) between the flat peeling triangles and the curved face. Without the
  // inflated exterior surface (runtime/depth_peeling.h) they got no fragment and came out black
  // (6 pixels of the heart, 1 of the tongue off by more than 0.1), or an unrefined exit; with it
  // every pixel is within 0.1 of the reference and the RMSE is about 3e-5.
  VulkanContext& ctx = test::gpuTestContext();
  const int size = 192;
  struct Case {
    const char *model, *spec, *preset;
  };
  for (const Case& c : {Case{"heart", "radial_strain", "three-band"},
                        Case{"tongue", "fibre_longitudinal[2]", "cool-warm"}}) {
    Result<Model> model = makeBuiltinModel(c.model);
    REQUIRE(model.ok());
    CAPTURE(c.model, c.spec, c.preset);
    const Camera camera = test::silhouetteCamera(*model);
    Result<ScalarFieldRef> field = resolveScalarField(*model, c.spec);
    REQUIRE(field.ok());
    Result<TransferFunction> tf = transferFunctionPreset(c.preset);
    REQUIRE(tf.ok());
    ReferenceRenderer reference(*model);
    Result<Image> expected = reference.render(camera, size, size, *field, *tf, ReferenceOptions{});
    REQUIRE(expected.ok());
    // The default (automatic) tessellation, and the coarser 17 of before, whose triangles
    // lie farther inside the curved faces.
    for (int tessellation : {0, 17}) {
      CAPTURE(tessellation);
      Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(
          ctx, *model, *field,
          DepthPeelingOptions{.tessellation = tessellation, .inflateBoundary = true});
      if (!direct) FAIL(direct.error());
      DirectStatistics stats;
      Result<Image> image = (*direct)->render(camera, size, size, *tf, DirectOptions{}, &stats);
      if (!image) FAIL(image.error());
      const ImageDifference diff = compareImages(*image, *expected, 0.1);
      const long above = std::lround(diff.fractionAboveThreshold * size * size);
      CAPTURE(diff.rmse, diff.maxAbsError, above, stats.samples, stats.newtonFailures,
              stats.samplesOutside);
      std::printf("direct vs reference, %s %s / %s, %dx%d, orbit 30,20, tessellation %d: RMSE "
                  "%.2g, max %.3f, %ld pixels > 0.1; %lld samples, %lld failures, %lld outside "
                  "the elements\n",
                  c.model, c.spec, c.preset, size, size, tessellation, diff.rmse,
                  diff.maxAbsError, above, (long long)stats.samples,
                  (long long)stats.newtonFailures, (long long)stats.samplesOutside);
      CHECK(above == 0);
      CHECK(diff.maxAbsError <= 0.1);
      // Pre-integrated, the reference integrates every segment up to its exact ends; the GPU
      // modes start and end the chain of intervals only at ends confirmed on the element, so
      // a segment between the inflated hull's fragments loses the part before its first and
      // after its last sample (RMSE 2.5e-5 at the default tessellation, 6.2e-4 at 17, whose
      // inflation is larger, since the radial strain's green band lies under the epicardium,
      // where these rays graze; sampled, both about 3e-5).
      CHECK(diff.rmse <= (tessellation == 17 ? 8e-4 : 1e-4));
      // Some samples lie between the inflated hull and the elements, a small part (at the
      // coarse tessellation, whose inflation is larger, on both models).
      if (tessellation == 17) CHECK(stats.samplesOutside > 0);
      CHECK(stats.samplesOutside <= stats.samples / 200);
    }
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode: a ray that enters an element before it leaves the last keeps both",
          "[gpu]") {
  // The prolate heart of tests/data (60 bicubic-linear elements from CMISS): along some rays
  // an element's entry is peeled before the exit of the element in front (neighbours overlap
  // by ~0.003, or the flat triangles of two nearby faces cross). With one pending entry per
  // pixel the second entry replaced the first, and the whole first segment was lost: 81
  // pixels off by up to 0.28 at 256², the same in float and double. Two entries may wait now
  // (shaders/pending_entry.glsl), in the per-pixel consumer and the work list alike.
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> model = loadModel(XIRAY_TEST_DATA_DIR "/ex/prolate_heart_bicubic_linear_60");
  if (!model) FAIL(model.error());
  Result<ScalarFieldRef> field = resolveScalarField(*model, "xi3");
  REQUIRE(field.ok());
  const TransferFunction tf = coolWarmPreset();
  const Camera camera = orbitCamera(model->bounds(), OrbitParameters{}, 30.0);
  const int size = 256;
  const ReferenceRenderer reference(*model);
  Result<Image> expected = reference.render(camera, size, size, *field, tf, ReferenceOptions{});
  REQUIRE(expected.ok());
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, *model, *field);
  if (!direct) FAIL(direct.error());
  for (bool workList : {true, false}) {
    DirectOptions options;
    options.workList = workList;
    Result<Image> image = (*direct)->render(camera, size, size, tf, options);
    if (!image) FAIL(image.error());
    const ImageDifference diff = compareImages(*image, *expected, 0.05);
    const long above = std::lround(diff.fractionAboveThreshold * size * size);
    CAPTURE(workList, diff.rmse, diff.maxAbsError, above);
    std::printf("direct vs reference, prolate heart xi3 / cool-warm, %dx%d, %s: RMSE %.2g, max "
                "%.3f, %ld pixels > 0.05\n",
                size, size, workList ? "work list" : "per layer", diff.rmse, diff.maxAbsError,
                above);
    // Measured: RMSE 1.9e-4, one grazing silhouette pixel at 0.063 (both ends on the inflated
    // hull: the GPU does not know where the 0.4-long chord begins and ends).
    CHECK(diff.rmse <= 5e-4);
    CHECK(above <= 2);
    CHECK(diff.maxAbsError <= 0.1);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode in double precision matches the reference", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  // Lavapipe has shaderFloat64; a device without it must say so, never draw in float.
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Camera camera = testCamera(*heart);
  Result<ScalarFieldRef> field = resolveScalarField(*heart, "radial_strain");
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset("three-band");
  REQUIRE(tf.ok());
  const int size = 96;
  // Sampled: the pre-integration table is read in float in both precisions (~1e-6), which
  // would hide what double Newton gains.
  ReferenceOptions referenceOptions;
  referenceOptions.integral.method = IntegrationMethod::Sampled;
  ReferenceRenderer reference(*heart);
  Result<Image> expected = reference.render(camera, size, size, *field, *tf, referenceOptions);
  REQUIRE(expected.ok());
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, *heart, *field);
  if (!direct) FAIL(direct.error());
  DirectOptions options;
  options.integral.method = IntegrationMethod::Sampled;
  if (!ctx.hasShaderFloat64()) {
    REQUIRE_FALSE((*direct)->hasDoublePrecision());
    options.doublePrecision = true;
    Result<Image> refused = (*direct)->render(camera, size, size, *tf, options);
    REQUIRE_FALSE(refused.ok());
    CHECK(refused.error().find("shaderFloat64") != std::string::npos);
    FAIL("the test device " << ctx.deviceName() << " has no shaderFloat64 (lavapipe has it)");
  }
  REQUIRE((*direct)->hasDoublePrecision());
  DirectStatistics fs, ds;
  Result<Image> single = (*direct)->render(camera, size, size, *tf, options, &fs);
  options.doublePrecision = true;
  Result<Image> dbl = (*direct)->render(camera, size, size, *tf, options, &ds);
  if (!single) FAIL(single.error());
  if (!dbl) FAIL(dbl.error());
  const ImageDifference f = compareImages(*single, *expected, 0.05, true);
  const ImageDifference d = compareImages(*dbl, *expected, 0.05, true);
  // The RMSE of both is dominated by the same few silhouette pixels (the peeling's flat
  // triangles), so compare the interior: the mean channel error over the pixels where both
  // are within 0.01 of the reference (float Newton stops at |F| <= 1e-5·diameter, double at
  // 1e-10).
  double sumF = 0.0, sumD = 0.0;
  int interior = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const Rgba r = expected->at(x, y), a = single->at(x, y), b = dbl->at(x, y);
      const double ea = std::max({std::abs(a.r - r.r), std::abs(a.g - r.g), std::abs(a.b - r.b),
                                  std::abs(a.a - r.a)});
      const double eb = std::max({std::abs(b.r - r.r), std::abs(b.g - r.g), std::abs(b.b - r.b),
                                  std::abs(b.a - r.a)});
      if (ea > 0.01 || eb > 0.01 || r.a == 0.0f) continue;
      sumF += ea;
      sumD += eb;
      ++interior;
    }
  const double meanF = sumF / std::max(interior, 1), meanD = sumD / std::max(interior, 1);
  CAPTURE(f.rmse, d.rmse, meanF, meanD, interior, fs.newtonFailures, ds.newtonFailures,
          fs.samples, ds.samples);
  std::printf("direct vs reference, %dx%d heart: float RMSE %.5f, interior mean %.3g, %lld "
              "Newton failures; double RMSE %.5f, interior mean %.3g, %lld failures "
              "(%d interior pixels)\n",
              size, size, f.rmse, meanF, (long long)fs.newtonFailures, d.rmse, meanD,
              (long long)ds.newtonFailures, interior);
  // Stated: on the heart float Newton is already at the image's float rounding in the
  // interior (measured 1.7e-8 for both), so double must match that (within 5e-8), be no worse
  // over the whole image, take the same samples (within 0.01 %: silhouette samples whose entry
  // waits in float) and fail Newton only there.
  CHECK(interior > 1000);
  CHECK(meanD <= 5e-8);
  CHECK(d.rmse <= f.rmse + 1e-4);
  CHECK(ds.samples > 10000);
  CHECK(std::abs(double(ds.samples - fs.samples)) <= 1e-4 * double(fs.samples));
  CHECK(ds.newtonFailures <= ds.samples / 10000);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("direct mode fails a frame whose walks the driver's loop limit cut short", "[gpu]") {
  // The heart's bicubic-linear prolate elements beside tricubic cartesian ones
  // (mixedCoordinateModel): mixed degrees and coordinate systems, so the generic kernel, whose
  // element sums do not unroll. At a fine step lavapipe's loop limit (docs/design.md "Limits
  // of the GPU runtime") ends its walks early; the frame must fail and say so, not come back
  // with samples missing. A device without such a limit renders it.
  VulkanContext& ctx = test::gpuTestContext();
  const Model mixed = mixedCoordinateModel();
  Result<ScalarFieldRef> field = resolveScalarField(mixed, "xi1");
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset("cool-warm");
  REQUIRE(tf.ok());
  for (TransferFunctionPoint& point : tf->points) point.a *= 0.05;
  Result<std::unique_ptr<DirectRenderer>> direct = DirectRenderer::create(ctx, mixed, *field);
  if (!direct) FAIL(direct.error());
  DirectOptions options;
  options.integral.step = mixed.bounds().diagonal() / 4096.0;
  const Camera camera = orbitCamera(mixed.bounds(), OrbitParameters{});
  Result<Image> image = (*direct)->render(camera, 48, 48, *tf, options);
  const bool lavapipe = ctx.deviceName().find("llvmpipe") != std::string::npos;
  CAPTURE(ctx.deviceName(), image.ok() ? std::string("rendered") : image.error());
  if (lavapipe) {
    REQUIRE_FALSE(image.ok());
    CHECK(image.error().find("cut short by the Vulkan driver's loop limit") != std::string::npos);
    CHECK(image.error().find("--step") != std::string::npos);
  } else {
    REQUIRE(image.ok());
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Direct mode: a re-entry that the folded hull peels before its exit", "[gpu]") {
  // The 512² heart, long axis up (the demo's view): pixel (157, 239)'s ray leaves element 8
  // through its concave endocardium and comes back through the same face 2 mm on. There the
  // inflated hull folds, and the peel delivers the re-entry (refined, s 254.38) before the
  // exit (raster s 253.40). When the re-entry replaced the waiting entry, both of the
  // element's segments were lost (off by 0.73); now both wait (shaders/pending_entry.glsl).
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> model = makeBuiltinModel("heart");
  REQUIRE(model.ok());
  OrbitParameters orbit;
  orbit.up = Eigen::Vector3d(-1, 0, 0);
  const Camera camera = orbitCamera(model->bounds(), orbit);
  const ScalarFieldRef field = resolveScalarField(*model, "radial_strain").value();
  const TransferFunction tf = threeBandPreset();
  const int size = 512, px = 157, py = 239;
  // The fold is there: element 8's entry through face 5 comes before its exit through it.
  const auto layers = peeledLayers(ctx, *model, camera, size)[static_cast<size_t>(py) * size + px];
  int reentry = -1, exit = -1;
  for (int i = 0; i < static_cast<int>(layers.size()); ++i)
    if (layers[i].ids.x == 8u && (layers[i].ids.y & 7u) == 5u)
      (layers[i].ids.z ? reentry : exit) = i;
  CAPTURE(layers.size(), reentry, exit);
  REQUIRE(reentry >= 0);
  REQUIRE(exit > reentry);
  // And the pixel matches the reference.
  const auto [image, expected] = directAndReference(ctx, *model, camera, size, field, tf);
  const Rgba got = image.at(px, py), want = expected.at(px, py);
  const double worst = largestChannelError(got, want);
  CAPTURE(got.b, want.b, worst);
  CHECK(want.b > 0.5);  // the blue band the ray runs along, near the endocardium
  CHECK(worst <= 0.02);
}

TEST_CASE("Direct mode: rays that meet the exterior surface at the rim of an interior face",
          "[gpu]") {
  // The benchmark's view of the heart (512², orbit 30,20,0, z up). Pixels (367, 279),
  // (369, 278), (208, 185): the ray enters element 11 (or 5; 0-based) through the epicardium
  // right at its edge with element 8 (or 4). The raster gives element 11 an entry through the interior
  // face it shares with 8, where the ray crosses that face's extension 0.004-0.04 before the
  // true entry; the refinement could not confirm it, and the walk, beginning with no entry
  // value, lost the green band there (off by 0.10-0.11). The refinement now moves on to the
  // exterior face across the rim (shaders/face_hit.glsl refinePeeledHit). Pixel (348, 340):
  // the ray passes 5e-5 (in ξ3) outside element 11's epicardium, and float Newton to
  // 1e-5 x the diameter placed its samples inside (0.15 where the reference is black); the
  // float tolerance is now 1e-6 (shaders/shared/newton_options.h).
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> model = makeBuiltinModel("heart");
  REQUIRE(model.ok());
  const Camera camera = orbitCamera(model->bounds(), OrbitParameters{});
  const ScalarFieldRef field = resolveScalarField(*model, "radial_strain").value();
  const TransferFunction tf = threeBandPreset();
  const int size = 512;
  const auto lists = peeledLayers(ctx, *model, camera, size);
  RaySegmenter segmenter(*model);
  SegmentWorkspace workspace;
  std::vector<RaySegment> segments;
  struct EdgeEntry {
    int px, py, element;
  };
  for (const EdgeEntry& c : {EdgeEntry{367, 279, 11}, EdgeEntry{208, 185, 5}}) {
    CAPTURE(c.px, c.py, c.element);
    const Ray ray = camera.ray(c.px, c.py, size, size);
    segmenter.trace(ray.origin, ray.direction, workspace, segments);
    REQUIRE(!segments.empty());
    REQUIRE(segments.front().element == c.element);
    REQUIRE(segments.front().faceIn == 4);  // the epicardium
    int entries = 0;
    for (const gpu::LayerRecord& layer : lists[static_cast<size_t>(c.py) * size + c.px]) {
      if (layer.ids.x != static_cast<unsigned>(c.element) || layer.ids.z == 0u) continue;
      ++entries;
      CAPTURE(layer.ids.y, layer.xiS.w, segments.front().sIn);
      CHECK(layer.ids.w == 1u);  // confirmed
      CHECK(std::abs(layer.xiS.w - segments.front().sIn) <= 1e-3);
    }
    CHECK(entries == 1);
  }
  const auto [image, expected] = directAndReference(ctx, *model, camera, size, field, tf);
  const ImageDifference diff = compareImages(image, expected, 0.1);
  CAPTURE(diff.rmse, diff.maxAbsError);
  for (auto [px, py] : std::vector<std::pair<int, int>>{{367, 279}, {369, 278}, {208, 185},
                                                        {348, 340}}) {
    const Rgba got = image.at(px, py), want = expected.at(px, py);
    const double worst = largestChannelError(got, want);
    CAPTURE(px, py, got.g, want.g, worst);
    CHECK(worst <= 0.03);
  }
  CHECK(diff.maxAbsError <= 0.1);
}
