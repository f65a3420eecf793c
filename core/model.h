#pragma once
/// A finite element model in canonical form: elements (Bernstein geometry in their coordinate
/// systems) and fields over them.

#include <string>
#include <vector>

#include "core/element.h"
#include "core/field.h"

namespace xiray {

class Model {
 public:
  std::string name;
  /// Where the model came from: "builtin:heart", a file path, …
  std::string source;
  std::vector<Element> elements;
  std::vector<Field> fields;
  /// Number of nodes in the source description (0 where there are none).
  size_t nodeCount = 0;

  /// Union of the element bounds.
  Box3 bounds() const;
  const Field* findField(const std::string& fieldName) const;
  Field* findField(const std::string& fieldName);
};

/// Gauss–Legendre points and weights on [0, 1] for n = 1..8 points.
void gaussLegendre01(int n, double* points, double* weights);

/// Volume of an element by n³-point Gauss quadrature of |det J| (world space).
double elementVolume(const Element& element, int pointsPerDirection = 4);
/// Smallest det J over the n³ Gauss points (≤ 0 flags an inverted or collapsed element).
double minJacobianDeterminant(const Element& element, int pointsPerDirection = 4);
/// Sum of element volumes.
double modelVolume(const Model& model, int pointsPerDirection = 4);

}  // namespace xiray
