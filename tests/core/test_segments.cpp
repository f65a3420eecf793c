// Exact ray → ordered element segments (docs/design.md §5) against brute-force marching.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <ctime>
#include <cstdio>
#include <mutex>
#include <random>

#include <Eigen/Geometry>

#include "core/builtin.h"
#include "core/camera.h"
#include "core/locate.h"
#include "core/parallel.h"
#include "core/segments.h"
#include "tests/core/geometry_models.h"

using namespace xiray;

// Counts heap allocations, to check that warm queries allocate nothing.
namespace {
std::atomic<long> gAllocations{0};
}
void* operator new(size_t size) {
  ++gAllocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }

namespace {

Model builtin(const std::string& name) {
  Result<Model> m = makeBuiltinModel(name);
  REQUIRE(m.ok());
  return std::move(m).value();
}

/// A piece of a ray in one element (from either method).
struct Piece {
  int element;
  double sIn, sOut;
};

/// Brute-force marching: point location every h along the ray inside the model's box; runs of
/// equal element give pieces whose ends are the first and last sample (±h of the truth).
std::vector<Piece> march(const Model& m, const Bvh& bvh, const Eigen::Vector3d& o,
                         const Eigen::Vector3d& d, double h) {
  std::vector<Piece> pieces;
  double s0, s1;
  if (!rayBoxInterval(m.bounds(), o, d, 0.0, 1e300, s0, s1)) return pieces;
  std::optional<PointLocation> prev;
  // No ξ slack, so that a point within the default slack of a shared face belongs to one
  // element only (as in the segment query's point tests).
  NewtonOptions strict;
  strict.xiSlack = 1e-12;
  for (double s = s0 + 0.5 * h; s < s1; s += h) {
    const auto loc = locatePoint(m, bvh, o + s * d, prev ? &*prev : nullptr, strict);
    if (loc) {
      if (!pieces.empty() && pieces.back().element == loc->element &&
          pieces.back().sOut >= s - 1.5 * h)
        pieces.back().sOut = s;
      else
        pieces.push_back({loc->element, s, s});
    }
    prev = loc;
  }
  return pieces;
}

/// Drops pieces shorter than minLength and merges what then touches (same element, gap below
/// maxGap).
std::vector<Piece> simplify(std::vector<Piece> p, double minLength, double maxGap) {
  std::vector<Piece> out;
  for (const Piece& q : p) {
    if (q.sOut - q.sIn < minLength) continue;
    if (!out.empty() && out.back().element == q.element && q.sIn - out.back().sOut <= maxGap)
      out.back().sOut = q.sOut;
    else
      out.push_back(q);
  }
  return out;
}

struct Comparison {
  int rays = 0, raysHittingModel = 0, segments = 0, mismatchedRays = 0;
  double maxEndError = 0.0;  // over matched pieces, in units of h
};

/// Every long piece of one list has a partner in the other: same element, ends within 2h.
/// The partners are then in the same order (pieces of a ray do not overlap).
bool matchLong(const std::vector<Piece>& a, const std::vector<Piece>& b, double h, double longLen,
               double& maxError) {
  size_t j = 0;
  for (const Piece& p : a) {
    if (p.sOut - p.sIn < longLen) continue;
    bool found = false;
    for (; j < b.size(); ++j) {
      const Piece& q = b[j];
      if (q.element == p.element && std::abs(q.sIn - p.sIn) <= 2 * h &&
          std::abs(q.sOut - p.sOut) <= 2 * h) {
        maxError = std::max({maxError, std::abs(q.sIn - p.sIn) / h, std::abs(q.sOut - p.sOut) / h});
        found = true;
        ++j;
        break;
      }
    }
    if (!found) return false;
  }
  return true;
}

/// Exact segments: ordered, non-overlapping, ends consistent with their ξ and faces.
void checkSegmentInvariants(const Model& m, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                            const std::vector<RaySegment>& segs) {
  for (size_t k = 0; k < segs.size(); ++k) {
    const RaySegment& s = segs[k];
    const Element& el = m.elements[s.element];
    const double tol = 1e-9 * el.diameter();
    CAPTURE(k, s.element, s.sIn, s.sOut, s.faceIn, s.faceOut);
    REQUIRE(s.sOut > s.sIn);
    if (k > 0) REQUIRE(s.sIn >= segs[k - 1].sOut - tol);
    REQUIRE((el.worldFromXi(s.xiIn) - (o + s.sIn * d)).norm() <= tol);
    REQUIRE((el.worldFromXi(s.xiOut) - (o + s.sOut * d)).norm() <= tol);
    if (s.faceIn >= 0) {
      REQUIRE(s.xiIn[faceAxis(s.faceIn)] == double(faceSide(s.faceIn)));
      REQUIRE((faceUv(s.faceIn, s.xiIn) - s.uvIn).norm() < 1e-12);
    }
    if (s.faceOut >= 0) {
      REQUIRE(s.xiOut[faceAxis(s.faceOut)] == double(faceSide(s.faceOut)));
      REQUIRE((faceUv(s.faceOut, s.xiOut) - s.uvOut).norm() < 1e-12);
    }
  }
}

/// Random rays from a sphere around the model towards random points of its box; compares the
/// exact segments with marching at h = 1e-4 × the box diagonal.
Comparison compareWithMarching(const Model& m, int rays, unsigned seed) {
  const RaySegmenter tracer(m);
  const Box3 box = m.bounds();
  const double diag = box.diagonal();
  const double h = 1e-4 * diag;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rayList;
  for (int r = 0; r < rays; ++r) {
    Eigen::Vector3d dir{g(rng), g(rng), g(rng)};
    const Eigen::Vector3d o = box.centre() + diag * dir.normalized();
    const Eigen::Vector3d target =
        box.lo + (box.hi - box.lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    rayList.push_back({o, (target - o).normalized()});
  }
  Comparison c;
  c.rays = rays;
  std::mutex mutex;
  parallelFor(rays, 0, [&](size_t r) {
    const auto& [o, d] = rayList[r];
    SegmentWorkspace ws;
    std::vector<RaySegment> segs;
    tracer.trace(o, d, ws, segs);
    std::vector<Piece> exact;
    for (const RaySegment& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
    const std::vector<Piece> marched = march(m, tracer.bvh(), o, d, h);
    // Short pieces (a few h) are below the marching resolution on one side or the other.
    const std::vector<Piece> a = simplify(exact, 2 * h, 2.5 * h);
    const std::vector<Piece> b = simplify(marched, 1.5 * h, 2.5 * h);
    double err = 0.0;
    const bool ok = matchLong(a, b, h, 6 * h, err) && matchLong(b, a, h, 6 * h, err);
    std::lock_guard lock(mutex);
    if (!segs.empty()) ++c.raysHittingModel;
    c.segments += static_cast<int>(segs.size());
    c.maxEndError = std::max(c.maxEndError, err);
    if (!ok) {
      ++c.mismatchedRays;
      if (c.mismatchedRays <= 3) {
        std::printf("mismatch ray %zu o=(%.9g %.9g %.9g) d=(%.17g %.17g %.17g)\n", r, o[0], o[1],
                    o[2], d[0], d[1], d[2]);
        for (const Piece& p : a) std::printf("  exact   e=%d [%.6f %.6f]\n", p.element, p.sIn, p.sOut);
        for (const Piece& p : b) std::printf("  marched e=%d [%.6f %.6f]\n", p.element, p.sIn, p.sOut);
      }
    }
  });
  return c;
}

std::vector<RaySegment> traceOnce(const RaySegmenter& t, const Eigen::Vector3d& o,
                                  const Eigen::Vector3d& d, double sMin = 0.0,
                                  double sMax = 1e300) {
  SegmentWorkspace ws;
  std::vector<RaySegment> segs;
  t.trace(o, d.normalized(), ws, segs, sMin, sMax);
  checkSegmentInvariants(t.model(), o, d.normalized(), segs);
  return segs;
}

}  // namespace

TEST_CASE("Segments through a 2×2×2 block of cubes: faces, vertices and edges", "[core]") {
  const Model m = test::cubeBlock(2, 2, 2);
  const RaySegmenter t(m);
  SECTION("axis-parallel ray through face interiors") {
    const auto segs = traceOnce(t, {-1.0, 0.25, 0.75}, {1, 0, 0});
    REQUIRE(segs.size() == 2);
    CHECK(segs[0].element == 0);
    CHECK(segs[0].sIn == Approx(1.0).margin(1e-12));
    CHECK(segs[0].sOut == Approx(2.0).margin(1e-12));
    CHECK(segs[0].faceIn == 0);
    CHECK(segs[0].faceOut == 1);
    CHECK((segs[0].uvIn - Eigen::Vector2d(0.25, 0.75)).norm() < 1e-12);
    CHECK(segs[1].element == 1);
    CHECK(segs[1].faceIn == 0);
    CHECK(segs[1].faceOut == 1);
    CHECK(segs[1].sOut == Approx(3.0).margin(1e-12));
  }
  SECTION("diagonal ray through the shared centre vertex (8 elements meet)") {
    const double r3 = std::sqrt(3.0);
    const auto segs = traceOnce(t, {-0.5, -0.5, -0.5}, {1, 1, 1});
    CAPTURE(segs.size());
    REQUIRE(segs.size() == 2);
    CHECK(segs[0].element == 0);
    CHECK(segs[1].element == 7);
    CHECK(segs[0].sIn == Approx(0.5 * r3).margin(1e-12));
    CHECK(segs[0].sOut == Approx(1.5 * r3).margin(1e-12));
    CHECK(segs[1].sIn == Approx(1.5 * r3).margin(1e-12));
    CHECK(segs[1].sOut == Approx(2.5 * r3).margin(1e-12));
    CHECK((segs[0].xiIn - Eigen::Vector3d::Zero()).norm() < 1e-12);
    CHECK((segs[0].xiOut - Eigen::Vector3d::Ones()).norm() < 1e-12);
    CHECK((segs[0].faceIn == 0 || segs[0].faceIn == 2 || segs[0].faceIn == 4));
    CHECK((segs[1].faceOut == 1 || segs[1].faceOut == 3 || segs[1].faceOut == 5));
  }
  SECTION("rays through the central z edge (4 elements meet)") {
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1, 0.5, 0.2),
                                     Eigen::Vector3d(0.3, 1, -0.1)}) {
      const Eigen::Vector3d p{1.0, 1.0, 0.5};
      const Eigen::Vector3d dn = d.normalized();
      const auto segs = traceOnce(t, p - 3.0 * dn, dn);
      CAPTURE(d.transpose(), segs.size());
      REQUIRE(segs.size() == 2);
      // Before the edge x, y < 1 (element 0, or 4 when z crosses 1 — not here), after x, y > 1.
      CHECK(segs[0].element == 0);
      CHECK(segs[1].element == 3);
      CHECK(segs[0].sOut == Approx(3.0).margin(1e-12));
      CHECK(segs[1].sIn == Approx(3.0).margin(1e-12));
    }
  }
  SECTION("rays that only touch the block at an outer edge or vertex give nothing") {
    // Touches the outer edge x = z = 0 at (0, 0.5, 0), outside before and after.
    CHECK(traceOnce(t, {-1.0, 0.5, 1.0}, {1, 0, -1}).empty());
    // Touches the vertex (1, 0, 0) shared by elements 0 and 1: y < 0 before, z < 0 after.
    CHECK(traceOnce(t, {0.7, -1.0, 1.0}, {0.3, 1, -1}).empty());
  }
  SECTION("ray starting inside an element, clipped at sMax inside another") {
    const auto segs = traceOnce(t, {0.5, 0.5, 0.5}, {1, 0, 0}, 0.0, 1.0);
    REQUIRE(segs.size() == 2);
    CHECK(segs[0].element == 0);
    CHECK(segs[0].faceIn == -1);
    CHECK(segs[0].sIn == 0.0);
    CHECK((segs[0].xiIn - Eigen::Vector3d(0.5, 0.5, 0.5)).norm() < 1e-10);
    CHECK(segs[1].element == 1);
    CHECK(segs[1].faceOut == -1);
    CHECK(segs[1].sOut == 1.0);
  }
}

