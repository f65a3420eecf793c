// The reference renderer against a brute-force renderer and against closed-form integrals.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "core/builtin.h"
#include "core/bvh.h"
#include "core/locate.h"
#include "runtime/reference_renderer.h"
#include "tests/runtime/unit_cube_model.h"

using namespace xiray;

namespace {

/// Colour r = v, g = 0, b = 1 − v, constant opacity `alpha`, on [0, 1].
TransferFunction linearColourConstantOpacity(double alpha, double referenceStep) {
  TransferFunction tf;
  tf.name = "linear";
  tf.points = {{0.0, 0.0, 0.0, 1.0, alpha}, {1.0, 1.0, 0.0, 0.0, alpha}};
  tf.referenceStep = referenceStep;
  return tf;
}

/// Brute force: every sample s_k = k·Δ inside the model's box is located from scratch (BVH
/// candidates + Newton from the best of a 3³ grid, no hint, no segments).
Eigen::Vector4d bruteForceRay(const Model& model, const Bvh& bvh, const Ray& ray,
                              const ScalarFieldRef& field, const TransferFunction& tf,
                              const ResolvedSteps& steps, const Eigen::Vector3d& background,
                              int64_t& samples) {
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  double sIn, sOut;
  if (rayBoxInterval(model.bounds(), ray.origin, ray.direction, 0.0, 1e300, sIn, sOut)) {
    for (int64_t k = firstSampleIndex(sIn, steps.step); samplePosition(k, steps.step) <= sOut;
         ++k) {
      const auto loc = locatePoint(model, bvh, ray.at(samplePosition(k, steps.step)));
      if (!loc) continue;
      double v;
      if (!evaluateScalar(model, field, loc->element, loc->xi, v)) continue;
      ++samples;
      compositeSample(acc, tf.lookup(v), steps.stepRatio);
      if (rayTerminated(acc)) break;
    }
  }
  return finishRay(acc, background);
}

}  // namespace

TEST_CASE("reference renderer equals a brute-force renderer on the built-in heart",
          "[runtime]") {
  auto heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Model& model = *heart;
  auto field = resolveScalarField(model, "radial_strain");
  REQUIRE(field.ok());
  // A smooth, fairly transparent map so that every ray integrates many samples.
  TransferFunction tf = coolWarmPreset();
  auto range = scalarFieldRange(model, *field);
  REQUIRE(range.ok());
  tf = tf.rescaledTo(range->first, range->second);
  for (auto& p : tf.points) p.a *= 0.5;

  OrbitParameters orbit;
  orbit.azimuthDegrees = 35.0;
  orbit.elevationDegrees = 25.0;
  const Camera camera = orbitCamera(model.bounds(), orbit, 30.0);
  const int w = 64, h = 64;
  ReferenceOptions options;  // default step: diagonal / 512
  options.background = {0.1, 0.2, 0.3};
  options.integral.method = IntegrationMethod::Sampled;  // as the brute force composites
  const ReferenceRenderer renderer(model);
  RenderStatistics stats;
  auto image = renderer.render(camera, w, h, *field, tf, options, &stats);
  REQUIRE(image.ok());
  REQUIRE(stats.rays == w * h);
  REQUIRE(stats.raysHit > w * h / 8);
  REQUIRE(stats.newtonFailures == 0);
  REQUIRE(stats.newtonIterationsPerSample() < 3.0);

  auto steps = resolveSteps(model.bounds(), options.integral, tf);
  REQUIRE(steps.ok());
  const Bvh bvh(elementBoxes(model));
  int64_t bruteSamples = 0;
  double maxDiff = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector4d expected = bruteForceRay(model, bvh, camera.ray(x, y, w, h), *field,
                                                     tf, *steps, options.background,
                                                     bruteSamples);
      const Rgba& got = image->at(x, y);
      const double diffs[4] = {got.r - expected[0], got.g - expected[1], got.b - expected[2],
                               got.a - expected[3]};
      for (int c = 0; c < 4; ++c) {
        CAPTURE(x, y, c, got.r, got.g, got.b, got.a, expected.transpose());
        REQUIRE(std::abs(diffs[c]) <= 1e-6);
        maxDiff = std::max(maxDiff, std::abs(diffs[c]));
      }
    }
  CAPTURE(maxDiff, stats.samples, bruteSamples);
  // Early termination aside, both take the same samples.
  REQUIRE(std::abs(stats.samples - bruteSamples) <= stats.samples / 1000);
}

