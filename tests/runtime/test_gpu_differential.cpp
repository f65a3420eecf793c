// Differential tests of the GLSL twins of core functions (docs/conventions.md "C++ and
// GLSL"): seeded inputs, face points, the heart's collapsed apex (near-singular J) and points
// outside, dispatched on the Vulkan device (lavapipe here) through shaders/differential.comp,
// compared with core/bernstein.h, core/coordinate_system.h, core/element.h, core/newton.h,
// core/field.h, core/integral.h (compositing, termination, the first sample), core/camera.h
// (pixel rays), core/transfer_function.h (lookup) and core/segments.h (the exact face crossings
// that shaders/face_hit.glsl refinePeeledHit refines) at stated tolerances, in float and double (a device without shaderFloat64
// fails).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/integral.h"
#include "core/faces.h"
#include "core/newton.h"
#include "core/segments.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"
#include "tests/core/test_elements.h"
#include "tests/runtime/differential_runner.h"

using namespace xiray;

namespace {

// Tolerances per precision. Relative ones multiply the item's own scale (stated per test).
struct Precision {
  bool isDouble;
  double basis;     // absolute, Bernstein values and derivatives (|B| <= 1, |dB| <= 3)
  double relative;  // evaluation, conversion, Jacobian: × scale of the quantity
  double xi;        // Newton ξ agreement on well-conditioned points
  double residual;  // Newton |X(ξ_gpu) − x| / diameter on near-singular points
};
// Measured on lavapipe: float 3.1e-7, 1.4e-6, 3.4e-6, 1.8e-5; double 0, 7.8e-16, 7.5e-15,
// 5.2e-16.
constexpr Precision kFloat{false, 2e-6, 4e-6, 1e-5, 1e-4};
constexpr Precision kDouble{true, 1e-14, 1e-14, 1e-12, 1e-13};

// A cylindrical-polar element: r = 1 + ξ1, θ = 0.8·ξ2 + 0.1·ξ3, z = ξ3 + 0.1·ξ1 (trilinear).
Element cylindricalElement() {
  BernsteinVolume g({1, 1, 1}, 3);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        g.at(i, j, k, 0) = 1.0 + i;
        g.at(i, j, k, 1) = 0.8 * j + 0.1 * k;
        g.at(i, j, k, 2) = k + 0.1 * i;
      }
  return Element({CoordinateSystemType::CylindricalPolar, 1.0}, std::move(g));
}

// Rectangular, cylindrical and prolate (heart) elements in one model.
Model mixedModel() {
  Result<Model> heart = makeBuiltinModel("heart");
  if (!heart) FAIL(heart.error());
  Model m;
  m.name = "differential";
  std::mt19937 rng(7);
  m.elements.push_back(test::distortedTricubic(rng, 0.1));
  m.elements.push_back(test::distortedTricubic(rng, 0.15, 2.0));
  m.elements.push_back(cylindricalElement());
  for (const Element& e : heart->elements) m.elements.push_back(e);
  return m;
}
constexpr int kFirstHeartElement = 3;

bool isApexElement(const Model& m, int e) {
  // Elements whose ξ2 = 0 face is the collapsed apex (degenerate).
  const Element& el = m.elements[e];
  return (el.worldFromXi({0.1, 0.0, 0.5}) - el.worldFromXi({0.9, 0.0, 0.5})).norm() <
         1e-9 * el.diameter();
}

// Seeded ξ: interior points, then points on each of the 6 faces.
std::vector<Eigen::Vector3d> seededXi(std::mt19937& rng, int interior, int perFace) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int n = 0; n < interior; ++n) out.push_back({u(rng), u(rng), u(rng)});
  for (int f = 0; f < 6; ++f)
    for (int n = 0; n < perFace; ++n) out.push_back(faceXi(f, u(rng), u(rng)));
  return out;
}

double maxAbs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

Eigen::Vector3d vec(const double* p) { return {p[0], p[1], p[2]}; }
Eigen::Matrix3d rowMajor(const double* p) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p);
}

