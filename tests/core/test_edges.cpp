// The element boundaries (core/edges.h): which edges, and where they are drawn.
#include <algorithm>
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/edges.h"
#include "core/image.h"
#include "core/model.h"

using namespace xiray;

namespace {

// Unit cubes side by side along x (trilinear identity maps shifted by their index); with
// `collapse`, the first cube's corners (0, 1, 0) and (1, 1, 0) meet at their midpoint.
Model cubes(int count, bool collapse = false) {
  Model m;
  m.name = "cubes";
  for (int n = 0; n < count; ++n) {
    BernsteinVolume geometry({1, 1, 1}, 3);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          geometry.at(i, j, k, 0) = n + i;
          geometry.at(i, j, k, 1) = j;
          geometry.at(i, j, k, 2) = k;
          if (collapse && n == 0 && j == 1 && k == 0) geometry.at(i, j, k, 0) = 0.5;
        }
    m.elements.emplace_back(CoordinateSystem{}, geometry);
  }
  return m;
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

}  // namespace

TEST_CASE("Camera::project inverts Camera::rayAt", "[edges]") {
  const Box3 box{Eigen::Vector3d(-1, -2, 0), Eigen::Vector3d(3, 1, 2)};
  for (bool ortho : {false, true}) {
    OrbitParameters orbit;
    orbit.azimuthDegrees = 40.0;
    orbit.elevationDegrees = -15.0;
    const Camera camera = orbitCamera(box, orbit, 35.0, ortho);
    for (auto [x, y] : {std::pair{10.25, 20.5}, std::pair{199.0, 3.75}, std::pair{100.0, 75.0}}) {
      const Ray ray = camera.rayAt(x, y, 200, 150);
      double px = 0, py = 0, s = 0;
      REQUIRE(camera.project(ray.at(7.5), 200, 150, px, py, s));
      CAPTURE(ortho, x, y, px, py, s);
      CHECK(std::abs(px - x) < 1e-9);
      CHECK(std::abs(py - y) < 1e-9);
      CHECK(std::abs(s - 7.5) < 1e-9);
    }
  }
  // Behind the eye: no projection.
  const Camera camera = orbitCamera(box, OrbitParameters{});
  double px, py, s;
  CHECK_FALSE(camera.project(camera.eye - camera.forward(), 64, 64, px, py, s));
}

TEST_CASE("modelEdges: shared edges once, collapsed edges not at all", "[edges]") {
  CHECK(modelEdges(cubes(1)).size() == 12);
  CHECK(modelEdges(cubes(2)).size() == 20);  // the shared face's 4 edges once
  CHECK(modelEdges(cubes(1, true)).size() == 11);
  // The built-in heart: 4 × 4 × 1 elements around a collapsed apex.
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const std::vector<ElementEdge> edges = modelEdges(*heart);
  // Each element's 12 edges less the shared ones and the apex's collapsed edges: far fewer
  // than 16 × 12, and none of length zero.
  CHECK(edges.size() < 16 * 12);
  CHECK(edges.size() > 16 * 4);
}

TEST_CASE("drawEdges: the unit cube's edge pixels lie on its projected edges", "[edges]") {
  const Model cube = cubes(1);
  const std::vector<ElementEdge> edges = modelEdges(cube);
  REQUIRE(edges.size() == 12);
  const int width = 160, height = 120;
  for (bool ortho : {false, true}) {
    OrbitParameters orbit;
    orbit.azimuthDegrees = 30.0;
    orbit.elevationDegrees = 20.0;
    const Camera camera = orbitCamera(cube.bounds(), orbit, 30.0, ortho);
    Image image(width, height, Rgba{0.0f, 0.0f, 0.0f, 1.0f});
    const long drawn = drawEdges(image, cube, edges, camera, EdgeStyle{{1.0, 0.5, 0.0}, 1.0});
    // The 12 cube edges projected (straight: the map is the identity).
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> projected;
    for (int axis = 0; axis < 3; ++axis)
      for (int corner = 0; corner < 4; ++corner) {
        Eigen::Vector3d a = Eigen::Vector3d::Zero();
        a[(axis + 1) % 3] = corner & 1;
        a[(axis + 2) % 3] = (corner >> 1) & 1;
        Eigen::Vector3d b = a;
        b[axis] = 1.0;
        Eigen::Vector2d pa, pb;
        double s;
        REQUIRE(camera.project(a, width, height, pa.x(), pa.y(), s));
        REQUIRE(camera.project(b, width, height, pb.x(), pb.y(), s));
        projected.push_back({pa, pb});
      }
    long off = 0;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const Rgba p = image.at(x, y);
        if (p.r == 0.0f) continue;
        CHECK(p.r == 1.0f);
        CHECK(p.g == 0.5f);
        const Eigen::Vector2d centre(x + 0.5, y + 0.5);
        double nearest = 1e9;
        for (const auto& [a, b] : projected) nearest = std::min(nearest, distanceToSegment(centre, a, b));
        if (nearest > 1.0) ++off;
      }
    CAPTURE(ortho, drawn);
    CHECK(off == 0);
    // And every edge is drawn: each point along each projected edge has a drawn pixel
    // within a pixel.
    long missing = 0;
    for (const auto& [a, b] : projected)
      for (int i = 0; i <= 100; ++i) {
        const Eigen::Vector2d p = a + (b - a) * (i / 100.0);
        bool found = false;
        for (int dy = -1; dy <= 1 && !found; ++dy)
          for (int dx = -1; dx <= 1 && !found; ++dx) {
            const int x = int(std::floor(p.x())) + dx, y = int(std::floor(p.y())) + dy;
            found = x >= 0 && y >= 0 && x < width && y < height && image.at(x, y).r > 0.0f;
          }
        if (!found) ++missing;
      }
    CHECK(missing == 0);
    CHECK(drawn > 100);
  }
}

TEST_CASE("drawEdges: a curved edge is followed, not cut by its chord", "[edges]") {
  // The built-in heart's circumferential edges are arcs: drawn as chords of a quarter turn
  // they would leave the curves by many pixels.
  Result<Model> heart = makeBuiltinModel("heart");
  REQUIRE(heart.ok());
  const std::vector<ElementEdge> edges = modelEdges(*heart);
  const Camera camera = orbitCamera(heart->bounds(), OrbitParameters{});
  const int size = 256;
  Image image(size, size, Rgba{0.0f, 0.0f, 0.0f, 1.0f});
  drawEdges(image, *heart, edges, camera, EdgeStyle{{1.0, 1.0, 1.0}, 1.0});
  // Every drawn pixel lies within a pixel of a point of some edge curve (sampled finely).
  std::vector<Eigen::Vector2d> points;
  for (const ElementEdge& edge : edges)
    for (int i = 0; i <= 2000; ++i) {
      const Eigen::Vector3d xi = edge.xiStart + (i / 2000.0) * (edge.xiEnd - edge.xiStart);
      Eigen::Vector2d p;
      double s;
      if (camera.project(heart->elements[edge.element].worldFromXi(xi), size, size, p.x(), p.y(), s))
        points.push_back(p);
    }
  long off = 0, drawn = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      if (image.at(x, y).r == 0.0f) continue;
      ++drawn;
      const Eigen::Vector2d centre(x + 0.5, y + 0.5);
      double nearest = 1e9;
      for (const Eigen::Vector2d& p : points) nearest = std::min(nearest, (p - centre).norm());
      if (nearest > 1.0) ++off;
    }
  CAPTURE(drawn);
  CHECK(drawn > 500);
  CHECK(off == 0);
}