TEST_CASE("reference renderer matches the closed-form integral on a trilinear unit cube",
          "[runtime]") {
  const Model model = test::unitCubeModel();
  auto field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  const double alpha = 0.02, referenceStep = 0.013;
  const TransferFunction tf = linearColourConstantOpacity(alpha, referenceStep);
  const ReferenceRenderer renderer(model);
  ReferenceOptions options;
  options.background = {0.3, 0.6, 0.9};

  // Rays through the cube from outside, axis-aligned and oblique; the boundaries sit away
  // from the sample points so that the sample count is not a matter of rounding.
  struct Case { Eigen::Vector3d origin, direction; double step; };
  const Case cases[] = {
      {{-0.373, 0.3, 0.6}, {1.0, 0.0, 0.0}, 0.01},
      {{-0.2, -0.31, 0.27}, Eigen::Vector3d(0.8, 0.9, 0.3).normalized(), 0.0071},
      {{1.9, 0.55, 1.7}, Eigen::Vector3d(-1.0, -0.2, -1.1).normalized(), 0.0043},
  };
  for (const auto& c : cases) {
    CAPTURE(c.origin.transpose(), c.direction.transpose(), c.step);
    options.integral.step = c.step;
    auto steps = resolveSteps(model.bounds(), options.integral, tf);
    REQUIRE(steps.ok());
    // Closed form: entry/exit of the unit cube by slabs, samples k0..k1, colour linear in k.
    double sIn = 0.0, sOut = 1e300;
    for (int a = 0; a < 3; ++a) {
      const double t0 = (0.0 - c.origin[a]) / c.direction[a];
      const double t1 = (1.0 - c.origin[a]) / c.direction[a];
      sIn = std::max(sIn, std::min(t0, t1));
      sOut = std::min(sOut, std::max(t0, t1));
    }
    const int64_t k0 = static_cast<int64_t>(std::ceil(sIn / c.step));
    const int64_t n = static_cast<int64_t>(std::ceil(sOut / c.step)) - k0;
    REQUIRE(n > 20);
    // v_j = v0 + j·dv along the ray (field 0.1 + 0.6·x + 0.2·y).
    auto fieldAt = [&](double s) {
      const Eigen::Vector3d x = c.origin + s * c.direction;
      return 0.1 + 0.6 * x[0] + 0.2 * x[1];
    };
    const double v0 = fieldAt(k0 * c.step), dv = fieldAt((k0 + 1) * c.step) - v0;
    const double a1 = 1.0 - std::pow(1.0 - alpha, c.step / referenceStep), q = 1.0 - a1;
    const double qn = std::pow(q, static_cast<double>(n));
    const double geometric = (1.0 - qn) / (1.0 - q);
    const double arithmetic =
        q * (1.0 - n * std::pow(q, n - 1.0) + (n - 1.0) * qn) / ((1.0 - q) * (1.0 - q));
    const double sumV = v0 * geometric + dv * arithmetic;  // Σ q^j v_j
    const Eigen::Vector4d expected(a1 * sumV + qn * options.background[0],
                                   qn * options.background[1],
                                   a1 * (geometric - sumV) + qn * options.background[2], 1.0 - qn);
    REQUIRE(1.0 - qn < kTerminationOpacity);

    SegmentWorkspace ws;
    std::vector<RaySegment> segments;
    RenderStatistics stats;
    const Eigen::Vector4d got =
        renderer.renderRay({c.origin, c.direction}, *field, tf, nullptr, *steps, options, ws,
                           segments, stats);
    CAPTURE(got.transpose(), expected.transpose());
    REQUIRE(stats.samples == n);
    REQUIRE((got - expected).cwiseAbs().maxCoeff() <= 1e-12);
    // The predictor is exact for the affine map: about one (confirming) iteration per sample.
    REQUIRE(stats.newtonIterationsPerSample() < 1.1);
    REQUIRE(stats.newtonRetries == 0);
  }

  // The continuous integral ∫ c(s) τ e^{−τs} ds (τ = −ln(1 − α)/Δref) is the limit Δ → 0; the
  // left-point sum differs by O(Δ): at Δ = 1e-5 by ≤ Δ·τ·max|c| ≈ 1.6e-5.
  {
    const Eigen::Vector3d o(-0.5, 0.25, 0.5), d(1.0, 0.0, 0.0);
    const double step = 1e-5;
    options.integral.step = step;
    auto steps = resolveSteps(model.bounds(), options.integral, tf);
    REQUIRE(steps.ok());
    const double tau = -std::log(1.0 - alpha) / referenceStep;
    // Along the ray v(x) = 0.15 + 0.6·x, x ∈ [0, 1]: ∫0^1 v τ e^{−τx} dx and ∫0^1 τ e^{−τx} dx.
    const double e = std::exp(-tau);
    const double integralOne = 1.0 - e;
    const double integralX = (1.0 - e * (1.0 + tau)) / tau;  // ∫ x τ e^{−τx} dx
    const double red = 0.15 * integralOne + 0.6 * integralX;
    const Eigen::Vector4d expected(red + e * options.background[0], e * options.background[1],
                                   integralOne - red + e * options.background[2], 1.0 - e);
    SegmentWorkspace ws;
    std::vector<RaySegment> segments;
    RenderStatistics stats;
    const Eigen::Vector4d got = renderer.renderRay({o, d}, *field, tf, nullptr, *steps, options, ws,
                                                   segments, stats);
    CAPTURE(got.transpose(), expected.transpose(), tau);
    REQUIRE((got - expected).cwiseAbs().maxCoeff() <= step * tau * 1.0);

    // Pre-integrated, a step a thousand times as long gets the opacity exactly (the field is
    // linear along the ray and the opacity constant) and the colour within 1e-4, where the
    // sampled sum at that step is off by about Δ·τ.
    options.integral.step = 0.01;
    auto coarse = resolveSteps(model.bounds(), options.integral, tf);
    REQUIRE(coarse.ok());
    const PreintegrationTable table = buildPreintegrationTable(tf);
    RenderStatistics preStats, sampledStats;
    const Eigen::Vector4d pre = renderer.renderRay({o, d}, *field, tf, &table, *coarse, options,
                                                   ws, segments, preStats);
    const Eigen::Vector4d sampled = renderer.renderRay({o, d}, *field, tf, nullptr, *coarse,
                                                       options, ws, segments, sampledStats);
    CAPTURE(pre.transpose(), sampled.transpose());
    REQUIRE(std::abs(pre[3] - expected[3]) <= 1e-9);
    REQUIRE((pre - expected).cwiseAbs().maxCoeff() <= 1e-4);
    REQUIRE((sampled - expected).cwiseAbs().maxCoeff() > 10 * (pre - expected).cwiseAbs().maxCoeff());
    REQUIRE(preStats.samples == sampledStats.samples);
  }
}

