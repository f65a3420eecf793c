// The surface colour map (runtime/surface_renderer.h) on a unit cube with a linear field,
// against the analytic entry points of the camera rays.
#include <algorithm>
#include <cmath>
#include <optional>

#include <catch2/catch.hpp>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/model.h"
#include "core/transfer_function.h"
#include "runtime/surface_renderer.h"
#include "tests/runtime/unit_cube_model.h"

using namespace xiray;

namespace {

// Where the ray enters the unit cube (slab method), if it does.
std::optional<Eigen::Vector3d> cubeEntry(const Ray& ray) {
  double t0 = -1e300, t1 = 1e300;
  for (int a = 0; a < 3; ++a) {
    const double o = ray.origin[a], d = ray.direction[a];
    if (std::abs(d) < 1e-15) {
      if (o < 0.0 || o > 1.0) return std::nullopt;
      continue;
    }
    double ta = (0.0 - o) / d, tb = (1.0 - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 < t1) || t1 < 0.0) return std::nullopt;
  return ray.at(t0);
}

}  // namespace

TEST_CASE("Surface map: the colours are the transfer function's at the analytic value",
          "[surface]") {
  const Model cube = test::unitCubeModel();
  const ScalarFieldRef field = resolveScalarField(cube, "linear").value();
  const TransferFunction tf = transferFunctionPreset("viridis").value().rescaledTo(0.1, 0.9);
  const Camera camera = orbitCamera(cube.bounds(), OrbitParameters{});
  const int size = 128;
  for (int faceSet : {-1, 5}) {  // every exterior face; ξ3 = 1 (the top, seen from above)
    SurfaceOptions options;
    options.face = faceSet;
    options.isolines = {0.5};
    options.isolineColour = {1.0, 0.0, 0.0};
    Image image(size, size, Rgba{0.0f, 0.0f, 0.0f, 1.0f});
    const long drawn = drawSurface(image, cube, field, tf, camera, options);
    long compared = 0, wrongColour = 0, wrongCoverage = 0, isoline = 0, isolineOff = 0;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        const std::optional<Eigen::Vector3d> p = cubeEntry(camera.ray(x, y, size, size));
        const bool expected = p && (faceSet < 0 || std::abs(p->z() - 1.0) < 1e-9);
        const Rgba got = image.at(x, y);
        const bool covered = got.r != 0.0f || got.g != 0.0f || got.b != 0.0f;
        if (covered != expected) {
          ++wrongCoverage;  // rays through the cube's edges, within rounding
          continue;
        }
        if (!expected) continue;
        const double v = 0.1 + 0.6 * p->x() + 0.2 * p->y();
        if (got.r == 1.0f && got.g == 0.0f && got.b == 0.0f) {
          // On the isoline: 0.5 lies between the analytic value here and at the right or
          // the lower neighbour (on the surface too).
          ++isoline;
          bool crosses = false;
          for (auto [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
            const std::optional<Eigen::Vector3d> q = cubeEntry(camera.ray(nx, ny, size, size));
            if (!q || (faceSet >= 0 && std::abs(q->z() - 1.0) >= 1e-9)) continue;
            const double w = 0.1 + 0.6 * q->x() + 0.2 * q->y();
            crosses = crosses || (v - 0.5) * (w - 0.5) <= 0.0;
          }
          if (!crosses) ++isolineOff;
          continue;
        }
        const Eigen::Vector4d want = tf.lookup(v);
        ++compared;
        if (std::max({std::abs(got.r - want[0]), std::abs(got.g - want[1]),
                      std::abs(got.b - want[2])}) > 2.0 / 255.0)
          ++wrongColour;
      }
    CAPTURE(faceSet, drawn, compared, wrongColour, wrongCoverage, isoline, isolineOff);
    CHECK(compared > (faceSet < 0 ? 2000 : 500));
    CHECK(wrongColour == 0);
    CHECK(wrongCoverage <= compared / 200);
    CHECK(isoline > 20);
    CHECK(isolineOff == 0);
  }
}

TEST_CASE("Surface map: face sets parse", "[surface]") {
  CHECK(parseSurfaceFaces("exterior").value() == -1);
  CHECK(parseSurfaceFaces("xi1=0").value() == 0);
  CHECK(parseSurfaceFaces("xi3=0").value() == 4);
  CHECK(parseSurfaceFaces("xi3=1").value() == 5);
  CHECK_FALSE(parseSurfaceFaces("xi4=0").ok());
  CHECK_FALSE(parseSurfaceFaces("endocardium").ok());
}
