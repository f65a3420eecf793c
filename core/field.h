#pragma once
/// Fields over a model's elements (docs/design.md §3 "Fields"): per element either a Bernstein
/// volume (own degrees, scalar or vector) or a grid field (an n1×n2×n3 lattice of samples over
/// the element's ξ-cube, interpolated trilinearly). Derived fields (ξ1, ξ2, ξ3, det J, vector
/// magnitude and components) need no data and are reached through ScalarFieldRef.
/// GLSL twin of evaluateScalar and evaluateGrid: shaders/grid_field.glsl.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/bernstein.h"
#include "core/result.h"

namespace xiray {

class Model;

/// Samples of one element's grid field: values[((k*n[1] + j)*n[0] + i)*components + c] at
/// ξ = (i/(n0-1), j/(n1-1), k/(n2-1)). Every n_a >= 2.
struct GridSamples {
  std::array<int, 3> n{2, 2, 2};
  std::vector<double> values;
};

enum class FieldRepresentation { Bernstein, Grid };

class Field {
 public:
  std::string name;
  int components = 1;
  std::vector<std::string> componentNames;
  FieldRepresentation representation = FieldRepresentation::Bernstein;
  /// Per element (Bernstein representation); a volume with 0 components = not defined there.
  std::vector<BernsteinVolume> bernstein;
  /// Per element (Grid representation); empty values = not defined there.
  std::vector<GridSamples> grid;

  bool definedOn(int element) const;
  /// Value at (element, ξ) into value[0..components-1]; false where the field is undefined.
  bool evaluate(int element, const Eigen::Vector3d& xi, double* value) const;
  /// Value and ξ-gradient (gradient[c*3 + a] = ∂v_c/∂ξ_a); false where undefined.
  bool evaluateWithGradient(int element, const Eigen::Vector3d& xi, double* value,
                            double* gradient) const;
  /// Per-component range over the elements where the field is defined (control values for
  /// Bernstein fields, which bound the field; samples for grid fields, which are exact).
  void range(std::vector<double>& lo, std::vector<double>& hi) const;
};

/// Trilinear interpolation of grid samples, value and ξ-gradient (gradient may be null).
void evaluateGrid(const GridSamples& g, int components, const Eigen::Vector3d& xi, double* value,
                  double* gradient);

/// What a renderer samples: one scalar from a field or a derived quantity.
struct ScalarFieldRef {
  enum class Kind { FieldComponent, FieldMagnitude, Xi, JacobianDeterminant };
  Kind kind = Kind::FieldComponent;
  int field = -1;      ///< index into Model::fields (field kinds)
  int component = 0;   ///< field component, or ξ axis for Kind::Xi
  std::string label;   ///< as written by the user, for messages and legends
};

/// Parses a field specification: "NAME" (component 0 of a scalar, magnitude of a vector),
/// "NAME[i]" or "NAME.COMPONENT_NAME" (one component), "NAME:magnitude", or the derived
/// names "xi1", "xi2", "xi3", "detJ". The error lists the model's fields.
Result<ScalarFieldRef> resolveScalarField(const Model& model, const std::string& spec);

/// The scalar at (element, ξ); false where the field is undefined on the element.
bool evaluateScalar(const Model& model, const ScalarFieldRef& ref, int element,
                    const Eigen::Vector3d& xi, double& value);

}  // namespace xiray
