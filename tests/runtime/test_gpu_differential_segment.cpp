// Differential test of the Newton segment walk (docs/conventions.md "C++ and GLSL"): the GLSL
// integration of one ray segment with Newton per sample (shaders/newton_segment.glsl
// integrateSegmentNewton and walkSegmentNewton, which the direct mode and the proxy mode's
// fallback segments run) against its C++ twin, the reference renderer's per-segment loop
// (runtime/reference_renderer.h integrateSegmentReference), dispatched through
// shaders/differential.comp in float and double kernels on the segments core/segments.h
// finds for pixel rays of the heart and the tongue. Also: the direct mode's two passes
// (a walk without retry that stops at the first failing sample, then on from there with
// retry) composite exactly what one pass with retry does.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/field.h"
#include "core/integral.h"
#include "core/segments.h"
#include "core/transfer_function.h"
#include "runtime/reference_renderer.h"
#include "tests/runtime/differential_runner.h"

using namespace xiray;
using test::Precision;
using test::precisions;

namespace {

struct SegmentCase {
  std::string model, field;
  TransferFunction tf;
  int rays;            // rays × rays pixel rays of the default orbit camera
  double stepDivisor;  // Δ = bounding-box diagonal / stepDivisor
  double alphaScale;   // the transfer function's opacities × alphaScale
  size_t minItems;     // segments expected at least
  bool preintegrated;  // IntegrationMethod::Preintegrated, else Sampled
};

// The C++ side of every segment of the pixel rays, as items and expected results.
struct SegmentItems {
  std::vector<test::DiffItem> items;
  std::vector<Eigen::Vector4d> expected;
  std::vector<int64_t> samples;
  int64_t retries = 0, failures = 0;
};

// Pre-integrated with `table`: every segment's entry and exit count as confirmed (flags 1 | 2,
// the exit's ξ in r[10..12]), as the reference's exact segments are.
SegmentItems segmentItems(const Model& model, const ScalarFieldRef& field,
                          const TransferFunction& tf, int n, const ResolvedSteps& steps,
                          const PreintegrationTable* table = nullptr) {
  SegmentItems out;
  const RaySegmenter segmenter(model);
  const Camera camera = orbitCamera(model.bounds(), OrbitParameters{});
  test::forEachPixelSegment(segmenter, camera, n, [&](const Ray& ray, RaySegment seg) {
    // Every third segment widened beyond the element's faces, as a segment between the
    // inflated raster hull's fragments is (runtime/depth_peeling.h): its first and last
    // samples lie outside, Newton from the predictor fails there and the retry finds them
    // outside.
    if (out.items.size() % 3 == 1) {
      const double margin = 0.03 * model.elements[seg.element].diameter();
      seg.sIn -= margin;
      seg.sOut += margin;
    }
    Eigen::Vector4d acc = Eigen::Vector4d::Zero();
    RenderStatistics stats;
    integrateSegmentReference(model, field, tf, table, ray, seg, steps,
                              ReferenceOptions::noPolish(), acc, stats);
    test::DiffItem item{double(seg.element), ray.origin, ray.direction, seg.xiIn};
    item.r = {seg.sIn, seg.sOut, steps.step, steps.stepRatio, -1, 1, 0, 0, 0, 0,
              seg.xiOut[0], seg.xiOut[1], seg.xiOut[2], 3, 0, 0};
    out.items.push_back(item);
    out.expected.push_back(acc);
    out.samples.push_back(stats.samples);
    out.retries += stats.newtonRetries;
    out.failures += stats.newtonFailures;
  });
  return out;
}

}  // namespace

