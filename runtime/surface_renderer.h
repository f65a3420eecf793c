#pragma once
/// The surface colour map (issue #17 item 3; the seed's Figure 6 checks its volume renders
/// against one): a field colour-mapped on the model's exterior faces, or on one face set of
/// them (ξ3 = 0, the heart's endocardium), with isolines at chosen values, as CMGUI and
/// ParaView draw a surface. CPU, double precision, on the reference's exact ray segments
/// (core/segments.h): per pixel the first segment that enters its element through a face of
/// the set gives (element, ξ) on the face, the field there and its colour (the transfer
/// function's colour, unshaded and opaque: the value reads off the colour bar). A pixel lies on
/// the isoline of v where the surface value minus v changes sign to its right or lower
/// neighbour (both on the surface). Drawn over an image at a chosen opacity, so the surface
/// is an alternative to the volume (opacity 1) or a layer over it.

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/faces.h"  // parseSurfaceFaces
#include "core/field.h"
#include "core/image.h"
#include "core/model.h"
#include "core/result.h"
#include "core/segments.h"
#include "core/transfer_function.h"

namespace xiray {

struct SurfaceOptions {
  /// The face set: −1 every exterior face, else face f (docs/design.md §2: 2·axis + side, so
  /// 4 is ξ3 = 0) of every element where it lies on the exterior surface.
  int face = -1;
  std::vector<double> isolines;                   ///< field values
  Eigen::Vector3d isolineColour{0.0, 0.0, 0.0};
  double opacity = 1.0;  ///< over the image it is drawn on, in [0, 1]
  int threads = 0;       ///< 0 = all cores
};

/// Per pixel of a width × height image (row-major, top row first): the field on the surface,
/// NaN where the pixel's ray meets no face of the set (or the field is undefined there).
/// Rows are skipped once `cancel` (if given) is set: the values are then incomplete.
std::vector<double> surfaceValues(const Model& model, const ScalarFieldRef& field,
                                  const Camera& camera, int width, int height,
                                  const SurfaceOptions& options,
                                  const std::atomic<bool>* cancel = nullptr);
/// The same on a segmenter of the model kept by the caller (its BVH and face seeds are built
/// once for many frames: the viewer's).
std::vector<double> surfaceValues(const RaySegmenter& segmenter, const ScalarFieldRef& field,
                                  const Camera& camera, int width, int height,
                                  const SurfaceOptions& options,
                                  const std::atomic<bool>* cancel = nullptr);

/// Paints surfaceValues (of image's size) over `image` as drawSurface does.
long paintSurface(Image& image, const std::vector<double>& values, const TransferFunction& tf,
                  const SurfaceOptions& options);

/// Draws the surface map over `image` (its size): the colour of `tf` at each surface value
/// (tf already on field values: rescale a shape first), isolines over it, blended at
/// options.opacity (alpha as drawEdges: a + (1 − a)·opacity). Returns the surface pixels.
long drawSurface(Image& image, const Model& model, const ScalarFieldRef& field,
                 const TransferFunction& tf, const Camera& camera,
                 const SurfaceOptions& options);

}  // namespace xiray
