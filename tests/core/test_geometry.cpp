// Geometry queries (docs/design.md §2, §5): BVH, point location, faces, tessellation, adjacency.
#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <set>

#include <Eigen/Geometry>

#include "core/builtin.h"
#include "core/bvh.h"
#include "core/faces.h"
#include "core/locate.h"
#include "tests/core/geometry_models.h"
#include "tests/core/test_elements.h"

using namespace xiray;

namespace {

Model builtin(const std::string& name) {
  Result<Model> m = makeBuiltinModel(name);
  REQUIRE(m.ok());
  return std::move(m).value();
}

/// Random boxes of varied size, some overlapping, in [0, 10]³.
std::vector<Box3> randomBoxes(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> pos(0.0, 10.0), size(0.01, 2.0);
  std::vector<Box3> boxes(n);
  for (Box3& b : boxes) {
    b.lo = {pos(rng), pos(rng), pos(rng)};
    b.hi = b.lo + Eigen::Vector3d(size(rng), size(rng), size(rng));
  }
  return boxes;
}

Eigen::Vector3d randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Vector3d d;
  do d = {g(rng), g(rng), g(rng)};
  while (d.norm() < 1e-3);
  return d.normalized();
}

}  // namespace

TEST_CASE("rayBoxInterval: slabs, axis-parallel rays and clipping", "[core]") {
  Box3 b;
  b.lo = {0, 0, 0};
  b.hi = {1, 2, 3};
  double sIn, sOut;
  REQUIRE(rayBoxInterval(b, {-1, 0.5, 0.5}, {1, 0, 0}, 0.0, 1e300, sIn, sOut));
  CHECK(sIn == Approx(1.0));
  CHECK(sOut == Approx(2.0));
  CHECK_FALSE(rayBoxInterval(b, {-1, 2.5, 0.5}, {1, 0, 0}, 0.0, 1e300, sIn, sOut));
  CHECK_FALSE(rayBoxInterval(b, {-1, 0.5, 0.5}, {-1, 0, 0}, 0.0, 1e300, sIn, sOut));
  // Origin inside: clipped at sMin; sMax clips the exit.
  REQUIRE(rayBoxInterval(b, {0.5, 0.5, 0.5}, {0, 0, 1}, 0.0, 1.0, sIn, sOut));
  CHECK(sIn == 0.0);
  CHECK(sOut == 1.0);
  // A ray along a box face (d component 0, origin on the slab boundary) touches it.
  REQUIRE(rayBoxInterval(b, {0, -1, 1}, {0, 1, 0}, 0.0, 1e300, sIn, sOut));
  CHECK(sIn == Approx(1.0));
  CHECK(sOut == Approx(3.0));
}

TEST_CASE("BVH ray and point queries equal brute force", "[core]") {
  std::mt19937 rng(11);
  for (int n : {1, 2, 3, 17, 500}) {
    const std::vector<Box3> boxes = randomBoxes(rng, n);
    const Bvh bvh(boxes);
    CAPTURE(n);
    std::uniform_real_distribution<double> pos(-2.0, 12.0);
    int hitsTotal = 0;
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3d o{pos(rng), pos(rng), pos(rng)};
      const Eigen::Vector3d d = randomUnit(rng);
      const double sMax = q % 3 == 0 ? 5.0 : 1e300;
      std::vector<std::array<double, 3>> fromBvh, brute;
      bvh.queryRay(o, d, 0.0, sMax, [&](int item, double sIn, double sOut) {
        fromBvh.push_back({double(item), sIn, sOut});
      });
      for (int i = 0; i < n; ++i) {
        double sIn, sOut;
        if (rayBoxInterval(boxes[i], o, d, 0.0, sMax, sIn, sOut)) brute.push_back({double(i), sIn, sOut});
      }
      std::sort(fromBvh.begin(), fromBvh.end());
      CAPTURE(q, o.transpose(), d.transpose());
      REQUIRE(fromBvh == brute);
      hitsTotal += static_cast<int>(brute.size());

      std::vector<int> pBvh, pBrute;
      bvh.queryPoint(o, 0.0, [&](int item) { pBvh.push_back(item); });
      for (int i = 0; i < n; ++i)
        if (boxes[i].contains(o)) pBrute.push_back(i);
      std::sort(pBvh.begin(), pBvh.end());
      REQUIRE(pBvh == pBrute);
    }
    if (n == 500) CHECK(hitsTotal > 300);  // the queries are not trivially empty
  }
}