TEST_CASE("reference renderer: narrow bands pre-integrated agree across steps, sampled do not",
          "[runtime]") {
  // The seed's three bands (each 6 % of the radial strain's range) at the default step Δ and
  // at Δ/4: sampled, where a band surface lies between samples decides whether it is seen (the
  // rings of "wood grain"); pre-integrated, the images agree.
  auto heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  auto field = resolveScalarField(*heart, "radial_strain");
  REQUIRE(field.ok());
  const Camera camera = orbitCamera(heart->bounds(), OrbitParameters{}, 30.0);
  const ReferenceRenderer renderer(*heart);
  const int n = 64;
  const double step = defaultStep(heart->bounds());
  // Over the pixels the model covers: the RMSE, and the share off by more than 1/255.
  struct Agreement {
    double rmse = 0.0, above = 0.0;
  };
  auto agreement = [&](IntegrationMethod method) {
    Image images[2];
    for (int i = 0; i < 2; ++i) {
      ReferenceOptions options;
      options.integral.method = method;
      options.integral.step = i == 0 ? step : step / 4.0;
      auto image = renderer.render(camera, n, n, *field, threeBandPreset(), options);
      REQUIRE(image.ok());
      images[i] = std::move(*image);
    }
    double sum = 0.0;
    int covered = 0, above = 0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Rgba &a = images[0].at(x, y), &b = images[1].at(x, y);
        if (a.a == 0.0f && b.a == 0.0f) continue;
        ++covered;
        const double d[3] = {a.r - b.r, a.g - b.g, a.b - b.b};
        sum += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / 3.0;
        if (std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])}) > 1.0 / 255.0) ++above;
      }
    REQUIRE(covered > n * n / 8);
    return Agreement{std::sqrt(sum / covered), double(above) / covered};
  };
  const Agreement pre = agreement(IntegrationMethod::Preintegrated);
  const Agreement sampled = agreement(IntegrationMethod::Sampled);
  CAPTURE(pre.rmse, pre.above, sampled.rmse, sampled.above);
  CHECK(pre.rmse <= 1.0 / 255.0);
  CHECK(pre.above <= 0.01);
  CHECK(sampled.rmse > 1.0 / 255.0);
  CHECK(sampled.above > 0.1);
}

