// Differential tests of the GLSL twins a frame runs per sample and per pixel
// (docs/conventions.md "C++ and GLSL"), dispatched through shaders/differential.comp on the
// Vulkan device (lavapipe here) in float and double kernels: compositing, opacity correction,
// termination and the first sample index (core/integral.h), pixel rays (core/camera.h), the
// transfer-function lookup (core/transfer_function.h), the pre-integrated interval
// (core/preintegration.h), and the refinement of peeled hits
// (shaders/face_hit.glsl) against the exact face crossings of core/segments.h. The element
// twins are in test_gpu_differential.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/faces.h"
#include "core/integral.h"
#include "core/preintegration.h"
#include "core/segments.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"
#include "tests/runtime/differential_runner.h"

using namespace xiray;
using test::Precision;
using test::precisions;
using test::vec;

TEST_CASE("GPU differential: compositing, opacity correction and termination", "[gpu]") {
  // integral.glsl composites in float in both kernel precisions; the reference composites
  // the float-rounded inputs in double.
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double ratios[] = {0.25, 0.5, 1.0, 1.7, 3.0};
  std::vector<test::DiffItem> items;
  for (int n = 0; n < 400; ++n) {
    // Accumulated opacities over [0, 1), a quarter of them close to the termination opacity.
    const double a = n % 4 == 0 ? kTerminationOpacity - 0.01 + 0.02 * u(rng) : u(rng);
    const double alpha = n % 50 == 0 ? (n % 100 == 0 ? 0.0 : 1.0) : u(rng);
    items.push_back({0.0,
                     {u(rng) * a, u(rng) * a, u(rng) * a},
                     {u(rng), u(rng), u(rng)},
                     {std::min(a, 0.999), alpha, ratios[n % 5]}});
  }
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, empty, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffComposite, items);
    double err = 0.0, opacityErr = 0.0;
    int terminationChecked = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      const test::DiffItem& it = items[i];
      auto f = [](double v) { return double(float(v)); };
      Eigen::Vector4d acc(f(it.a[0]), f(it.a[1]), f(it.a[2]), f(it.c[0]));
      const Eigen::Vector4d sample(f(it.b[0]), f(it.b[1]), f(it.b[2]), f(it.c[1]));
      const double ratio = f(it.c[2]);
      compositeSample(acc, sample, ratio);
      const double* o = &out[i * gpu::kDiffOutputStride];
      for (int k = 0; k < 4; ++k) err = std::max(err, std::abs(o[k] - acc[k]));
      opacityErr = std::max(opacityErr, std::abs(o[4] - correctedOpacity(sample[3], ratio)));
      // The flag where float rounding cannot decide it.
      if (std::abs(acc[3] - kTerminationOpacity) > 1e-5) {
        CAPTURE(i, acc[3]);
        REQUIRE((o[5] == 1.0) == rayTerminated(acc));
        ++terminationChecked;
      }
    }
    CAPTURE(err, opacityErr, terminationChecked);
    REQUIRE(err <= 2e-6);
    REQUIRE(opacityErr <= 2e-6);
    REQUIRE(terminationChecked > 350);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: first sample index", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<test::DiffItem> items;
  for (int n = 0; n < 300; ++n) {
    const double step = 0.005 + 0.5 * u(rng);
    double s = -1.0 + 41.0 * u(rng);
    // A third exactly on a sample position (in float, as the float kernel sees it), a third
    // one float ulp beside one.
    if (n % 3 != 0) {
      const float k = float(std::floor(std::max(s, 1.0) / step));
      const float onSample = k * float(step);
      s = n % 3 == 1 ? onSample : std::nextafter(onSample, n % 2 ? 1e9f : -1e9f);
    }
    items.push_back({0.0, {s, step, 0.0}});
  }
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, empty, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffFirstSample, items);
    int compared = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      const int64_t k = static_cast<int64_t>(out[i * gpu::kDiffOutputStride]);
      CAPTURE(i, items[i].a[0], items[i].a[1], k);
      if (prec.isDouble) {
        REQUIRE(k == firstSampleIndex(items[i].a[0], items[i].a[1]));
        ++compared;
        continue;
      }
      // Float: the defining property in float products, and the core's index wherever
      // double and float products cannot disagree.
      const float s = float(items[i].a[0]), step = float(items[i].a[1]);
      if (s <= 0.0f) {
        REQUIRE(k == 0);
        continue;
      }
      REQUIRE(float(k) * step >= s);
      REQUIRE(float(k - 1) * step < s);
      const double q = double(s) / double(step);
      if (std::abs(q - std::round(q)) > 1e-4) {
        REQUIRE(k == firstSampleIndex(s, step));
        ++compared;
      }
    }
    CAPTURE(compared);
    REQUIRE(compared >= 80);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: pixel rays, perspective and orthographic", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const Box3 box = heart->bounds();
  const double scale = (box.hi - box.lo).norm();
  Model empty;
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int width = 320, height = 200;
  std::vector<test::DiffItem> items;
  for (int n = 0; n < 200; ++n) {
    const double x = n == 0 ? 0.0 : n == 1 ? double(width) : width * u(rng);
    const double y = n == 0 ? 0.0 : n == 1 ? double(height) : height * u(rng);
    items.push_back({0.0, {x, y, 0.0}});
  }
  for (bool ortho : {false, true}) {
    OrbitParameters orbit;
    orbit.azimuthDegrees = 40.0;
    orbit.elevationDegrees = -25.0;
    orbit.up = {0.0, 1.0, 0.3};
    const Camera camera = orbitCamera(box, orbit, 35.0, ortho);
    for (const Precision& prec : precisions(ctx)) {
      CAPTURE(ortho, prec.isDouble);
      test::DiffRunner runner(ctx, empty, prec.isDouble);
      runner.setCamera(toGpuCamera(camera, width, height));
      const std::vector<double> out = runner.run(gpu::kDiffCameraRay, items);
      double originErr = 0.0, directionErr = 0.0;
      for (size_t i = 0; i < items.size(); ++i) {
        const Ray ray = camera.rayAt(items[i].a[0], items[i].a[1], width, height);
        const double* o = &out[i * gpu::kDiffOutputStride];
        originErr = std::max(originErr, (vec(o) - ray.origin).norm() / scale);
        directionErr = std::max(directionErr, (vec(o + 3) - ray.direction).norm());
      }
      // camera.glsl is float in both kernels.
      CAPTURE(originErr, directionErr);
      REQUIRE(originErr <= 2e-6);
      REQUIRE(directionErr <= 2e-6);
    }
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: transfer-function lookup", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const std::string& name : transferFunctionPresetNames()) {
    Result<TransferFunction> preset = transferFunctionPreset(name);
    REQUIRE(preset.ok());
    // As uploaded: points in float; the reference looks the float-rounded values up.
    const TransferFunction tf = preset->rescaledTo(-3.0, 7.0);
    TransferFunction rounded = tf;
    for (TransferFunctionPoint& p : rounded.points)
      for (double* v : {&p.x, &p.r, &p.g, &p.b, &p.a}) *v = double(float(*v));
    const double lo = tf.domainLo(), hi = tf.domainHi(), w = hi - lo;
    std::vector<test::DiffItem> items;
    const double count = double(tf.points.size());
    for (const TransferFunctionPoint& p : rounded.points) {
      items.push_back({count, {p.x, 0, 0}});
      items.push_back({count, {std::nextafter(float(p.x), -1e9f), 0, 0}});
    }
    for (int n = 0; n < 300; ++n) items.push_back({count, {lo - 0.2 * w + 1.4 * w * u(rng), 0, 0}});
    items.push_back({count, {std::numeric_limits<double>::quiet_NaN(), 0, 0}});
    for (const Precision& prec : precisions(ctx)) {
      CAPTURE(name, prec.isDouble);
      test::DiffRunner runner(ctx, empty, prec.isDouble);
      runner.setTransferFunction(tf);
      const std::vector<double> out = runner.run(gpu::kDiffTransferLookup, items);
      double err = 0.0;
      for (size_t i = 0; i < items.size(); ++i) {
        const Eigen::Vector4d expected = rounded.lookup(double(float(items[i].a[0])));
        const double* o = &out[i * gpu::kDiffOutputStride];
        for (int k = 0; k < 4; ++k) err = std::max(err, std::abs(o[k] - expected[k]));
      }
      CAPTURE(err);
      REQUIRE(err <= 1e-6);
    }
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: pre-integrated interval compositing", "[gpu]") {
  // compositeInterval and preintegrationMean (shaders/preintegration.glsl) on the table that
  // uploadTransferFunction packs, against the C++ on the table in double: intervals across
  // many cells, within one, of one value, beyond the table's ends, across the three-band
  // preset's steps, and with a NaN end.
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const std::string& name : transferFunctionPresetNames()) {
    Result<TransferFunction> preset = transferFunctionPreset(name);
    REQUIRE(preset.ok());
    const TransferFunction tf = preset->rescale ? preset->rescaledTo(-3.0, 7.0) : *preset;
    const PreintegrationTable table = buildPreintegrationTable(tf);
    const double lo = tf.domainLo(), w = tf.domainHi() - lo, cell = 1.0 / table.cellsPerUnit;
    std::vector<test::DiffItem> items;
    for (int n = 0; n < 400; ++n) {
      const double vf = lo - 0.2 * w + 1.4 * w * u(rng);
      const double spans[] = {1.4 * w * (u(rng) - 0.5), 3.0 * cell * (u(rng) - 0.5),
                              0.3 * cell * u(rng), 0.0};
      test::DiffItem item{0, {vf, vf + spans[n % 4], 0.1 + 3.0 * u(rng)}};
      item.b = {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)};
      item.c = {0.9 * u(rng), 0, 0};
      items.push_back(item);
    }
    items.push_back({0, {std::numeric_limits<double>::quiet_NaN(), lo + 0.5 * w, 1.0}});
    for (const Precision& prec : precisions(ctx)) {
      CAPTURE(name, prec.isDouble);
      test::DiffRunner runner(ctx, empty, prec.isDouble);
      runner.setTransferFunction(tf);
      const std::vector<double> out = runner.run(gpu::kDiffCompositeInterval, items);
      double accErr = 0.0, meanErr = 0.0;
      for (size_t i = 0; i < items.size(); ++i) {
        // The values as the kernel reads them (float).
        const double vf = double(float(items[i].a[0])), vb = double(float(items[i].a[1]));
        Eigen::Vector4d acc(float(items[i].b[0]), float(items[i].b[1]), float(items[i].b[2]),
                            float(items[i].c[0]));
        compositeInterval(acc, table, vf, vb, double(float(items[i].a[2])));
        const Eigen::Vector4d mean = table.mean(vf, vb);
        const double* o = &out[i * gpu::kDiffOutputStride];
        CAPTURE(i, vf, vb, acc.transpose(), mean.transpose(), o[0], o[3], o[4]);
        if (std::isnan(vf)) {
          REQUIRE(o[3] == float(items[i].c[0]));  // nothing composited
          continue;
        }
        for (int k = 0; k < 4; ++k) {
          accErr = std::max(accErr, std::abs(o[k] - acc[k]));
          meanErr = std::max(meanErr, std::abs(o[4 + k] - mean[k]));
        }
      }
      CAPTURE(accErr, meanErr);
      // Float: the cell coordinate (up to ~1e3) is rounded by ~6e-5 of a cell, which moves the
      // weights of partial cells (measured: 4.3e-6 and 2.6e-6 at most).
      REQUIRE(accErr <= 2e-5);
      REQUIRE(meanErr <= 2e-5);
    }
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: refinePeeledHit finds the exact face crossings of the heart",
          "[gpu]") {
  // Every face crossing of 32² pixel rays through the heart (core/segments.h, double, exact),
  // handed to the GLSL refinement as a rasterised hit would be: (u, v) and s off by up to
  // 2e-3 (of the face, of the element's diameter). Interior and exterior faces, entries and
  // exits; a confirmed hit must be the exact crossing.
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const RaySegmenter segmenter(*heart);
  const Camera camera = orbitCamera(heart->bounds(), OrbitParameters{});
  const int n = 32;
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<test::DiffItem> items;
  std::vector<double> exactS, diameters;
  std::vector<Eigen::Vector3d> exactXi;
  int boundaryItems = 0;
  test::forEachPixelSegment(segmenter, camera, n, [&](const Ray& ray, const RaySegment& seg) {
    for (bool entry : {true, false}) {
      const int face = entry ? seg.faceIn : seg.faceOut;
      if (face < 0) continue;
      const Element& el = heart->elements[seg.element];
      const bool boundary = !segmenter.adjacency().neighbour[seg.element][face].valid();
      const Eigen::Vector3d xi = entry ? seg.xiIn : seg.xiOut;
      const double s = entry ? seg.sIn : seg.sOut;
      int ua, va;
      faceParameterAxes(face, ua, va);
      Eigen::Vector3d guess = xi;
      guess[ua] += 2e-3 * u(rng);
      guess[va] += 2e-3 * u(rng);
      test::DiffItem item{double(seg.element), guess, ray.origin, ray.direction};
      item.r[0] = s + 2e-3 * el.diameter() * u(rng);
      item.r[1] = face + (boundary ? 8 : 0) + (entry ? 16 : 0);
      items.push_back(item);
      exactS.push_back(s);
      exactXi.push_back(xi);
      diameters.push_back(el.diameter());
      boundaryItems += boundary ? 1 : 0;
    }
  });
  REQUIRE(items.size() > 800);
  REQUIRE(boundaryItems > 300);
  REQUIRE(items.size() - boundaryItems > 250);
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, *heart, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffRefineHit, items);
    // Float: the refinement's own stop (steps below 1e-5) and float positions; double: that
    // stop after quadratic convergence.
    const double tolerance = prec.isDouble ? 1e-8 : 5e-5;
    size_t confirmed = 0;
    double worstS = 0.0, worstXi = 0.0;
    for (size_t i = 0; i < items.size(); ++i) {
      const double* o = &out[i * gpu::kDiffOutputStride];
      if (o[4] != 1.0) continue;
      ++confirmed;
      worstS = std::max(worstS, std::abs(o[3] - exactS[i]) / diameters[i]);
      worstXi = std::max(worstXi, (vec(o) - exactXi[i]).cwiseAbs().maxCoeff());
    }
    CAPTURE(items.size(), boundaryItems, confirmed, worstS, worstXi);
    REQUIRE(worstS <= tolerance);
    REQUIRE(worstXi <= tolerance);
    REQUIRE(double(confirmed) >= 0.99 * double(items.size()));
  }
  test::requireNoValidationErrors(ctx);
}
