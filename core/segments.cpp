#include "core/segments.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "core/model.h"
#include "core/newton.h"
#include "core/parallel.h"

namespace xiray {

namespace {

constexpr int kEntry = 0, kExit = 1, kTouch = 2, kRayEnd = 3;
constexpr int kMaxHitsPerFace = 16;
/// |cos| between the ray and a face normal below which a hit counts as a touch.
constexpr double kTangential = 1e-5;

/// A seed triangle (p00, q1, q2): x − p00 = β e1 + γ e2 + h n̂ with the dual vectors g1, g2,
/// and its enlargement: β >= −mBeta, γ >= −mGamma, 1 − β − γ >= −mAlpha. Each margin is the
/// barycentric `margin` plus the prism half-thickness measured across that edge (thickness /
/// the triangle's height there), so the prism also covers the face where it bends *within*
/// the triangle's plane: a planar face with a curved edge (the heart's base ring) lies up to
/// the deviation outside its seed triangles' edges, which a purely barycentric margin misses
/// on thin triangles.
struct SeedTriangle {
  Eigen::Vector3d e1, e2, nHat, g1, g2;
  double mBeta = 0.0, mGamma = 0.0, mAlpha = 0.0;
  bool valid = false;
};

SeedTriangle seedTriangle(const Eigen::Vector3d& p00, const Eigen::Vector3d& q1,
                          const Eigen::Vector3d& q2, double margin, double thickness) {
  SeedTriangle t;
  t.e1 = q1 - p00;
  t.e2 = q2 - p00;
  const Eigen::Vector3d normal = t.e1.cross(t.e2);
  const double nn = normal.norm();
  if (!(nn > 0.0)) return t;
  t.nHat = normal / nn;
  t.g1 = t.e2.cross(t.nHat) / nn;
  t.g2 = t.nHat.cross(t.e1) / nn;
  // |g| = 1 / (the height of the triangle across the edge where that barycentric is 0).
  t.mBeta = margin + thickness * t.g1.norm();
  t.mGamma = margin + thickness * t.g2.norm();
  t.mAlpha = margin + thickness * (t.g1 + t.g2).norm();
  t.valid = true;
  return t;
}

}  // namespace

RaySegmenter::RaySegmenter(const Model& model, const SegmentOptions& options)
    : model_(model), options_(options) {
  XIRAY_CHECK(options_.seedCells >= 1);
  const std::vector<Box3> boxes = elementBoxes(model, 1e-9);
  bvh_ = Bvh(boxes);
  adjacency_ =
      computeFaceAdjacency(model, options_.adjacencyTolerance, options_.degenerateTolerance);
  const int elementCount = static_cast<int>(model.elements.size());
  degenerate_.assign(elementCount, 0);
  for (const FaceRef& f : adjacency_.degenerateFaces) degenerate_[f.element] |= uint8_t(1u << f.face);
  orientation_.resize(elementCount);
  for (int e = 0; e < elementCount; ++e) orientation_[e] = elementOrientation(model.elements[e]);

  // Canonical records: one per geometric face (the first side met), numbered sequentially.
  canonical_.assign(elementCount * kFaceCount, -1);
  for (int e = 0; e < elementCount; ++e)
    for (int f = 0; f < kFaceCount; ++f) {
      if (degenerate_[e] & (1u << f)) continue;
      const FaceRef nb = adjacency_.neighbour[e][f];
      if (nb.valid() && canonical_[nb.element * kFaceCount + nb.face] >= 0) {
        canonical_[e * kFaceCount + f] = canonical_[nb.element * kFaceCount + nb.face];
        continue;
      }
      canonical_[e * kFaceCount + f] = static_cast<int>(canonicalFace_.size());
      canonicalFace_.push_back({e, f});
    }
  // Seed data per record, independent: in parallel.
  const int n = options_.seedCells;
  const size_t records = canonicalFace_.size();
  canonicalBox_.resize(records);
  seedThickness_.resize(records);
  seedPoints_.resize(records * (n + 1) * (n + 1));
  cellSpheres_.resize(records * n * n);
  parallelFor(records, 0, [&](size_t c) {
    // Plain variables, not a structured binding: the lambdas below capture f, and clang
    // before 16 cannot capture structured bindings (the fuzz build uses clang).
    const int e = canonicalFace_[c].element, f = canonicalFace_[c].face;
    const Element& el = model.elements[e];
    Box3 box = faceBounds(el, f);
    const double pad = 1e-9 * el.diameter();
    box.lo.array() -= pad;
    box.hi.array() += pad;
    canonicalBox_[c] = box;
    Eigen::Vector3d* points = seedPoints_.data() + c * (n + 1) * (n + 1);
    for (int b = 0; b <= n; ++b)
      for (int a = 0; a <= n; ++a)
        points[b * (n + 1) + a] = el.worldFromXi(faceXi(f, double(a) / n, double(b) / n));
    // Deviation of the face from its seed triangles: at the cell centres (against the
    // diagonal's midpoint) and the edge midpoints; doubled for what lies between.
    auto grid = [&](int a, int b) { return points[b * (n + 1) + a]; };
    double deviation = 0.0;
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a) {
        auto at = [&](double da, double db) {
          return el.worldFromXi(faceXi(f, (a + da) / n, (b + db) / n));
        };
        deviation = std::max(
            {deviation, (at(0.5, 0.5) - 0.5 * (grid(a, b) + grid(a + 1, b + 1))).norm(),
             (at(0.5, 0.0) - 0.5 * (grid(a, b) + grid(a + 1, b))).norm(),
             (at(0.0, 0.5) - 0.5 * (grid(a, b) + grid(a, b + 1))).norm(),
             (at(0.5, 1.0) - 0.5 * (grid(a, b + 1) + grid(a + 1, b + 1))).norm(),
             (at(1.0, 0.5) - 0.5 * (grid(a + 1, b) + grid(a + 1, b + 1))).norm()});
      }
    const double thickness = 2.0 * deviation + 1e-9 * el.diameter();
    seedThickness_[c] = thickness;
    // Bounding sphere of each cell's two seed prisms: around the corners of the enlarged
    // triangles (seedTriangle), plus the half-thickness.
    for (int b = 0; b < n; ++b)
      for (int a = 0; a < n; ++a) {
        const Eigen::Vector3d centre =
            0.25 * (grid(a, b) + grid(a + 1, b) + grid(a, b + 1) + grid(a + 1, b + 1));
        double radius = 0.0;
        for (const Eigen::Vector3d& q :
             {grid(a, b), grid(a + 1, b), grid(a, b + 1), grid(a + 1, b + 1)})
          radius = std::max(radius, (q - centre).norm());
        for (int t = 0; t < 2; ++t) {
          const Eigen::Vector3d& p00 = grid(a, b);
          const SeedTriangle tri =
              seedTriangle(p00, t == 0 ? grid(a + 1, b) : grid(a + 1, b + 1),
                           t == 0 ? grid(a + 1, b + 1) : grid(a, b + 1), options_.seedMargin,
                           thickness);
          if (!tri.valid) continue;
          const double corners[3][2] = {{-tri.mBeta, -tri.mGamma},
                                        {1.0 + tri.mAlpha + tri.mGamma, -tri.mGamma},
                                        {-tri.mBeta, 1.0 + tri.mAlpha + tri.mBeta}};
          for (const auto& bg : corners)
            radius = std::max(radius, (p00 + bg[0] * tri.e1 + bg[1] * tri.e2 - centre).norm());
        }
        radius += thickness;
        cellSpheres_[c * n * n + b * n + a] = {centre[0], centre[1], centre[2], radius};
      }
  });
}