TEST_CASE("Segments in a non-convex element: two segments through one shell sector", "[core]") {
  const Model m = test::cylindricalShell(4, 1);
  const RaySegmenter t(m);
  const double a1 = 10.0 * std::numbers::pi / 180, a2 = 80.0 * std::numbers::pi / 180;
  const Eigen::Vector3d p1{1.1 * std::cos(a1), 1.1 * std::sin(a1), 1.0};
  const Eigen::Vector3d p2{1.1 * std::cos(a2), 1.1 * std::sin(a2), 1.0};
  const Eigen::Vector3d d = (p2 - p1).normalized();
  const auto segs = traceOnce(t, p1 - 3.0 * d, d);
  // Element 0 spans θ ∈ [0, 90°]; the chord dips inside r = 1 between p1 and p2.
  int inZero = 0;
  for (const auto& s : segs) inZero += s.element == 0;
  CAPTURE(segs.size());
  CHECK(inZero == 2);
  for (const auto& s : segs)
    if (s.element == 0) {
      // one of the two ends of each piece is on the inner wall (face 0, r = 1)
      CHECK((s.faceIn == 0 || s.faceOut == 0));
    }
  const Comparison c = compareWithMarching(m, 100, 77);
  CAPTURE(c.raysHittingModel, c.segments, c.mismatchedRays, c.maxEndError);
  CHECK(c.mismatchedRays == 0);
  CHECK(c.raysHittingModel > 50);
}

