#pragma once
/// A model's summary as xiray-inspect prints it: counts, bases, coordinate systems, fields with
/// their ranges, volume, bounding box, degenerate faces and inverted elements.

#include <map>
#include <string>
#include <vector>

#include "core/model.h"

namespace xiray {

struct FieldSummary {
  std::string name;
  std::string representation;  ///< "bernstein" or "grid"
  int components = 0;
  std::vector<std::string> componentNames;
  int elementsDefined = 0;
  /// Per-component range: exact for grid fields (the samples), a bound for Bernstein fields
  /// (the control values bound the field by the convex-hull property).
  std::vector<double> lo, hi;
};

struct ModelSummary {
  std::string name, source;
  size_t elements = 0, nodes = 0;
  std::map<std::string, int> bases;              ///< basis string → element count
  std::map<std::string, int> coordinateSystems;  ///< description → element count
  std::vector<FieldSummary> fields;
  /// Σ of elementVolume with `quadraturePoints` per direction.
  double volume = 0.0;
  int quadraturePoints = 4;
  Box3 bounds;
  /// (element, face) pairs whose face area is below 1e-9 of the element's squared diameter.
  std::vector<std::pair<int, int>> degenerateFaces;
  /// Elements whose det J ≤ 0 at some Gauss point.
  std::vector<int> nonPositiveJacobian;
};

ModelSummary summarizeModel(const Model& model, int quadraturePoints = 4);

}  // namespace xiray
