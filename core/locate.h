#pragma once
/// Point location x → (element, ξ) (docs/design.md §4, §5): BVH candidates whose box contains the
/// point, then the Newton inverse map of core/newton.h in each.

#include <optional>

#include <Eigen/Core>

#include "core/bvh.h"
#include "core/newton.h"

namespace xiray {

class Model;

/// An element and the ξ of a point in it.
struct PointLocation {
  int element = -1;
  Eigen::Vector3d xi{0.5, 0.5, 0.5};
};

/// Finds an element containing xWorld (world units) and its ξ. `bvh` must be built over the
/// model's element boxes (elementBoxes(model)). `hint` (e.g. the previous sample of a ray) is
/// tried first, from its ξ: along a ray that is one or two Newton iterations. Then every other
/// candidate is tried from the best of a 3³ seed grid, and a candidate that reports
/// NotConverged or Singular is retried from the 8 seeds of a 2³ grid and the centre.
/// Where several elements contain the point (on a shared face) the first found is returned.
/// Limitation: a candidate whose Newton stops on the box boundary (`Outside`) is not retried,
/// so a point inside a very strongly curved element can be missed (see core/newton.h).
/// No allocation.
std::optional<PointLocation> locatePoint(const Model& model, const Bvh& bvh,
                                         const Eigen::Vector3d& xWorld,
                                         const PointLocation* hint = nullptr,
                                         const NewtonOptions& options = {});

}  // namespace xiray