/// Float and double. The double half belongs to every test: on a device without shaderFloat64
/// the test fails (after its float half) rather than passing on the float half alone.
std::vector<Precision> precisions(const VulkanContext& ctx) {
  std::vector<Precision> p{kFloat};
  if (ctx.hasShaderFloat64())
    p.push_back(kDouble);
  else
    FAIL_CHECK("the test device " << ctx.deviceName()
                                  << " has no shaderFloat64: the double half cannot run "
                                     "(lavapipe has it)");
  return p;
}

}  // namespace

TEST_CASE("GPU differential: 1-D Bernstein and derivative", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Model empty;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<test::DiffItem> items;
  for (int p = 0; p <= 3; ++p)
    for (int n = 0; n < 50; ++n) items.push_back({double(p), {n == 0 ? 0.0 : n == 1 ? 1.0 : u(rng), 0, 0}});
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, empty, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffBernstein, items);
    double err = 0.0;
    for (size_t i = 0; i < items.size(); ++i) {
      double b[4] = {0, 0, 0, 0}, db[4] = {0, 0, 0, 0};
      // The float kernel sees t rounded to float; so does the reference.
      const double t = prec.isDouble ? items[i].a[0] : double(float(items[i].a[0]));
      bernsteinWithDerivative(int(items[i].id), t, b, db);
      for (int k = 0; k < 4; ++k) {
        err = std::max(err, std::abs(out[i * gpu::kDiffOutputStride + k] - b[k]));
        err = std::max(err, std::abs(out[i * gpu::kDiffOutputStride + 4 + k] - db[k]));
      }
    }
    CAPTURE(err);
    REQUIRE(err <= prec.basis);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: tensor Bernstein with ξ-gradient, conversion, X and J", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const Model model = mixedModel();
  std::mt19937 rng(2);
  std::vector<test::DiffItem> items;
  for (int e = 0; e < int(model.elements.size()); ++e)
    for (const Eigen::Vector3d& xi : seededXi(rng, 30, 3)) items.push_back({double(e), xi});
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, model, prec.isDouble);
    const std::vector<double> comp = runner.run(gpu::kDiffComponents, items);
    const std::vector<double> world = runner.run(gpu::kDiffWorldJacobian, items);
    // Conversion at the components q(ξ) of each item.
    std::vector<test::DiffItem> qItems = items;
    for (test::DiffItem& it : qItems) it.a = model.elements[int(it.id)].components(it.a);
    const std::vector<double> conv = runner.run(gpu::kDiffConversion, qItems);
    double errComponents = 0, errConversion = 0, errWorld = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      const Element& el = model.elements[int(items[i].id)];
      const double* c = &comp[i * gpu::kDiffOutputStride];
      const double* w = &world[i * gpu::kDiffOutputStride];
      const double* v = &conv[i * gpu::kDiffOutputStride];
      Eigen::Vector3d q;
      double grad[9];
      el.geometry().evaluateWithGradient(items[i].a, q.data(), grad);
      const Eigen::Matrix3d dq = rowMajor(grad);
      // Scale: the largest control value (bounds q and, ×3, its ξ-derivatives).
      double scale = 0;
      for (double x : el.geometry().coeffs()) scale = std::max(scale, std::abs(x));
      errComponents = std::max(errComponents, std::max((vec(c) - q).cwiseAbs().maxCoeff(),
                                                       maxAbs(rowMajor(c + 3) - dq)) /
                                                  (3 * scale));
      Eigen::Vector3d x;
      Eigen::Matrix3d dxdq, j;
      el.coordinates().toCartesianWithJacobian(qItems[i].a, x, dxdq);
      const double convScale = std::max(x.cwiseAbs().maxCoeff(), maxAbs(dxdq)) + 1.0;
      errConversion = std::max(errConversion, std::max((vec(v) - x).cwiseAbs().maxCoeff(),
                                                       maxAbs(rowMajor(v + 3) - dxdq)) /
                                                  convScale);
      el.worldAndJacobian(items[i].a, x, j);
      const double worldScale = std::max(el.diameter(), maxAbs(j));
      errWorld = std::max(errWorld, std::max((vec(w) - x).cwiseAbs().maxCoeff(),
                                             maxAbs(rowMajor(w + 3) - j)) /
                                        worldScale);
    }
    CAPTURE(errComponents, errConversion, errWorld);
    REQUIRE(errComponents <= prec.relative);
    REQUIRE(errConversion <= prec.relative);
    REQUIRE(errWorld <= prec.relative);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: one damped Newton step", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const Model model = mixedModel();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 0.9), d(-0.05, 0.05);
  std::vector<test::DiffItem> items;
  for (int e = 0; e < int(model.elements.size()); ++e)
    for (int n = 0; n < 20; ++n) {
      const Eigen::Vector3d target{u(rng), u(rng), u(rng)};
      const Eigen::Vector3d start = target + Eigen::Vector3d(d(rng), d(rng), d(rng));
      items.push_back({double(e), start, model.elements[e].worldFromXi(target)});
    }
  gpu::GpuNewtonOptions options{};
  options.xiSlack = 1e-6f;
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, model, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffNewtonStep, items, options);
    double err = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      const Element& el = model.elements[int(items[i].id)];
      // Reference: the first step of inverseMap from the given ξ (core/newton.cpp), which in
      // this neighbourhood is the full step J⁻¹·(x − X(ξ)) (it lowers the residual; checked).
      Eigen::Vector3d x, delta;
      Eigen::Matrix3d j;
      el.worldAndJacobian(items[i].a, x, j);
      REQUIRE(solveJacobian(j, items[i].b - x, delta));
      const Eigen::Vector3d next = (items[i].a + delta).cwiseMax(-1e-6).cwiseMin(1 + 1e-6);
      REQUIRE((el.worldFromXi(next) - items[i].b).norm() < (x - items[i].b).norm());
      const double* o = &out[i * gpu::kDiffOutputStride];
      CAPTURE(i);
      REQUIRE(o[3] == 1.0);
      err = std::max(err, (vec(o) - next).cwiseAbs().maxCoeff());
    }
    CAPTURE(err);
    REQUIRE(err <= prec.xi);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: Newton inverse map inside, on faces, at the apex and outside",
          "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  const Model model = mixedModel();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0), in(0.05, 0.95);
  enum Kind { Interior, Face, Apex, Outside };
  std::vector<test::DiffItem> items;
  std::vector<Kind> kinds;
  auto add = [&](int e, const Eigen::Vector3d& xi, Kind k) {
    items.push_back({double(e), {0, 0, 0}, model.elements[e].worldFromXi(xi), {0.5, 0.5, 0.5}});
    kinds.push_back(k);
  };
  for (int e = 0; e < int(model.elements.size()); ++e) {
    for (int n = 0; n < 24; ++n) add(e, {in(rng), in(rng), in(rng)}, Interior);
    for (int f = 0; f < 6; ++f) {
      Eigen::Vector3d xi = faceXi(f, in(rng), in(rng));
      add(e, xi, isApexElement(model, e) && f == 2 ? Apex : Face);
    }
    if (isApexElement(model, e))
      for (int n = 0; n < 8; ++n) add(e, {u(rng), 1e-3 * u(rng), u(rng)}, Apex);
    // Outside: one ξ component beyond the cube by 0.15–0.3 (the polynomial's extension).
    for (int n = 0; n < 6; ++n) {
      Eigen::Vector3d xi{in(rng), in(rng), in(rng)};
      xi[n % 3] = n < 3 ? -0.15 - 0.15 * u(rng) : 1.15 + 0.15 * u(rng);
      add(e, xi, Outside);
    }
  }
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    NewtonOptions cpuOptions;  // double defaults, the reference
    gpu::GpuNewtonOptions options{};
    options.initialGuess = gpu::kGuessBestOfGrid;
    options.maxIterations = prec.isDouble ? 16 : gpu::kFloatMaxIterations;
    options.polishIterations = 2;
    options.residualTolerance = prec.isDouble ? 1e-10f : gpu::kFloatResidualTolerance;
    options.xiSlack = 1e-6f;
    test::DiffRunner runner(ctx, model, prec.isDouble);
    const std::vector<double> out = runner.run(gpu::kDiffInverseMap, items, options);
    double errXi = 0, errApex = 0;
    int interiorChecked = 0, apexChecked = 0, outsideChecked = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      const int e = int(items[i].id);
      const Element& el = model.elements[e];
      const double* o = &out[i * gpu::kDiffOutputStride];
      const InverseResult ref = inverseMap(el, items[i].b, cpuOptions);
      CAPTURE(i, e, kinds[i], toString(ref.status), o[3], o[4], o[5]);
      if (kinds[i] == Outside) {
        if (ref.status == InverseStatus::Inside) continue;  // the extension folded back inside
        REQUIRE(o[3] != double(gpu::kStatusInside));
        ++outsideChecked;
        continue;
      }
      if (kinds[i] == Apex) {
        // ξ is not unique along the collapsed edge, and Newton converges only linearly there
        // (singular J): in float 8 iterations may stop just short of the tolerance. Compare
        // the world residual instead of ξ and accept NotConverged with a small residual.
        REQUIRE((o[3] == double(gpu::kStatusInside) ||
                 o[3] == double(gpu::kStatusNotConverged)));
        errApex = std::max(errApex, (el.worldFromXi(vec(o)) - items[i].b).norm() / el.diameter());
        ++apexChecked;
      } else {
        REQUIRE(o[3] == double(gpu::kStatusInside));
        REQUIRE(ref.status == InverseStatus::Inside);
        errXi = std::max(errXi, (vec(o) - ref.xi).cwiseAbs().maxCoeff());
        ++interiorChecked;
      }
    }
    CAPTURE(errXi, errApex, interiorChecked, apexChecked, outsideChecked);
    REQUIRE(interiorChecked > 500);
    REQUIRE(apexChecked >= 32);
    REQUIRE(outsideChecked > 100);
    REQUIRE(errXi <= prec.xi);
    REQUIRE(errApex <= prec.residual);
  }
  test::requireNoValidationErrors(ctx);
}