TEST_CASE("reference renderer: background, statistics and rejected inputs", "[runtime]") {
  const Model model = test::unitCubeModel();
  auto field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  const TransferFunction tf = linearColourConstantOpacity(0.5, 0.0);
  const ReferenceRenderer renderer(model);
  Camera camera;
  camera.eye = {0.5, 0.5, 4.0};
  camera.centre = {0.5, 0.5, 0.5};
  camera.up = {0.0, 1.0, 0.0};
  camera.orthographic = true;
  camera.viewHeight = 2.0;  // the cube covers the middle half of the image
  ReferenceOptions options;
  options.background = {0.25, 0.5, 0.75};
  options.threads = 2;
  options.tileSize = 5;
  options.integral.method = IntegrationMethod::Sampled;  // eight samples reach 0.995
  RenderStatistics stats;
  auto image = renderer.render(camera, 16, 16, *field, tf, options, &stats);
  REQUIRE(image.ok());
  REQUIRE(image->at(0, 0) == Rgba{0.25f, 0.5f, 0.75f, 0.0f});
  REQUIRE(image->at(15, 8) == Rgba{0.25f, 0.5f, 0.75f, 0.0f});
  // Opacity 0.5 per default step through the cube's full depth: terminates early.
  const Rgba& centre = image->at(8, 8);
  REQUIRE(centre.a >= kTerminationOpacity);
  REQUIRE(stats.rays == 256);
  REQUIRE(stats.raysHit == 64);
  REQUIRE(stats.terminatedEarly == 64);
  REQUIRE(stats.samples == 64 * 8);
  // The same render on one thread and other tiles is identical.
  options.threads = 1;
  options.tileSize = 16;
  auto again = renderer.render(camera, 16, 16, *field, tf, options);
  REQUIRE(again.ok());
  REQUIRE(again->pixels() == image->pixels());

  REQUIRE(!renderer.render(camera, 0, 16, *field, tf, options).ok());
  Camera bad = camera;
  bad.centre = bad.eye;
  REQUIRE(!renderer.render(bad, 16, 16, *field, tf, options).ok());
  TransferFunction empty;
  REQUIRE(!renderer.render(camera, 16, 16, *field, empty, options).ok());
  options.integral.step = -1.0;
  REQUIRE(!renderer.render(camera, 16, 16, *field, tf, options).ok());
}

TEST_CASE("reference renderer: an image larger than the memory fails before it is allocated",
          "[runtime]") {
  const Model model = test::unitCubeModel();
  auto field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  const TransferFunction tf = linearColourConstantOpacity(0.5, 0.0);
  const ReferenceRenderer renderer(model);
  Camera camera;
  camera.eye = {0.5, 0.5, 4.0};
  camera.centre = {0.5, 0.5, 0.5};
  camera.up = {0.0, 1.0, 0.0};
  ReferenceOptions options;
  options.threads = 1;

  // The budget is MemAvailable less a tenth, capped by the cgroup limit: never above the total.
  const MemoryBudget budget = hostMemoryBudget();
  CAPTURE(budget.bytes, budget.source);
  REQUIRE(budget.bytes > 0);
  REQUIRE(!budget.source.empty());

  const char* previous = std::getenv("XIRAY_MEMORY_LIMIT");
  const std::string saved = previous ? previous : "";
  REQUIRE(setenv("XIRAY_MEMORY_LIMIT", "1M", 1) == 0);
  REQUIRE(hostMemoryBudget().bytes == 1024 * 1024);
  // 512 × 512 × 16 bytes = 4 MiB > 1 MiB: refused, naming the size and both byte counts.
  auto refused = renderer.render(camera, 512, 512, *field, tf, options);
  REQUIRE(setenv("XIRAY_MEMORY_LIMIT", "64K", 1) == 0);
  // 64 × 64 × 16 = 64 KiB: exactly the budget, allowed.
  auto fits = renderer.render(camera, 64, 64, *field, tf, options);
  REQUIRE(setenv("XIRAY_MEMORY_LIMIT", "lots", 1) == 0);
  const MemoryBudget ignored = hostMemoryBudget();  // not a byte count: the system's figure
  if (previous)
    setenv("XIRAY_MEMORY_LIMIT", saved.c_str(), 1);
  else
    unsetenv("XIRAY_MEMORY_LIMIT");

  REQUIRE(!refused.ok());
  CAPTURE(refused.error());
  CHECK(refused.error().find("512x512") != std::string::npos);
  CHECK(refused.error().find("4.0 MiB (4194304 bytes)") != std::string::npos);
  CHECK(refused.error().find("1.0 MiB (1048576 bytes)") != std::string::npos);
  CHECK(refused.error().find("XIRAY_MEMORY_LIMIT=1M") != std::string::npos);
  REQUIRE(fits.ok());
  CHECK(fits->width() == 64);
  CHECK(ignored.source.find("XIRAY_MEMORY_LIMIT='lots' ignored") != std::string::npos);
  CHECK(formatByteCount(16ull << 30) == "16.0 GiB");
  CHECK(formatByteCount(1536) == "1.5 KiB");
  CHECK(formatByteCount(12) == "12 B");
}