TEST_CASE("BVH over the tongue's element boxes equals brute force", "[core]") {
  const Model m = builtin("tongue");
  const std::vector<Box3> boxes = elementBoxes(m);
  const Bvh bvh(boxes);
  REQUIRE(bvh.itemCount() == 64);
  const Box3 all = m.bounds();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int q = 0; q < 500; ++q) {
    const Eigen::Vector3d x = all.lo + (all.hi - all.lo).cwiseProduct(
                                           Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    std::vector<int> a, b;
    bvh.queryPoint(x, 0.0, [&](int e) { a.push_back(e); });
    for (int e = 0; e < 64; ++e)
      if (boxes[e].contains(x)) b.push_back(e);
    std::sort(a.begin(), a.end());
    CAPTURE(q);
    REQUIRE(a == b);
  }
}

TEST_CASE("Point location round trips ξ → x → (element, ξ) on the heart and tongue", "[core]") {
  for (const char* name : {"heart", "tongue"}) {
    const Model m = builtin(name);
    const Bvh bvh(elementBoxes(m));
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> unit(0.02, 0.98);
    std::uniform_int_distribution<int> pick(0, static_cast<int>(m.elements.size()) - 1);
    int found = 0, exact = 0, withHint = 0;
    const int n = 400;
    for (int q = 0; q < n; ++q) {
      const int e = pick(rng);
      const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      const Eigen::Vector3d x = m.elements[e].worldFromXi(xi);
      const auto loc = locatePoint(m, bvh, x);
      if (!loc) continue;
      ++found;
      // Interior points (ξ ∈ [0.02, 0.98]³) belong to exactly one element.
      if (loc->element == e && (loc->xi - xi).cwiseAbs().maxCoeff() < 1e-9) ++exact;
      // A hint that is one step away gives the same answer.
      const PointLocation hint{e, (xi + Eigen::Vector3d::Constant(0.01)).cwiseMin(1.0)};
      const auto again = locatePoint(m, bvh, x, &hint);
      if (again && again->element == e && (again->xi - xi).cwiseAbs().maxCoeff() < 1e-9)
        ++withHint;
    }
    CAPTURE(name, found, exact, withHint);
    CHECK(found == n);
    CHECK(exact == n);
    CHECK(withHint == n);
    // A point outside the model's box, and the heart's cavity centre, are in no element.
    const Box3 all = m.bounds();
    CHECK_FALSE(locatePoint(m, bvh, all.hi + Eigen::Vector3d::Constant(1.0)));
  }
  const Model heart = builtin("heart");
  const Bvh bvh(elementBoxes(heart));
  // On the long axis (y = z = 0) between the foci: inside the cavity.
  const double focus = heart.elements[0].coordinates().focus;
  CHECK_FALSE(locatePoint(heart, bvh, {0.0, 0.0, 0.0}));
  CHECK_FALSE(locatePoint(heart, bvh, {focus * 0.5, 0.0, 0.0}));
}

TEST_CASE("Face areas and degenerate faces", "[core]") {
  SECTION("unit cube: six faces of area 1, none degenerate") {
    const Model cube = test::cubeBlock(1, 1, 1);
    for (int f = 0; f < 6; ++f) {
      CAPTURE(f);
      CHECK(faceArea(cube.elements[0], f) == Approx(1.0).epsilon(1e-13));
    }
    CHECK(degenerateFaceMask(cube.elements[0]) == 0);
  }
  SECTION("cylindrical shell: inner and outer faces have area 2π r h / around") {
    const Model shell = test::cylindricalShell(4, 1, 2.0);
    // ξ1 = r: face 0 is r = 1, face 1 is r = 2; quadrature of the arc is exact to ~1e-12.
    CHECK(faceArea(shell.elements[0], 0) == Approx(2.0 * std::numbers::pi * 1.0 * 2.0 / 4).epsilon(1e-10));
    CHECK(faceArea(shell.elements[0], 1) == Approx(2.0 * std::numbers::pi * 2.0 * 2.0 / 4).epsilon(1e-10));
    // z faces: quarter annulus π(4 − 1)/4.
    CHECK(faceArea(shell.elements[0], 4) == Approx(std::numbers::pi * 3.0 / 4).epsilon(1e-10));
  }
  SECTION("heart: face 2 (ξ2 = 0) of the 4 apex elements, and nothing else") {
    const Model heart = builtin("heart");
    REQUIRE(heart.elements.size() == 16);
    const std::vector<uint8_t> masks = degenerateFaceMasks(heart);
    std::vector<std::pair<int, int>> degenerate;
    for (int e = 0; e < 16; ++e)
      for (int f = 0; f < 6; ++f)
        if (masks[e] & (1u << f)) degenerate.push_back({e, f});
    // The apex row: elements whose ξ2 = 0 face lies at μ = 0 (x on the long axis).
    std::vector<std::pair<int, int>> expected;
    for (int e = 0; e < 16; ++e) {
      const Eigen::Vector3d a = heart.elements[e].worldFromXi({0.3, 0.0, 0.2});
      const Eigen::Vector3d b = heart.elements[e].worldFromXi({0.8, 0.0, 0.7});
      if (std::hypot(a[1], a[2]) < 1e-9 && std::hypot(b[1], b[2]) < 1e-9) expected.push_back({e, 2});
    }
    CAPTURE(degenerate, expected);
    CHECK(expected.size() == 4);
    CHECK(degenerate == expected);
    // The other faces are far from the threshold.
    for (int e = 0; e < 16; ++e)
      for (int f = 0; f < 6; ++f) {
        if (masks[e] & (1u << f)) continue;
        const double d = heart.elements[e].diameter();
        CAPTURE(e, f);
        CHECK(faceArea(heart.elements[e], f) > 1e-3 * d * d);
      }
  }
  SECTION("tongue: none") {
    const Model tongue = builtin("tongue");
    for (uint8_t m : degenerateFaceMasks(tongue)) CHECK(m == 0);
  }
}

