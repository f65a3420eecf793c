// The `resample` mode on the Vulkan device (lavapipe here): the world grid built by
// formats/resample_grid_build.h, ray cast with hardware trilinear filtering, against the CPU
// reference renderer on builtin:heart (same camera, field, transfer function and sample
// positions; the difference is the grid's resolution of the field and of the boundary).
#include <chrono>
#include <cstdio>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/image.h"
#include "formats/resample_grid_build.h"
#include "runtime/gpu_resample.h"
#include "runtime/reference_renderer.h"
#include "tests/runtime/gpu_test_context.h"

using namespace xiray;

namespace {

struct ResampleRun {
  ImageDifference diff;
  ResampleStatistics stats;
  double buildSeconds = 0.0;
};

ResampleRun runResample(VulkanContext& ctx, int gridSamples, int size) {
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  const Camera camera = orbitCamera(heart->bounds(), orbit);
  Result<ScalarFieldRef> field = resolveScalarField(*heart, "circumferential_strain");
  REQUIRE(field.ok());
  Result<TransferFunction> tf = transferFunctionPreset("cool-warm");
  REQUIRE(tf.ok());

  ReferenceRenderer reference(*heart);
  Result<Image> expected = reference.render(camera, size, size, *field, *tf, ReferenceOptions{});
  REQUIRE(expected.ok());

  ResampleOptions options;
  options.samples = gridSamples;
  ResampleReport report;
  Result<ResampleGrid> grid = buildResampleGrid(*heart, *field, options, &report);
  if (!grid) FAIL(grid.error());
  REQUIRE(report.insideVoxels > 0);
  // The grid's range is the sampled range: inside the field's own range.
  Result<std::pair<double, double>> range = scalarFieldRange(*heart, *field);
  REQUIRE(range.ok());
  REQUIRE(grid->valueMin >= range->first - 1e-12);
  REQUIRE(grid->valueMax <= range->second + 1e-12);

  Result<std::unique_ptr<ResampleRenderer>> renderer =
      ResampleRenderer::create(ctx, *grid, heart->bounds());
  if (!renderer) FAIL(renderer.error());
  ResampleRun run;
  run.buildSeconds = report.seconds;
  // The transfer function is rescaled onto the field's own range, as the reference does.
  TransferFunction fixed = tf->rescaledTo(range->first, range->second);
  Result<Image> image = (*renderer)->render(camera, size, size, fixed, ResampleRenderOptions{},
                                            &run.stats);
  if (!image) FAIL(image.error());
  run.diff = compareImages(*image, *expected, 0.05, true);
  std::printf("resample %d³ vs reference, %dx%d: RMSE %.4f, max %.3f, %.2f %% of pixels > 0.05; "
              "%lld samples, grid built in %.2f s, %s\n",
              gridSamples, size, size, run.diff.rmse, run.diff.maxAbsError,
              100.0 * run.diff.fractionAboveThreshold, (long long)run.stats.samples,
              run.buildSeconds,
              (*renderer)->textureFormat() == VK_FORMAT_R32G32_SFLOAT ? "RG32F" : "RG16F");
  return run;
}

}  // namespace

TEST_CASE("Resample mode: 128³ grid, 96² heart matches the CPU reference", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ResampleRun run = runResample(ctx, 128, 96);
  CAPTURE(run.diff.rmse, run.diff.maxAbsError, run.diff.fractionAboveThreshold,
          run.stats.samples, run.stats.tested);
  // Stated thresholds (a 128³ grid: voxel ≈ 0.8 % of the box; the boundary is resolved to a
  // voxel, so silhouette and wall-edge pixels dominate): RMSE over RGBA <= 0.03 and at most
  // 5 % of the pixels off by more than 0.05 in some channel.
  REQUIRE(run.stats.samples > 10000);
  REQUIRE(run.stats.tested >= run.stats.samples);
  REQUIRE(run.diff.rmse <= 0.03);
  REQUIRE(run.diff.fractionAboveThreshold <= 0.05);
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("Resample mode: 256³ grid, 128² heart matches the CPU reference", "[gpu][slow]") {
  VulkanContext& ctx = test::gpuTestContext();
  const ResampleRun run = runResample(ctx, 256, 128);
  CAPTURE(run.diff.rmse, run.diff.maxAbsError, run.diff.fractionAboveThreshold);
  REQUIRE(run.diff.rmse <= 0.02);
  REQUIRE(run.diff.fractionAboveThreshold <= 0.03);
  test::requireNoValidationErrors(ctx);
}