TEST_CASE("Segments through the heart's apex: collapsed faces skipped, apex line crossed",
          "[core]") {
  const Model m = builtin("heart");
  const RaySegmenter t(m);
  // A point on the apex line (μ = 0, mid-wall) and rays through it that cross the line.
  const Eigen::Vector3d apex = m.elements[0].worldFromXi({0.5, 0.0, 0.5});
  REQUIRE(std::hypot(apex[1], apex[2]) < 1e-9);
  const double h = 1e-4 * m.bounds().diagonal();
  // (No direction in a θ = kπ/2 plane: such a ray would lie in a face.)
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(0, 1, 0.3), Eigen::Vector3d(0, 1, 1),
                                     Eigen::Vector3d(0.2, -1, 0.3), Eigen::Vector3d(-0.1, 0.3, -1)}) {
    const Eigen::Vector3d d = dir.normalized();
    const Eigen::Vector3d o = apex - 50.0 * d;
    const auto segs = traceOnce(t, o, d);
    CAPTURE(dir.transpose(), segs.size());
    REQUIRE(segs.size() >= 2);
    // Contiguous through the apex: the ray stays in the wall (exit of one = entry of the next).
    bool crossed = false;
    for (size_t k = 0; k + 1 < segs.size(); ++k)
      if (std::abs(segs[k].sOut - 50.0) < 1e-6 && std::abs(segs[k + 1].sIn - 50.0) < 1e-6) crossed = true;
    CHECK(crossed);
    for (const auto& s : segs) CHECK((s.faceIn != 2 || s.element >= 4));  // never the apex face
    std::vector<Piece> exact;
    for (const auto& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
    double err = 0.0;
    const auto a = simplify(exact, 2 * h, 2.5 * h);
    const auto b = simplify(march(m, t.bvh(), o, d, h), 1.5 * h, 2.5 * h);
    CHECK(matchLong(a, b, h, 6 * h, err));
    CHECK(matchLong(b, a, h, 6 * h, err));
  }
}