bool RaySegmenter::newtonHit(const Element& element, int face, const Eigen::Vector3d& o,
                             const Eigen::Vector3d& d, double& u, double& v, double& s) const {
  const double tolerance = options_.hitTolerance * element.diameter();
  auto residual = [&](double uu, double vv, double ss, Eigen::Vector3d& x, Eigen::Vector3d& du,
                      Eigen::Vector3d& dv) {
    faceTangents(element, face, uu, vv, x, du, dv);
    return (x - (o + ss * d)).norm();
  };
  Eigen::Vector3d x, du, dv;
  double r = residual(u, v, s, x, du, dv);
  for (int it = 0; it < options_.maxNewtonIterations && r > tolerance; ++it) {
    Eigen::Matrix3d j;
    j << du, dv, -d;
    Eigen::Vector3d delta;
    if (!solveJacobian(j, -(x - (o + s * d)), delta)) return false;
    double lambda = 1.0;
    bool accepted = false;
    // Down to 2^-23 of the step: near-tangent rays make J nearly singular and the full step huge.
    for (int h = 0; h < 24; ++h, lambda *= 0.5) {
      // The polynomial extension beyond the face is smooth; keep iterates near the face.
      const double uTry = std::clamp(u + lambda * delta[0], -0.5, 1.5);
      const double vTry = std::clamp(v + lambda * delta[1], -0.5, 1.5);
      const double sTry = s + lambda * delta[2];
      Eigen::Vector3d xT, duT, dvT;
      const double rTry = residual(uTry, vTry, sTry, xT, duT, dvT);
      if (rTry < r) {
        u = uTry, v = vTry, s = sTry, r = rTry;
        x = xT, du = duT, dv = dvT;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
  }
  // Stalled just above the tolerance (rounding near a collapsed edge) still is a hit.
  return r <= std::max(tolerance, 1e-10 * element.diameter());
}

int RaySegmenter::intersectFace(int element, int face, const Eigen::Vector3d& o,
                                const Eigen::Vector3d& d, double sMin, double sMax,
                                FaceHit* hits, int maxHits, SegmentWorkspace& ws) const {
  const int c = canonical_[element * kFaceCount + face];
  double boxIn, boxOut;
  if (!rayBoxInterval(canonicalBox_[c], o, d, sMin, sMax, boxIn, boxOut)) return 0;
  ++ws.facesTested;
  const Element& el = model_.elements[element];
  const int n = options_.seedCells;
  const Eigen::Vector3d* grid = seedPoints_.data() + size_t(c) * (n + 1) * (n + 1);
  const Eigen::Vector4d* spheres = cellSpheres_.data() + size_t(c) * n * n;
  const double margin = options_.seedMargin;
  const double thickness = seedThickness_[c];
  const double sSlack = options_.clusterTolerance * el.diameter();
  const double slack = options_.uvSlack;
  int count = 0;

  // Newton from the seed `r`, which becomes the root (unclamped). Returns whether it converged
  // on the face; a root not found before is appended to `hits`.
  auto solveSeed = [&](FaceHit& r) -> bool {
    ++ws.newtonSolves;
    if (!newtonHit(el, face, o, d, r.u, r.v, r.s)) return false;
    if (r.u < -slack || r.u > 1.0 + slack || r.v < -slack || r.v > 1.0 + slack) return false;
    if (r.s < sMin - sSlack || r.s > sMax + sSlack) return false;
    const FaceHit clamped{std::clamp(r.u, 0.0, 1.0), std::clamp(r.v, 0.0, 1.0),
                          std::clamp(r.s, sMin, sMax)};
    // The same root twice: within sSlack along the ray, or (a tangential double root, which
    // Newton resolves only to about the square root of its tolerance) at the same (u, v).
    for (int h = 0; h < count; ++h)
      if (std::abs(hits[h].s - clamped.s) <= sSlack ||
          (std::abs(hits[h].u - clamped.u) + std::abs(hits[h].v - clamped.v) <= 1e-6 &&
           std::abs(hits[h].s - clamped.s) <= 1e-6 * el.diameter()))
        return true;
    if (count < maxHits) hits[count++] = clamped;
    return true;
  };

  for (int b = 0; b < n; ++b)
    for (int a = 0; a < n; ++a) {
      {
        // Cull cells whose bounding sphere the ray misses.
        const Eigen::Vector4d& sphere = spheres[b * n + a];
        const Eigen::Vector3d toCentre = sphere.head<3>() - o;
        const double along = toCentre.dot(d);
        const double r2 = sphere[3] * sphere[3];
        if ((toCentre - along * d).squaredNorm() > r2) continue;
        if (along < boxIn - sphere[3] || along > boxOut + sphere[3]) continue;
      }
      const Eigen::Vector3d& p00 = grid[b * (n + 1) + a];
      const Eigen::Vector3d& p10 = grid[b * (n + 1) + a + 1];
      const Eigen::Vector3d& p01 = grid[(b + 1) * (n + 1) + a];
      const Eigen::Vector3d& p11 = grid[(b + 1) * (n + 1) + a + 1];
      // Two triangles (p00, p10, p11) and (p00, p11, p01). Each is thickened into a prism of
      // half-height `thickness` (the tessellation's deviation from the face) and enlarged by
      // `margin` in barycentrics; a ray that crosses the prism seeds Newton at its closest
      // approach to the triangle's plane. This catches rays that graze the curved face without
      // crossing the flat triangles.
      for (int t = 0; t < 2; ++t) {
        const SeedTriangle tri =
            seedTriangle(p00, t == 0 ? p10 : p11, t == 0 ? p11 : p01, margin, thickness);
        if (!tri.valid) continue;
        // x − p00 = β e1 + γ e2 + h n̂ with the dual vectors (e2 × n̂)/|n|, (n̂ × e1)/|n|.
        const Eigen::Vector3d &nHat = tri.nHat, &g1 = tri.g1, &g2 = tri.g2;
        const Eigen::Vector3d tv = o - p00;
        const double beta0 = tv.dot(g1), beta1 = d.dot(g1);
        const double gamma0 = tv.dot(g2), gamma1 = d.dot(g2);
        const double h0 = tv.dot(nHat), h1 = d.dot(nHat);
        double lo = boxIn - thickness, hi = boxOut + thickness;
        // Keeps the s with a0 + a1·s >= 0.
        auto clip = [&](double a0, double a1) {
          if (a1 == 0.0) {
            if (a0 < 0.0) hi = -1e300;
          } else if (a1 > 0.0) {
            lo = std::max(lo, -a0 / a1);
          } else {
            hi = std::min(hi, -a0 / a1);
          }
        };
        clip(thickness - h0, -h1);
        clip(thickness + h0, h1);
        clip(beta0 + tri.mBeta, beta1);
        clip(gamma0 + tri.mGamma, gamma1);
        clip(1.0 + tri.mAlpha - beta0 - gamma0, -beta1 - gamma1);
        if (lo > hi) continue;
        auto seedAt = [&](double sSeed) {
          const double beta = beta0 + sSeed * beta1, gamma = gamma0 + sSeed * gamma1;
          const double cu = t == 0 ? beta + gamma : beta;
          const double cv = t == 0 ? gamma : beta + gamma;
          return FaceHit{(a + cu) / n, (b + cv) / n, sSeed};
        };
        // The seed where the ray crosses the triangle's plane (or comes closest to it).
        const double sPlane = h1 != 0.0 ? std::clamp(-h0 / h1, lo, hi) : 0.5 * (lo + hi);
        FaceHit r = seedAt(sPlane);
        bool clean = solveSeed(r) && r.s >= lo && r.s <= hi;
        if (clean) {
          // A root inside the ray's run through the prism, crossed at a clear angle: the face
          // does not bend back within the run.
          Eigen::Vector3d x, du, dv;
          faceTangents(el, face, r.u, r.v, x, du, dv);
          const Eigen::Vector3d nr = du.cross(dv);
          clean = std::abs(nr.dot(d)) > 0.3 * nr.norm();
        }
        // An oblique ray (|cos| < 0.7 to the triangle's normal) runs through the prism for long
        // enough to cross the curved face twice while it crosses the flat triangle once (it
        // dips into and out of the face, e.g. next to a node it passes through): seed at both
        // ends and the middle of its run through the prism as well, unless the first seed gave a
        // clean crossing.
        if (!clean && std::abs(h1) < 0.7) {
          for (const double sEnd : {lo, 0.5 * (lo + hi), hi}) {
            FaceHit e = seedAt(sEnd);
            solveSeed(e);
          }
        }
      }
    }
  return count;
}

void RaySegmenter::addFaceEvents(int c, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                 double sMin, double sMax, SegmentWorkspace& ws) const {
  const FaceRef own = canonicalFace_[c];
  FaceHit hits[kMaxHitsPerFace];
  const int count = intersectFace(own.element, own.face, o, d, sMin, sMax, hits,
                                  kMaxHitsPerFace, ws);
  if (count == 0) return;
  const Element& el = model_.elements[own.element];
  const FaceRef nb = adjacency_.neighbour[own.element][own.face];
  for (int h = 0; h < count; ++h) {
    const FaceHit& hit = hits[h];
    Eigen::Vector3d x, du, dv;
    faceTangents(el, own.face, hit.u, hit.v, x, du, dv);
    const Eigen::Vector3d normal = du.cross(dv);
    const double nn = normal.norm();
    const double dn =
        nn > 0.0 ? faceNormalSign(own.face) * orientation_[own.element] * d.dot(normal) / nn : 0.0;
    // Nearly tangential hits are not classified (their interval is decided by a point test).
    const int kind = dn < -kTangential ? kEntry : dn > kTangential ? kExit : kTouch;
    const Eigen::Vector2d uv{hit.u, hit.v};
    ws.events.push_back({own.element, hit.s, kind, own.face, uv, faceXi(own.face, hit.u, hit.v)});
    if (!nb.valid()) continue;
    // The neighbour's parameters: the face map, then Newton on the neighbour's own face (the
    // two parametrisations agree at the matched points, not necessarily in between).
    Eigen::Vector2d uvB = adjacency_.uvToNeighbour[own.element][own.face].apply(uv);
    double u = uvB[0], v = uvB[1], s = hit.s;
    if (newtonHit(model_.elements[nb.element], nb.face, o, d, u, v, s) &&
        std::abs(s - hit.s) <= options_.clusterTolerance * el.diameter())
      uvB = {std::clamp(u, 0.0, 1.0), std::clamp(v, 0.0, 1.0)};
    const int nbKind = kind == kEntry ? kExit : kind == kExit ? kEntry : kTouch;
    ws.events.push_back({nb.element, hit.s, nbKind, nb.face, uvB, faceXi(nb.face, uvB[0], uvB[1])});
  }
}

void RaySegmenter::trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                         SegmentWorkspace& ws, std::vector<RaySegment>& out, double sMin,
                         double sMax) const {
  XIRAY_CHECK(std::abs(d.norm() - 1.0) < 1e-9);
  out.clear();
  ws.events.clear();
  ws.candidates.clear();
  if (ws.faceStamp.size() != canonicalFace_.size() || ws.stamp == UINT32_MAX) {
    ws.faceStamp.assign(canonicalFace_.size(), 0);
    ws.stamp = 0;
  }
  const uint32_t stamp = ++ws.stamp;

  bvh_.queryRay(o, d, sMin, sMax, [&](int e, double, double) { ws.candidates.push_back(e); });
  NewtonOptions newton;
  for (int e : ws.candidates) {
    for (int f = 0; f < kFaceCount; ++f) {
      const int c = canonical_[e * kFaceCount + f];
      if (c < 0 || ws.faceStamp[c] == stamp) continue;
      ws.faceStamp[c] = stamp;
      addFaceEvents(c, o, d, sMin, sMax, ws);
    }
    // Ray ends inside the element.
    const Element& el = model_.elements[e];
    for (int end = 0; end < 2; ++end) {
      const double s = end == 0 ? sMin : sMax;
      if (!std::isfinite(s)) continue;
      const Eigen::Vector3d x = o + s * d;
      if (!bvh_.itemBox(e).contains(x)) continue;
      const InverseResult r = inverseMap(el, x, newton);
      if (r.status != InverseStatus::Inside) continue;
      ws.events.push_back({e, s, kRayEnd, -1, Eigen::Vector2d::Zero(), r.xi});
    }
  }
  std::sort(ws.events.begin(), ws.events.end(),
            [](const SegmentWorkspace::Event& a, const SegmentWorkspace::Event& b) {
              return a.element != b.element ? a.element < b.element : a.s < b.s;
            });

  // Per element: clusters of events, then inside intervals between consecutive clusters.
  const auto& ev = ws.events;
  size_t first = 0;
  while (first < ev.size()) {
    const int e = ev[first].element;
    size_t last = first;
    while (last < ev.size() && ev[last].element == e) ++last;
    const Element& el = model_.elements[e];
    const double clusterTol = options_.clusterTolerance * el.diameter();

    struct Cluster {
      size_t begin, end;
      double s;
      int entry = -1, exit = -1;  // an event of that kind, or −1
      bool pureEntry = true, pureExit = true;
    };
    auto makeCluster = [&](size_t b) {
      Cluster cl{b, b, ev[b].s};
      size_t i = b;
      while (i < last && ev[i].s - ev[b].s <= clusterTol) {
        const int k = ev[i].kind;
        const bool entryLike = k == kEntry || (k == kRayEnd && ev[i].s == sMin);
        const bool exitLike = k == kExit || (k == kRayEnd && ev[i].s == sMax);
        if (entryLike && cl.entry < 0) cl.entry = static_cast<int>(i);
        if (exitLike && cl.exit < 0) cl.exit = static_cast<int>(i);
        cl.pureEntry = cl.pureEntry && entryLike;
        cl.pureExit = cl.pureExit && exitLike;
        ++i;
      }
      cl.end = i;
      return cl;
    };

    bool open = false;
    RaySegment seg;
    Cluster cur = makeCluster(first);
    while (cur.end < last) {
      const Cluster next = makeCluster(cur.end);
      bool inside;
      if (cur.pureEntry && next.pureExit) {
        inside = true;
      } else if (cur.pureExit && next.pureEntry) {
        inside = false;
      } else {
        ++ws.midpointTests;
        const double sMid = 0.5 * (cur.s + next.s);
        const Eigen::Vector3d x = o + sMid * d;
        // No ξ slack: a ray that runs along a shared face within the default slack must be in
        // one element only.
        NewtonOptions strict;
        strict.xiSlack = 1e-12;
        NewtonOptions given = strict;
        given.initialGuess = InitialGuess::Given;
        InverseResult r = inverseMap(el, x, given, 0.5 * (ev[cur.begin].xi + ev[next.begin].xi));
        if (r.status != InverseStatus::Inside) r = inverseMap(el, x, strict);
        inside = r.status == InverseStatus::Inside;
      }
      if (inside) {
        if (!open) {
          open = true;
          const auto& in = ev[cur.entry >= 0 ? cur.entry : cur.begin];
          seg.element = e;
          seg.sIn = cur.s;
          seg.xiIn = in.xi;
          seg.faceIn = in.face;
          seg.uvIn = in.uv;
        }
        // Consecutive inside intervals (an event inside the element, e.g. a touch) merge.
        const auto& outEv = ev[next.exit >= 0 ? next.exit : next.begin];
        seg.sOut = next.s;
        seg.xiOut = outEv.xi;
        seg.faceOut = outEv.face;
        seg.uvOut = outEv.uv;
      } else if (open) {
        out.push_back(seg);
        open = false;
      }
      cur = next;
    }
    if (open) out.push_back(seg);
    first = last;
  }
  std::sort(out.begin(), out.end(), [](const RaySegment& a, const RaySegment& b) {
    if (a.sIn != b.sIn) return a.sIn < b.sIn;
    if (a.sOut != b.sOut) return a.sOut < b.sOut;
    return a.element < b.element;
  });
}

}  // namespace xiray
