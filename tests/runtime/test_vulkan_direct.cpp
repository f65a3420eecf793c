// The `direct` mode on the Vulkan device (lavapipe here) against the CPU reference renderer
// (runtime/reference_renderer.h) on builtin:heart: same camera, field, transfer function and
// sample positions; the difference is the float Newton and the peeling's silhouettes.
#include <cstdio>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/image.h"
#include "runtime/gpu_direct.h"
#include "runtime/reference_renderer.h"
#include "tests/runtime/gpu_test_context.h"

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
  // Stated thresholds (float Newton; the peeling's flat-triangle silhouettes, where a grazing
  // ray may gain or lose a thin sliver, dominate): RMSE over RGBA <= 0.02 and at most 1 % of
  // the pixels off by more than 0.05 in some channel.
  REQUIRE(stats.samples > 10000);
  REQUIRE(stats.newtonFailures <= stats.samples / 1000);
  REQUIRE(diff.rmse <= 0.02);
  REQUIRE(diff.fractionAboveThreshold <= 0.01);
}

Camera testCamera(const Model& model) {
  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  return orbitCamera(model.bounds(), orbit);
}

}  // namespace

TEST_CASE("Direct mode: 128² heart matches the CPU reference", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Camera camera = testCamera(*heart);
  // A smooth rescaled map and the seed's narrow three-band preset on grid fields (DESIGN.md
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