TEST_CASE("Face bounds contain the face", "[core]") {
  const Model heart = builtin("heart");
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const Element& e : heart.elements)
    for (int f = 0; f < 6; ++f) {
      const Box3 b = faceBounds(e, f);
      for (int q = 0; q < 50; ++q) {
        const Eigen::Vector3d x = e.worldFromXi(faceXi(f, unit(rng), unit(rng)));
        CAPTURE(f, x.transpose());
        REQUIRE(b.contains(x, 1e-12 * e.diameter()));
      }
      // and is no larger than the element box (a subset of its control points)
      CHECK(b.diagonal() <= e.bounds().diagonal() * (1.0 + 1e-12));
    }
}

TEST_CASE("Face tessellation: vertices on the faces, triangles wound outward", "[core]") {
  for (const char* name : {"heart", "tongue"}) {
    const Model m = builtin(name);
    const int n = 5;
    const FaceMesh mesh = tessellateFaces(m, n);
    const std::vector<uint8_t> masks = degenerateFaceMasks(m);
    int faces = 0;
    for (uint8_t mask : masks) faces += 6 - __builtin_popcount(mask);
    CAPTURE(name);
    REQUIRE(mesh.vertices.size() == size_t(faces) * n * n);
    REQUIRE(mesh.indices.size() == size_t(faces) * 2 * (n - 1) * (n - 1) * 3);
    for (const FaceVertex& v : mesh.vertices) {
      REQUIRE(v.xi[faceAxis(v.face)] == double(faceSide(v.face)));
      REQUIRE((m.elements[v.element].worldFromXi(v.xi) - v.xWorld).norm() < 1e-12);
    }
    // Outward: the triangle normal agrees with the direction from the element's ξ-centre
    // image towards the triangle (for these mildly curved elements, at the triangles away
    // from the collapsed apex).
    int checked = 0, outward = 0;
    for (size_t t = 0; t < mesh.indices.size(); t += 3) {
      const FaceVertex& a = mesh.vertices[mesh.indices[t]];
      const FaceVertex& b = mesh.vertices[mesh.indices[t + 1]];
      const FaceVertex& c = mesh.vertices[mesh.indices[t + 2]];
      const Eigen::Vector3d normal = (b.xWorld - a.xWorld).cross(c.xWorld - a.xWorld);
      if (normal.norm() < 1e-6) continue;
      const Element& el = m.elements[a.element];
      // Step inward along ξ of the face axis: the inner point must lie behind the triangle.
      Eigen::Vector3d xiIn = (a.xi + b.xi + c.xi) / 3.0;
      const int axis = faceAxis(a.face);
      xiIn[axis] = faceSide(a.face) ? 0.9 : 0.1;
      const Eigen::Vector3d centre = (a.xWorld + b.xWorld + c.xWorld) / 3.0;
      ++checked;
      if (normal.dot(centre - el.worldFromXi(xiIn)) > 0.0) ++outward;
    }
    CAPTURE(checked, outward);
    CHECK(checked > 1000);
    CHECK(outward == checked);
  }
}

TEST_CASE("Face parameter maps compose with their inverse to the identity", "[core]") {
  for (int code = 0; code < 8; ++code) {
    const FaceParameterMap m{(code & 4) != 0, (code & 1) != 0, (code & 2) != 0};
    const Eigen::Vector2d uv{0.2, 0.7};
    CAPTURE(code);
    CHECK((m.inverse().apply(m.apply(uv)) - uv).norm() < 1e-15);
  }
}

