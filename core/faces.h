#pragma once
/// Element faces (docs/design.md §2): numbering f = 2·axis + side with parameters (u, v) the two
/// other ξ components in increasing axis order (faceXi / faceUv in core/element.h), face areas
/// and degenerate-face detection, outward normals, tessellation for rasterisation, and
/// face adjacency between elements.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/element.h"
#include "core/result.h"

namespace xiray {

class Model;

/// World position X and tangents ∂X/∂u, ∂X/∂v of face `face` at (u, v).
void faceTangents(const Element& element, int face, double u, double v, Eigen::Vector3d& xWorld,
                  Eigen::Vector3d& dXdu, Eigen::Vector3d& dXdv);

/// +1 or −1 such that faceNormalSign(face) · elementOrientation · (∂X/∂u × ∂X/∂v) points out of
/// the element: +1 for faces 1, 2, 5 and −1 for faces 0, 3, 4 (for the identity map).
int faceNormalSign(int face);

/// Orientation of the element's ξ frame: the sign of det J at the ξ-centre (+1 or −1; +1 where
/// det J is 0 there).
int elementOrientation(const Element& element);

/// World area of a face: Gauss–Legendre quadrature (`pointsPerDirection`² points, 1..8) of
/// |∂X/∂u × ∂X/∂v| over [0, 1]².
double faceArea(const Element& element, int face, int pointsPerDirection = 8);

/// Whether a face is degenerate (docs/design.md §2): area below `relativeTolerance` × diameter².
bool isDegenerateFace(const Element& element, int face, double relativeTolerance = 1e-9);

/// Bit f set ⇔ face f of the element is degenerate.
uint8_t degenerateFaceMask(const Element& element, double relativeTolerance = 1e-9);

/// Per element of the model, its degenerate-face mask.
std::vector<uint8_t> degenerateFaceMasks(const Model& model, double relativeTolerance = 1e-9);

/// Conservative world box of one face: control-point bounds of the face's Bernstein slice
/// through the coordinate system's interval bounds.
Box3 faceBounds(const Element& element, int face);

// ---------------------------------------------------------------------------------------------
// Tessellation

/// A vertex of a face tessellation: world position, the element's ξ there, element and face.
struct FaceVertex {
  Eigen::Vector3d xWorld;
  Eigen::Vector3d xi;
  int element = 0;
  int face = 0;
  /// The face is on the model's exterior surface (no neighbour; set by inflateBoundaryFaces).
  bool boundary = false;
};

/// Triangles over element faces. Each face contributes an n×n grid of vertices at
/// (u, v) = (a/(n−1), b/(n−1)) (vertex index faceFirstVertex + b·n + a) and 2(n−1)² triangles,
/// wound counter-clockwise seen from outside the element (outward normal by the right-hand
/// rule). Faces of different elements do not share vertices.
struct FaceMesh {
  std::vector<FaceVertex> vertices;
  std::vector<uint32_t> indices;  ///< three per triangle, into `vertices`
};

/// Tessellates every face of every element with an n×n vertex grid (n >= 2). Degenerate faces
/// (docs/design.md §2) are left out unless `includeDegenerate`.
FaceMesh tessellateFaces(const Model& model, int n, bool includeDegenerate = false);

/// Makes the flat triangles of `mesh` = tessellateFaces(model, n) enclose the curved exterior
/// surface, for rasterisation (runtime/depth_peeling.h): flat triangles lie inside a convex
/// face by up to their sagitta, so a ray that grazes the surface between them and the face
/// would miss an element it crosses (over millimetres at grazing incidence). Every vertex on a
/// boundary face (FaceAdjacency: no neighbour) moves outward: one inside such a face by δ along
/// the face's exact outward normal, where δ = 2 × the largest deviation along the normal of
/// the face from the flat triangles of the cells around the vertex (at their centres, triangle
/// centroids and edge midpoints, in world units) + 1e-6 × the element's diameter; one that
/// several faces share (an edge or corner of the
/// surface, or the rim of an interior face where it meets the surface) by the one vector m with
/// m·n_i >= δ for the normals n_i of all boundary faces through it (along their normalised mean,
/// at most 4δ long; δ the largest of theirs). Coincident vertices (within 1e-7 × the model's
/// diagonal) move alike in every face that has them, so the mesh stays watertight and the two
/// sides of an interior face stay coincident. Marks FaceVertex::boundary. Returns the largest δ.
double inflateBoundaryFaces(const Model& model, int n, FaceMesh& mesh);

// ---------------------------------------------------------------------------------------------
// Adjacency

/// An element face.
struct FaceRef {
  int element = -1;
  int face = -1;
  bool valid() const { return element >= 0; }
  bool operator==(const FaceRef&) const = default;
};

/// How the (u, v) of one face map onto the (u', v') of the coincident face of a neighbour:
/// first swap u and v if `swap`, then u' = 1 − u' if `flipU`, then v' = 1 − v' if `flipV`.
struct FaceParameterMap {
  bool swap = false, flipU = false, flipV = false;

  Eigen::Vector2d apply(const Eigen::Vector2d& uv) const;
  /// The map from the neighbour's parameters back to these.
  FaceParameterMap inverse() const;
};

/// Two coincident faces of (different, or one periodic) element(s): a.element <= b.element.
struct FacePair {
  FaceRef a, b;
  FaceParameterMap aToB;
};

/// Face adjacency of a model.
struct FaceAdjacency {
  /// neighbour[e][f]: the face that coincides with face f of element e, or invalid (boundary or
  /// degenerate face).
  std::vector<std::array<FaceRef, 6>> neighbour;
  /// uvToNeighbour[e][f]: maps (u, v) on face f of e to the neighbour's (u, v) (valid only where
  /// neighbour[e][f] is).
  std::vector<std::array<FaceParameterMap, 6>> uvToNeighbour;
  /// Every interior pair once.
  std::vector<FacePair> interiorPairs;
  /// Non-degenerate faces without a neighbour (the model's exterior surface).
  std::vector<FaceRef> boundaryFaces;
  /// Degenerate faces (no neighbour, not boundary).
  std::vector<FaceRef> degenerateFaces;
};

/// A face set of the exterior surface (runtime/surface_renderer.h SurfaceOptions::face):
/// "exterior" → −1 (every exterior face), "xiN=0" / "xiN=1" (N in 1..3) → face 2·(N−1) + side.
Result<int> parseSurfaceFaces(const std::string& text);

/// Finds coincident faces by comparing world positions at a 3×3 grid of (u, v) points under all
/// 8 parameter maps (swap/flip). Two faces match when every point agrees within
/// `relativeTolerance` × the smaller element diameter. Candidates come from a sort of the face
/// centres along one direction (a sweep), so conforming meshes cost O(F log F) for F faces.
/// Degenerate faces (`relativeAreaTolerance`, see isDegenerateFace) have no neighbour.
FaceAdjacency computeFaceAdjacency(const Model& model, double relativeTolerance = 1e-6,
                                   double relativeAreaTolerance = 1e-9);

}  // namespace xiray