TEST_CASE("GPU differential: trilinear grid field", "[gpu]") {
  VulkanContext& ctx = test::gpuTestContext();
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  int gridField = -1;
  for (int f = 0; f < int(heart->fields.size()); ++f)
    if (heart->fields[f].representation == FieldRepresentation::Grid) gridField = f;
  REQUIRE(gridField >= 0);
  const Field& field = heart->fields[gridField];
  ScalarFieldRef ref;
  ref.field = gridField;
  ref.component = 0;
  ref.label = field.name;
  std::mt19937 rng(5);
  std::vector<test::DiffItem> items;
  for (int e = 0; e < int(heart->elements.size()); ++e)
    for (const Eigen::Vector3d& xi : seededXi(rng, 40, 4)) items.push_back({double(e), xi});
  std::vector<double> lo, hi;
  field.range(lo, hi);
  const double scale = std::max(std::abs(lo[0]), std::abs(hi[0]));
  for (const Precision& prec : precisions(ctx)) {
    CAPTURE(prec.isDouble);
    test::DiffRunner runner(ctx, *heart, prec.isDouble, &ref);
    const std::vector<double> out = runner.run(gpu::kDiffGridField, items);
    double err = 0;
    for (size_t i = 0; i < items.size(); ++i) {
      std::vector<double> value(field.components), gradient(3 * field.components);
      evaluateGrid(field.grid[int(items[i].id)], field.components, items[i].a, value.data(),
                   gradient.data());
      const double* o = &out[i * gpu::kDiffOutputStride];
      // Values are stored as float on the GPU: the float rounding of the samples bounds the
      // agreement in both precisions. Gradients scale with the cell count (≤ 10).
      err = std::max(err, std::abs(o[0] - value[0]) / scale);
      for (int a = 0; a < 3; ++a) err = std::max(err, std::abs(o[1 + a] - gradient[a]) / (20 * scale));
    }
    CAPTURE(err);
    REQUIRE(err <= 5e-7);  // measured 1.4e-7 (float), 4.1e-8 (double)
  }
  test::requireNoValidationErrors(ctx);
}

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
  SegmentWorkspace ws;
  std::vector<RaySegment> segments;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const Ray ray = camera.rayAt(x + 0.5, y + 0.5, n, n);
      segmenter.trace(ray.origin, ray.direction, ws, segments);
      for (const RaySegment& seg : segments)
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
          item.e0 = s + 2e-3 * el.diameter() * u(rng);
          item.e1 = face + (boundary ? 8 : 0) + (entry ? 16 : 0);
          items.push_back(item);
          exactS.push_back(s);
          exactXi.push_back(xi);
          diameters.push_back(el.diameter());
          boundaryItems += boundary ? 1 : 0;
        }
    }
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