TEST_CASE("GPU differential: the Newton segment walk against the reference's segment loop",
          "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<TransferFunction> coolWarm = transferFunctionPreset("cool-warm");
  REQUIRE(coolWarm.ok());
  // The heart as rendered (radial_strain, a trilinear grid field per element), and one
  // tricubic Hermite element with a nodal field seen through ~700 samples per segment at a
  // quarter of the default step, nearly transparent so that no walk ends early: many more
  // iterations than lavapipe's loop limit allows a row of lanes in kernels whose element
  // sums do not unroll (docs/design.md "Limits of the GPU runtime"). Both kernels specialised
  // to the model, as the rendering modes' are.
  // The heart also pre-integrated (the walk's chain of intervals, shaders/newton_segment.glsl).
  const std::vector<SegmentCase> cases = {
      {"heart", "radial_strain", *coolWarm, 48, kDefaultStepDivisor, 1.0, 1000, false},
      {"heart", "radial_strain", *coolWarm, 48, kDefaultStepDivisor, 1.0, 1000, true},
      {"tongue:1", "fibre_longitudinal.z", *coolWarm, 32, 4 * kDefaultStepDivisor, 0.05, 100,
       false},
  };
  for (const SegmentCase& c : cases) {
    CAPTURE(c.model, c.preintegrated);
    Result<Model> model = makeBuiltinModel(c.model);
    REQUIRE(model.ok());
    Result<ScalarFieldRef> field = resolveScalarField(*model, c.field);
    REQUIRE(field.ok());
    TransferFunction tf = c.tf;
    if (tf.rescale) {
      Result<std::pair<double, double>> range = scalarFieldRange(*model, *field);
      REQUIRE(range.ok());
      tf = tf.rescaledTo(range->first, range->second);
    }
    for (TransferFunctionPoint& point : tf.points) point.a *= c.alphaScale;
    IntegralOptions integral;
    integral.step = model->bounds().diagonal() / c.stepDivisor;
    integral.referenceStep = defaultStep(model->bounds());
    Result<ResolvedSteps> steps = resolveSteps(model->bounds(), integral, tf);
    REQUIRE(steps.ok());
    const PreintegrationTable table = buildPreintegrationTable(tf);
    const SegmentItems s =
        segmentItems(*model, *field, tf, c.rays, *steps, c.preintegrated ? &table : nullptr);
    REQUIRE(s.items.size() >= c.minItems);
    int64_t totalSamples = 0;
    for (int64_t k : s.samples) totalSamples += k;
    CAPTURE(s.items.size(), totalSamples, s.retries, s.failures);
    REQUIRE(s.failures > 0);
    for (const Precision& prec : precisions(ctx)) {
      CAPTURE(prec.isDouble);
      // The direct mode's options in float (shaders/direct.comp); the reference's in double.
      gpu::GpuNewtonOptions options{};
      options.maxIterations = prec.isDouble ? 16 : gpu::kFloatMaxIterations;
      options.polishIterations = 0;
      options.residualTolerance = prec.isDouble ? 1e-10f : gpu::kFloatResidualTolerance;
      options.xiSlack = 1e-6f;
      test::DiffRunner runner(ctx, *model, prec.isDouble, &*field, /*specialised=*/true,
                              /*walk=*/true, c.preintegrated);
      runner.setTransferFunction(tf);
      const std::vector<double> out = runner.run(gpu::kDiffNewtonWalk, s.items, options);
      // The direct mode's two passes: without retry, then the walks that stopped go on from
      // where they stand with retry (shaders/direct.comp XIRAY_DIRECT_RETRY).
      std::vector<test::DiffItem> first = s.items;
      for (test::DiffItem& item : first) item.r[5] = 0;
      const std::vector<double> out1 = runner.run(gpu::kDiffNewtonWalk, first, options);
      std::vector<test::DiffItem> second;
      std::vector<size_t> stoppedAt;
      for (size_t i = 0; i < first.size(); ++i) {
        const double* o = &out1[i * gpu::kDiffOutputStride];
        if (o[8] == 1.0) continue;
        test::DiffItem item = first[i];
        item.c = test::vec(o + 10);
        item.r[0] = o[13];  // the walk's last point
        item.r[4] = o[9];   // its sample index
        item.r[5] = 1;
        for (int k = 0; k < 4; ++k) item.r[6 + k] = o[k];
        item.r[13] = 2 + (o[16] == 1.0 ? 4 : 0);  // the chain as the walk left it
        item.r[14] = o[15];
        second.push_back(item);
        stoppedAt.push_back(i);
      }
      const std::vector<double> out2 = runner.run(gpu::kDiffNewtonWalk, second, options);
      std::vector<double> twoPass = out1;
      for (size_t n = 0; n < second.size(); ++n) {
        double* t = &twoPass[stoppedAt[n] * gpu::kDiffOutputStride];
        const double* o = &out2[n * gpu::kDiffOutputStride];
        for (int k = 0; k < 4; ++k) t[k] = o[k];
        t[4] += o[4];
      }
      // No walk of the specialised kernels is cut short by the loop limit.
      for (const std::vector<double>* o : {&out, &out1, &out2})
        for (size_t i = 0; i < o->size() / gpu::kDiffOutputStride; ++i)
          REQUIRE((*o)[i * gpu::kDiffOutputStride + 14] == 0.0);
      size_t sameCount = 0;
      const size_t stopped = second.size();
      double worst = 0.0, worstTwoPass = 0.0;
      int64_t gpuSamples = 0, mostApart = 0;
      for (size_t i = 0; i < s.items.size(); ++i) {
        const double* o = &out[i * gpu::kDiffOutputStride];
        const double* t = &twoPass[i * gpu::kDiffOutputStride];
        const Eigen::Vector4d gpuAcc(o[0], o[1], o[2], o[3]);
        const Eigen::Vector4d twoPassAcc(t[0], t[1], t[2], t[3]);
        gpuSamples += int64_t(o[4]);
        CAPTURE(i, o[4], t[4], s.samples[i]);
        REQUIRE(t[4] == o[4]);
        worstTwoPass = std::max(worstTwoPass, (twoPassAcc - gpuAcc).cwiseAbs().maxCoeff());
        mostApart = std::max(mostApart, std::abs(int64_t(o[4]) - s.samples[i]));
        if (int64_t(o[4]) != s.samples[i]) continue;
        ++sameCount;
        const double err = (gpuAcc - s.expected[i]).cwiseAbs().maxCoeff();
        worst = std::max(worst, err);
      }
      CAPTURE(sameCount, stopped, gpuSamples, worst, worstTwoPass, mostApart);
      REQUIRE(stopped > 0);
      REQUIRE(worstTwoPass == 0.0);
      // Double: every segment composites the same samples; colours are composited in float
      // (shaders/integral.glsl): 1.7e-5 after ~700 samples. Float: a sample within ~1e-5 of the element's faces may fall
      // on the other side (measured: heart 1,130 of 1,133 segments with the same samples,
      // worst colour 4.4e-4; the long segments 186 of 194, 1.4e-5), and colours follow
      // float ξ. A lost or extra sample moves a segment's colour by 1e-2 or more.
      if (prec.isDouble) {
        REQUIRE(sameCount == s.items.size());
        REQUIRE(worst <= 1e-4);
      } else {
        REQUIRE(mostApart <= 1);
        REQUIRE(double(sameCount) >= 0.95 * double(s.items.size()));
        REQUIRE(std::abs(double(gpuSamples - totalSamples)) <= 1e-3 * double(totalSamples));
        REQUIRE(worst <= 2e-3);
      }
    }
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: a Newton walk cut short by lavapipe's loop limit says so", "[gpu]") {
  // The generic (unspecialised) kernel does not unroll the element sums, and lavapipe's loop
  // limit (docs/design.md "Limits of the GPU runtime") ends its walks through the long
  // segments of one tricubic element well before their end. Every walk that comes back with
  // samples missing must say it was cut short (NewtonWalk::cutShort), so that the renderers
  // fail the frame (kCounterWalksCutShort) rather than show it; one that does not say so must
  // have all its samples. On a device without such a limit no walk is cut short.
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> model = makeBuiltinModel("tongue:1");
  REQUIRE(model.ok());
  Result<ScalarFieldRef> field = resolveScalarField(*model, "fibre_longitudinal.z");
  REQUIRE(field.ok());
  Result<TransferFunction> coolWarm = transferFunctionPreset("cool-warm");
  REQUIRE(coolWarm.ok());
  Result<std::pair<double, double>> range = scalarFieldRange(*model, *field);
  REQUIRE(range.ok());
  TransferFunction tf = coolWarm->rescaledTo(range->first, range->second);
  for (TransferFunctionPoint& point : tf.points) point.a *= 0.05;
  IntegralOptions integral;
  integral.step = model->bounds().diagonal() / (4 * kDefaultStepDivisor);
  integral.referenceStep = defaultStep(model->bounds());
  Result<ResolvedSteps> steps = resolveSteps(model->bounds(), integral, tf);
  REQUIRE(steps.ok());
  const SegmentItems s = segmentItems(*model, *field, tf, 32, *steps);
  REQUIRE(s.items.size() >= 100);
  gpu::GpuNewtonOptions options{};
  options.maxIterations = gpu::kFloatMaxIterations;
  options.residualTolerance = gpu::kFloatResidualTolerance;
  options.xiSlack = 1e-6f;
  test::DiffRunner runner(ctx, *model, false, &*field, /*specialised=*/false, /*walk=*/true);
  runner.setTransferFunction(tf);
  const std::vector<double> out = runner.run(gpu::kDiffNewtonWalk, s.items, options);
  size_t cut = 0, short_ = 0;
  for (size_t i = 0; i < s.items.size(); ++i) {
    const double* o = &out[i * gpu::kDiffOutputStride];
    const bool cutShort = o[14] == 1.0;
    const bool missing = int64_t(o[4]) < s.samples[i] - 1;
    CAPTURE(i, o[4], s.samples[i], cutShort);
    if (missing) REQUIRE(cutShort);
    cut += cutShort ? 1 : 0;
    short_ += missing ? 1 : 0;
  }
  CAPTURE(s.items.size(), cut, short_);
  // Measured on lavapipe: 190 of the 194 walks cut short, the 190 with samples missing.
  if (ctx.deviceName().find("llvmpipe") != std::string::npos) REQUIRE(cut > 0);
  REQUIRE(cut >= short_);
  test::requireNoValidationErrors(ctx);
}