TEST_CASE("Segments through a node edge of the heart where 4 elements meet", "[core]") {
  const Model m = builtin("heart");
  const RaySegmenter t(m);
  const double h = 1e-4 * m.bounds().diagonal();
  // Element 9 = row 2, around 1; its corner edge ξ1 = ξ2 = 0 (through the wall) is shared with
  // elements 8, 4 and 5. Rays from inside element 4 (row 1, around 0) through the edge.
  const Eigen::Vector3d p = m.elements[9].worldFromXi({0.0, 0.0, 0.5});
  for (const Eigen::Vector3d& qXi : {Eigen::Vector3d(0.9, 0.9, 0.5), Eigen::Vector3d(0.7, 0.95, 0.45)}) {
    const Eigen::Vector3d q = m.elements[4].worldFromXi(qXi);
    const Eigen::Vector3d d = (p - q).normalized();
    const auto segs = traceOnce(t, q, d);
    CAPTURE(qXi.transpose(), segs.size());
    REQUIRE(segs.size() >= 2);
    CHECK(segs[0].element == 4);
    CHECK(segs[0].faceIn == -1);
    const double sEdge = (p - q).norm();
    CHECK(segs[0].sOut == Approx(sEdge).margin(1e-9));
    CHECK(segs[1].element == 9);
    CHECK(segs[1].sIn == Approx(sEdge).margin(1e-9));
    std::vector<Piece> exact;
    for (const auto& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
    double err = 0.0;
    const auto a = simplify(exact, 2 * h, 2.5 * h);
    const auto b = simplify(march(m, t.bvh(), q, d, h), 1.5 * h, 2.5 * h);
    CHECK(matchLong(a, b, h, 6 * h, err));
    CHECK(matchLong(b, a, h, 6 * h, err));
  }
}

TEST_CASE("Segments agree with marching for rays that leave through the heart's base near its rim",
          "[core]") {
  // Pixel rays of the orbit camera 30,20 at 512² (the camera of docs/benchmarks.md) that enter
  // the wall through the endocardium (ξ3 = 0) just below the base and leave through the flat
  // base face (ξ2 = 1) next to its ring edge. The base face bends only within its plane: its
  // seed triangles cut the ring's arcs as chords, and the exit lies outside them by more than a
  // barycentric margin of the thin (transmural) triangles. Seeds missed it and the segment
  // (0.3–7 mm) was lost.
  const Model m = builtin("heart");
  const RaySegmenter t(m);
  const double h = 1e-4 * m.bounds().diagonal();
  OrbitParameters orbit;
  orbit.azimuthDegrees = 30.0;
  orbit.elevationDegrees = 20.0;
  const Camera camera = orbitCamera(m.bounds(), orbit);
  const int pixels[][2] = {{250, 124}, {394, 167}, {410, 205}, {412, 221}, {412, 222},
                           {412, 223}, {412, 224}, {411, 239}, {410, 244}};
  int segments = 0;
  for (const auto& [px, py] : pixels) {
    const Ray ray = camera.ray(px, py, 512, 512);
    const auto segs = traceOnce(t, ray.origin, ray.direction);
    segments += int(segs.size());
    std::vector<Piece> exact;
    for (const auto& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
    double err = 0.0;
    const auto a = simplify(exact, 2 * h, 2.5 * h);
    const auto b = simplify(march(m, t.bvh(), ray.origin, ray.direction, h), 1.5 * h, 2.5 * h);
    CAPTURE(px, py, segs.size(), b.size());
    CHECK(!b.empty());
    CHECK(matchLong(a, b, h, 6 * h, err));
    CHECK(matchLong(b, a, h, 6 * h, err));
  }
  CHECK(segments >= 9);
}

namespace {

/// Rays that pass exactly (to rounding) through a corner or an edge point of an element, where
/// 2 to 8 elements meet, in random directions, against marching.
void cornerAndEdgeRays(int rays, unsigned seed) {
  for (const char* name : {"heart", "tongue"}) {
    const Model m = builtin(name);
    const RaySegmenter t(m);
    const double h = 1e-4 * m.bounds().diagonal();
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    std::uniform_int_distribution<int> pick(0, static_cast<int>(m.elements.size()) - 1), bit(0, 1);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int mismatched = 0, contiguous = 0;
    for (int r = 0; r < rays; ++r) {
      Eigen::Vector3d xi{double(bit(rng)), double(bit(rng)), double(bit(rng))};
      if (r % 2) xi[r % 3] = unit(rng);  // an edge point instead of a corner
      const Eigen::Vector3d p = m.elements[pick(rng)].worldFromXi(xi);
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const Eigen::Vector3d o = p - m.bounds().diagonal() * d;
      const auto segs = traceOnce(t, o, d);
      std::vector<Piece> exact;
      for (const auto& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
      double err = 0.0;
      const auto a = simplify(exact, 2 * h, 2.5 * h);
      const auto b = simplify(march(m, t.bvh(), o, d, h), 1.5 * h, 2.5 * h);
      if (!(matchLong(a, b, h, 6 * h, err) && matchLong(b, a, h, 6 * h, err))) {
        ++mismatched;
        CAPTURE(r, xi.transpose(), o.transpose(), d.transpose());
        for (const Piece& q : a) UNSCOPED_INFO("exact " << q.element << " " << q.sIn << " " << q.sOut);
        for (const Piece& q : b) UNSCOPED_INFO("march " << q.element << " " << q.sIn << " " << q.sOut);
        CHECK(false);
      }
      // Where the ray passes the special point inside the mesh, the segments meet there.
      for (size_t k = 0; k + 1 < segs.size(); ++k)
        if (std::abs(segs[k].sOut - m.bounds().diagonal()) < 1e-9 &&
            std::abs(segs[k + 1].sIn - segs[k].sOut) < 1e-9)
          ++contiguous;
    }
    CAPTURE(name, mismatched, contiguous);
    std::printf("[segments] %s: %d rays through corners and edges, %d mismatched\n", name, rays,
                mismatched);
    CHECK(mismatched == 0);
    CHECK(contiguous > 0);
  }
}

/// Rays tangent to a boundary face (epi-/endocardium of the heart, the tongue's surface), moved
/// off it by δ ∈ [1e-3, 1] mm to one side or the other: on the convex side the ray dips through
/// the surface for a length of about 2·sqrt(2Rδ) (≥ 0.4 mm here, ≫ the marching step).
void grazingRays(int rays, unsigned seed) {
  for (const char* name : {"heart", "tongue"}) {
    const Model m = builtin(name);
    const RaySegmenter t(m);
    const FaceAdjacency& adj = t.adjacency();
    const double h = 1e-4 * m.bounds().diagonal();
    std::mt19937 rng(seed);
    std::normal_distribution<double> g;
    std::uniform_int_distribution<int> pick(0, static_cast<int>(adj.boundaryFaces.size()) - 1);
    std::uniform_real_distribution<double> unit(0.05, 0.95), logDelta(-3.0, 0.0);
    int mismatched = 0, segments = 0;
    for (int r = 0; r < rays; ++r) {
      const FaceRef f = adj.boundaryFaces[pick(rng)];
      const Element& el = m.elements[f.element];
      Eigen::Vector3d x, du, dv;
      faceTangents(el, f.face, unit(rng), unit(rng), x, du, dv);
      const Eigen::Vector3d n = du.cross(dv).normalized();
      Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng));
      d = (d - d.dot(n) * n).normalized();
      const double delta = std::pow(10.0, logDelta(rng)) * (r % 2 ? 1.0 : -1.0);
      const Eigen::Vector3d o = x + delta * n - m.bounds().diagonal() * d;
      const auto segs = traceOnce(t, o, d);
      segments += static_cast<int>(segs.size());
      std::vector<Piece> exact;
      for (const auto& s : segs) exact.push_back({s.element, s.sIn, s.sOut});
      double err = 0.0;
      const auto a = simplify(exact, 2 * h, 2.5 * h);
      const auto b = simplify(march(m, t.bvh(), o, d, h), 1.5 * h, 2.5 * h);
      if (!(matchLong(a, b, h, 6 * h, err) && matchLong(b, a, h, 6 * h, err))) {
        ++mismatched;
        CAPTURE(r, f.element, f.face, delta, o.transpose(), d.transpose());
        for (const Piece& q : a) UNSCOPED_INFO("exact " << q.element << " " << q.sIn << " " << q.sOut);
        for (const Piece& q : b) UNSCOPED_INFO("march " << q.element << " " << q.sIn << " " << q.sOut);
        CHECK(false);
      }
    }
    CAPTURE(name, mismatched, segments);
    std::printf("[segments] %s: %d grazing rays, %d segments, %d mismatched\n", name, rays,
                segments, mismatched);
    CHECK(mismatched == 0);
    CHECK(segments > rays / 2);
  }
}

}  // namespace

TEST_CASE("Segments agree with marching for rays through element corners and edges",
          "[core]") {
  cornerAndEdgeRays(40, 21);
}

TEST_CASE("Segments agree with marching for rays that graze boundary faces", "[core]") {
  grazingRays(60, 31);
}

TEST_CASE("Segments agree with marching: 500 corner or edge rays and 1000 grazing rays",
          "[core][slow]") {
  cornerAndEdgeRays(500, 22);
  grazingRays(1000, 32);
}

// The foundation issue's acceptance test; about 40 s on 2 cores, so it stays in the default run.
TEST_CASE("Segments agree with brute-force marching: 1000 random rays, heart and tongue",
          "[core]") {
  for (const char* name : {"heart", "tongue"}) {
    const Comparison c = compareWithMarching(builtin(name), 1000, 99);
    CAPTURE(name, c.raysHittingModel, c.segments, c.mismatchedRays, c.maxEndError);
    std::printf("[segments] %s: 1000 rays, %d hit the model, %d segments, %d mismatched, max end "
                "error %.2f h\n",
                name, c.raysHittingModel, c.segments, c.mismatchedRays, c.maxEndError);
    CHECK(c.mismatchedRays == 0);
    CHECK(c.raysHittingModel > 400);
  }
}

// A measurement, not a check of speed (speed is for benchmarks on a quiet machine): [slow].
TEST_CASE("Segment query speed on the heart (single thread)", "[core][slow]") {
  const Model m = builtin("heart");
  const RaySegmenter t(m);
  const Box3 box = m.bounds();
  const double diag = box.diagonal();
  std::mt19937 rng(4);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SegmentWorkspace ws;
  std::vector<RaySegment> segs;
  const int rays = 20000;
  long segments = 0;
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpuStart = std::clock();
  for (int r = 0; r < rays; ++r) {
    Eigen::Vector3d dir{g(rng), g(rng), g(rng)};
    const Eigen::Vector3d o = box.centre() + diag * dir.normalized();
    const Eigen::Vector3d target =
        box.lo + (box.hi - box.lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    t.trace(o, (target - o).normalized(), ws, segs);
    segments += static_cast<long>(segs.size());
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // CPU time as well: on a shared machine the wall clock also counts other processes.
  const double cpuSeconds = double(std::clock() - cpuStart) / CLOCKS_PER_SEC;
  std::printf("[segments] heart: %d rays in %.3f s wall = %.0f rays/s, %.3f s CPU = %.0f rays/s "
              "(1 thread), %.2f segments/ray, %.1f faces and %.1f Newton solves per ray, %.3f "
              "midpoint tests per ray\n",
              rays, seconds, rays / seconds, cpuSeconds, rays / cpuSeconds,
              double(segments) / rays,
              double(ws.facesTested) / rays, double(ws.newtonSolves) / rays,
              double(ws.midpointTests) / rays);
  CHECK(segments > rays);
}

TEST_CASE("Warm segment and point queries do not allocate", "[core]") {
  const Model m = builtin("heart");
  const RaySegmenter t(m);
  const Box3 box = m.bounds();
  std::mt19937 rng(8);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays;
  for (int r = 0; r < 400; ++r) {
    const Eigen::Vector3d o = box.centre() + box.diagonal() * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d target =
        box.lo + (box.hi - box.lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    rays.push_back({o, (target - o).normalized()});
  }
  SegmentWorkspace ws;
  std::vector<RaySegment> segs;
  ws.events.reserve(256);
  ws.candidates.reserve(64);
  segs.reserve(64);
  for (const auto& [o, d] : rays) t.trace(o, d, ws, segs);  // warm up
  const long before = gAllocations.load();
  long segments = 0, located = 0;
  for (const auto& [o, d] : rays) {
    t.trace(o, d, ws, segs);
    segments += static_cast<long>(segs.size());
    if (!segs.empty()) {
      const RaySegment& s = segs[0];
      const PointLocation hint{s.element, s.xiIn};
      if (locatePoint(m, t.bvh(), o + (0.5 * (s.sIn + s.sOut)) * d, &hint)) ++located;
    }
  }
  const long allocations = gAllocations.load() - before;
  CAPTURE(segments, located, allocations);
  CHECK(segments > 400);
  CHECK(located > 200);
  CHECK(allocations == 0);
}