namespace {

void checkAdjacencyConsistent(const Model& m, const FaceAdjacency& adj) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const FacePair& p : adj.interiorPairs) {
    REQUIRE(adj.neighbour[p.a.element][p.a.face] == p.b);
    REQUIRE(adj.neighbour[p.b.element][p.b.face] == p.a);
    // The parameter map sends a point of face a to the same world point on face b.
    for (int q = 0; q < 5; ++q) {
      const Eigen::Vector2d uv{unit(rng), unit(rng)};
      const Eigen::Vector2d uvB = p.aToB.apply(uv);
      const Eigen::Vector3d xa = m.elements[p.a.element].worldFromXi(faceXi(p.a.face, uv[0], uv[1]));
      const Eigen::Vector3d xb = m.elements[p.b.element].worldFromXi(faceXi(p.b.face, uvB[0], uvB[1]));
      CAPTURE(p.a.element, p.a.face, p.b.element, p.b.face);
      REQUIRE((xa - xb).norm() < 1e-9 * m.elements[p.a.element].diameter());
    }
  }
  REQUIRE(2 * adj.interiorPairs.size() + adj.boundaryFaces.size() + adj.degenerateFaces.size() ==
          6 * m.elements.size());
}

}  // namespace

TEST_CASE("Face adjacency", "[core]") {
  SECTION("2×2×2 cubes: 12 interior pairs, 24 exterior faces") {
    const Model m = test::cubeBlock(2, 2, 2);
    const FaceAdjacency adj = computeFaceAdjacency(m);
    CHECK(adj.interiorPairs.size() == 12);
    CHECK(adj.boundaryFaces.size() == 24);
    CHECK(adj.degenerateFaces.empty());
    checkAdjacencyConsistent(m, adj);
    // Element 0 = (0,0,0): its +x face (1) touches element 1's −x face (0), identity map.
    CHECK(adj.neighbour[0][1] == FaceRef{1, 0});
    CHECK(adj.neighbour[0][3] == FaceRef{2, 2});
    CHECK(adj.neighbour[0][5] == FaceRef{4, 4});
    CHECK_FALSE(adj.neighbour[0][0].valid());
    const FaceParameterMap id = adj.uvToNeighbour[0][1];
    CHECK((!id.swap && !id.flipU && !id.flipV));
  }
  SECTION("a flipped and swapped neighbour is matched with the right parameter map") {
    // Element 1 is the unit cube [1,2]×[0,1]² with ξ axes permuted and reversed: ξ1 → −x.
    Model m = test::cubeBlock(1, 1, 1);
    const Model other = test::latticeModel(1, 1, 1, [](double a, double b, double c) {
      return Eigen::Vector3d(2.0 - c, 1.0 - b, a);  // ξ3 = 2 − x, ξ2 = 1 − y, ξ1 = z
    });
    m.elements.push_back(other.elements[0]);
    const FaceAdjacency adj = computeFaceAdjacency(m);
    REQUIRE(adj.interiorPairs.size() == 1);
    // Face ξ3 = 1 of element 1 is x = 1, parametrised (u, v) = (z, 1 − y).
    CHECK(adj.neighbour[0][1] == FaceRef{1, 5});
    const FaceParameterMap m01 = adj.uvToNeighbour[0][1];
    CHECK((m01.swap && !m01.flipU && m01.flipV));
    checkAdjacencyConsistent(m, adj);
  }
  SECTION("cylindrical shell: the θ seam closes") {
    const Model m = test::cylindricalShell(4, 2);
    const FaceAdjacency adj = computeFaceAdjacency(m);
    // 4 around × 2 along: 8 θ interfaces, 4 z interfaces.
    CHECK(adj.interiorPairs.size() == 12);
    checkAdjacencyConsistent(m, adj);
  }
  SECTION("heart: 4×4 circumferential + 3×4 longitudinal pairs, apex faces have none") {
    const Model m = builtin("heart");
    const FaceAdjacency adj = computeFaceAdjacency(m);
    CHECK(adj.interiorPairs.size() == 16 + 12);
    CHECK(adj.degenerateFaces.size() == 4);
    // Boundary: 16 endocardial + 16 epicardial + 4 base faces.
    CHECK(adj.boundaryFaces.size() == 36);
    for (const FaceRef& f : adj.degenerateFaces) CHECK_FALSE(adj.neighbour[f.element][f.face].valid());
    checkAdjacencyConsistent(m, adj);
  }
  SECTION("tongue 4×4×4: 144 interior pairs, 96 exterior faces") {
    const Model m = builtin("tongue");
    const FaceAdjacency adj = computeFaceAdjacency(m);
    CHECK(adj.interiorPairs.size() == 144);
    CHECK(adj.boundaryFaces.size() == 96);
    checkAdjacencyConsistent(m, adj);
  }
  SECTION("tongue:10 (1,000 elements): 3·10·10·9 pairs, 600 exterior faces") {
    const Model m = builtin("tongue:10");
    const FaceAdjacency adj = computeFaceAdjacency(m);
    CHECK(adj.interiorPairs.size() == 2700);
    CHECK(adj.boundaryFaces.size() == 600);
  }
}
