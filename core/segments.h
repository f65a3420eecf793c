#pragma once
/// Exact ray → ordered element segments (docs/design.md §5, the CPU reference path).
///
/// A ray r(s) = o + s·d (|d| = 1, s in world units) crosses the mesh as segments
/// {element, sIn, sOut, ξIn, ξOut, faceIn, faceOut, (u,v)In, (u,v)Out}. Method: a BVH of the
/// element hulls gives candidate elements; each non-degenerate face of a candidate is
/// intersected once per ray (a face shared by two elements is intersected once, on its
/// canonical side, and gives the exit of one element and the entry of the other at the same s):
/// the face's bounding box culls, its (n×n-cell) tessellation gives seeds (each triangle
/// thickened into a prism by twice the tessellation's deviation from the face, so grazing rays
/// seed too, and widened across each edge by as much plus a barycentric margin, for faces that
/// bend within their plane such as the heart's flat base with its curved rim; oblique rays also seed at the ends and middle of their run through the prism, so
/// both roots of a ray that dips into and out of a face are found), Newton on (u, v, s) refines
/// each to |X(u,v) − r(s)| ≤ hitTolerance·diameter. Nearly tangential hits (|cos| < 1e-5) are
/// not classified as entry or exit. Per element the hits are
/// sorted and clustered (hits closer than clusterTolerance·diameter are one event, e.g. a ray
/// through an edge or vertex), and each interval between consecutive events is inside the
/// element when it runs from a pure entry to a pure exit (sign of d·n, outward normal) or, in
/// every other case, when the inverse map (without ξ slack) places its midpoint inside.
/// Consecutive inside
/// intervals are merged. This makes rays through edges and vertices shared by several elements
/// give neither bogus nor missing segments, and handles non-convex elements (several segments
/// per element) and collapsed faces (the heart's apex, skipped as degenerate).
///
/// Tested against brute-force point-location marching (tests/core/test_segments.cpp) on random,
/// grazing and corner/edge rays through the built-in heart and tongue.
/// GLSL twin of the Newton hit refinement (RaySegmenter::newtonHit): shaders/face_hit.glsl.
/// Limitations: a ray that grazes a curved face so closely that Newton finds only one of the two
/// nearby roots can lose a segment much shorter than a seed cell; a ray lying in a face
/// (measure zero) gives an arbitrary one of the two elements or none. Cost grows with oblique
/// rays (more seeds): about 20k rays/s per core on the heart.

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/bvh.h"
#include "core/faces.h"

namespace xiray {

class Model;

/// One element's piece of a ray. faceIn/faceOut are −1 where the segment starts or ends inside
/// the element (the ray's sMin or sMax lies in it); uv are then (0, 0).
struct RaySegment {
  int element = -1;
  double sIn = 0.0, sOut = 0.0;     ///< ray parameter, world units (|d| = 1)
  Eigen::Vector3d xiIn, xiOut;      ///< element ξ at the ends
  int faceIn = -1, faceOut = -1;    ///< docs/design.md §2 numbering
  Eigen::Vector2d uvIn, uvOut;      ///< face parameters at the ends
};

struct SegmentOptions {
  /// Seed tessellation: cells per face direction (2·n² triangles per face).
  int seedCells = 8;
  /// Seed triangles are enlarged by this barycentric margin, so rays that pass just outside the
  /// flat triangles still seed Newton on the curved face.
  double seedMargin = 0.1;
  /// Newton on (u, v, s) stops at |X(u, v) − r(s)| ≤ hitTolerance × element diameter
  /// (double precision).
  double hitTolerance = 1e-12;
  int maxNewtonIterations = 24;
  /// A hit counts when u, v ∈ [−uvSlack, 1 + uvSlack] (then clamped to [0, 1]).
  double uvSlack = 1e-9;
  /// Hits of one element closer than this × element diameter along the ray are one event.
  double clusterTolerance = 1e-9;
  /// Relative area below which a face is degenerate and skipped (docs/design.md §2).
  double degenerateTolerance = 1e-9;
  /// Relative tolerance of the face adjacency match (computeFaceAdjacency).
  double adjacencyTolerance = 1e-6;
};

/// Caller-owned scratch of RaySegmenter::trace: one per thread, reused between rays, so that
/// tracing allocates nothing once its vectors have grown.
struct SegmentWorkspace {
  struct Event {
    int element;
    double s;
    int kind;  ///< 0 entry, 1 exit, 2 touch (d·n ≈ 0), 3 ray end inside the element
    int face;
    Eigen::Vector2d uv;
    Eigen::Vector3d xi;
  };
  std::vector<uint32_t> faceStamp;
  uint32_t stamp = 0;
  std::vector<int> candidates;
  std::vector<Event> events;
  /// Counters since construction (for statistics): faces intersected, Newton solves, midpoint
  /// inverse maps.
  long facesTested = 0, newtonSolves = 0, midpointTests = 0;
};

/// Traces rays through a model. Holds the BVH, face adjacency, degenerate faces and the seed
/// tessellations; the model must outlive it and stay unchanged. trace() is const and
/// thread-safe (each thread its own SegmentWorkspace).
class RaySegmenter {
 public:
  explicit RaySegmenter(const Model& model, const SegmentOptions& options = {});

  /// Writes the segments of r(s) = o + s·d, s ∈ [sMin, sMax], into `out` (cleared first),
  /// ordered by sIn (ties by sOut, then element). `d` must have unit length (checked).
  void trace(const Eigen::Vector3d& o, const Eigen::Vector3d& d, SegmentWorkspace& workspace,
             std::vector<RaySegment>& out, double sMin = 0.0,
             double sMax = std::numeric_limits<double>::infinity()) const;

  const Model& model() const { return model_; }
  const Bvh& bvh() const { return bvh_; }
  const FaceAdjacency& adjacency() const { return adjacency_; }
  /// Per element, bit f ⇔ face f degenerate.
  const std::vector<uint8_t>& degenerateMasks() const { return degenerate_; }
  const SegmentOptions& options() const { return options_; }

 private:
  struct FaceHit {
    double u, v, s;
  };
  int intersectFace(int element, int face, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double sMin, double sMax, FaceHit* hits, int maxHits,
                    SegmentWorkspace& ws) const;
  bool newtonHit(const Element& element, int face, const Eigen::Vector3d& o,
                 const Eigen::Vector3d& d, double& u, double& v, double& s) const;
  void addFaceEvents(int canonical, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double sMin, double sMax, SegmentWorkspace& ws) const;

  const Model& model_;
  SegmentOptions options_;
  Bvh bvh_;
  FaceAdjacency adjacency_;
  std::vector<uint8_t> degenerate_;
  std::vector<int> orientation_;
  /// canonical_[e*6 + f]: index of the face's canonical record (shared by both sides), −1 for
  /// degenerate faces.
  std::vector<int> canonical_;
  /// Per canonical record: its (element, face), box and seed grid of (seedCells+1)² points.
  std::vector<FaceRef> canonicalFace_;
  std::vector<Box3> canonicalBox_;
  std::vector<Eigen::Vector3d> seedPoints_;
  /// Per canonical record: half-thickness of the seed prisms (world units).
  std::vector<double> seedThickness_;
  /// Per canonical record, per seed cell: bounding sphere (centre, radius) of its seed prisms.
  std::vector<Eigen::Vector4d> cellSpheres_;
};

}  // namespace xiray
