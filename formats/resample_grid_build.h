#pragma once
/// Builds the world grid of the `resample` mode (docs/design.md §9): N samples on the longest axis
/// of the model's bounding box with cubic voxels (the other axes get as many samples as their
/// extent needs, at least 2, so the grid covers the whole box), and at every sample a point
/// location (core/locate.h: BVH + Newton in double) giving the scalar field value and the
/// inside mask. Multi-threaded over grid rows (core/parallel.h); each row seeds the next voxel
/// from the previous one's element and ξ. The grid format and its boundary fill are
/// documented in formats/resample_grid_io.h.
///
/// It sits beside the grid's type and uses core only, so that both the precompute
/// (precompute/resample_grid.h writes the grid to a file) and the runtime (runtime/
/// render_session.cpp builds it in memory when no grid file is given) can build a grid.

#include <cstddef>
#include <string>

#include "core/field.h"
#include "core/model.h"
#include "core/newton.h"
#include "core/result.h"
#include "formats/resample_grid_io.h"

namespace xiray {

struct ResampleOptions {
  /// Samples on the longest axis of the bounding box (>= 2; the seed used 500).
  int samples = 256;
  /// Worker threads; 0 = hardware concurrency.
  int threads = 0;
  /// Progress bar on stderr (when it is a terminal).
  bool progress = false;
  /// Newton per voxel: the double defaults of core/newton.h without polishing steps (the
  /// tolerance, 1e-10 × element diameter, is far below the float texture's precision).
  NewtonOptions newton = noPolish();
  /// Written into the file's generator attribute.
  std::string generator = "xiray";

  static NewtonOptions noPolish() {
    NewtonOptions o;
    o.polishIterations = 0;
    return o;
  }
};

struct ResampleReport {
  size_t voxels = 0;
  size_t insideVoxels = 0;
  size_t undefinedVoxels = 0;  ///< inside an element where the field is not defined (outside)
  double seconds = 0.0;
};

/// Samples `field` of `model` on the grid; field.label is stored as the grid's field
/// attribute. Fails on samples < 2 or > 4096, or an empty model.
Result<ResampleGrid> buildResampleGrid(const Model& model, const ScalarFieldRef& field,
                                       const ResampleOptions& options = {},
                                       ResampleReport* report = nullptr);

}  // namespace xiray
