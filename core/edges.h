#pragma once
/// The element boundaries (issue #17): the curved edges of every element, drawn over a
/// rendered image as CMGUI and ParaView draw them, so that modellers can see their mesh.
///
/// Each of an element's 12 edges (ξ along one axis, the other two at 0 or 1) is a curve X(ξ)
/// of the element's geometry; an edge shared by neighbouring elements is drawn once and a
/// collapsed edge (the apex of a heart) not at all. Drawing projects each edge through the
/// camera, subdividing it in ξ until every piece's projected midpoint lies within a quarter of
/// a pixel of its chord (so the curves look smooth at any zoom), marks the pixels the pieces
/// cross (one pixel wide) and blends the edge colour into each marked pixel once.

#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/image.h"
#include "core/model.h"

namespace xiray {

/// One element edge: element e's ξ from xiStart to xiEnd (one component varies).
struct ElementEdge {
  int element = -1;
  Eigen::Vector3d xiStart, xiEnd;
};

/// Every edge of `model` once (shared edges are matched by their ends and midpoint in world
/// space, within 1e-6 of the model's diagonal), collapsed edges left out.
std::vector<ElementEdge> modelEdges(const Model& model);

struct EdgeStyle {
  Eigen::Vector3d colour{1.0, 1.0, 1.0};  ///< linear RGB in [0, 1]
  double opacity = 0.8;                   ///< blended over the image, in [0, 1]
};

/// The pixels (row-major, top row first) that the projected edges cross in a width × height
/// image seen through `camera`.
std::vector<char> edgeCoverage(const Model& model, const std::vector<ElementEdge>& edges,
                               const Camera& camera, int width, int height);

/// Blends style.colour with style.opacity into every pixel of `image` that an edge crosses
/// (colour and alpha: the alpha becomes a + (1 − a)·opacity). Returns the pixels drawn.
long drawEdges(Image& image, const Model& model, const std::vector<ElementEdge>& edges,
               const Camera& camera, const EdgeStyle& style);

}  // namespace xiray
