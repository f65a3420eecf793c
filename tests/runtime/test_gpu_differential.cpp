// Differential tests of the GLSL twins of core functions (docs/conventions.md "C++ and
// GLSL"): seeded inputs, face points, the heart's collapsed apex (near-singular J) and points
// outside, dispatched on the Vulkan device (lavapipe here) through shaders/differential.comp,
// compared with core/bernstein.h, core/coordinate_system.h, core/element.h, core/newton.h and
// core/field.h at stated tolerances, in float and double (a device without shaderFloat64
// fails).
#include <algorithm>
#include <random>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/newton.h"
#include "tests/core/test_elements.h"
#include "tests/runtime/differential_runner.h"

using namespace xiray;
using test::Precision;
using test::precisions;
using test::rowMajor;
using test::vec;

namespace {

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
