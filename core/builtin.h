#pragma once
/// Built-in models (docs/design.md §11), generated from analytic shapes.
///
/// - "heart": a left ventricle as CMISS builds one: prolate spheroidal (focus 42 mm),
///   4 (θ, ξ1) × 4 (μ apex→base, ξ2) × 1 (λ through the wall, ξ3) elements; λ bicubic-linear
///   Hermite, μ and θ trilinear; radial, circumferential and longitudinal strain as 11×11×6
///   grid fields per element, and "fibre_angle" (radians, +60° endocardium to −60° epicardium)
///   as a nodal bicubic-linear Hermite scalar.
/// - "tongue": 4×4×4 tricubic Hermite elements of a bent, tapered block with three muscle-fibre
///   vector fields as nodal tricubic fields. "tongue:N" builds N×N×N elements.

#include <string>
#include <vector>

#include "core/model.h"
#include "core/result.h"

namespace xiray {

/// The names makeBuiltinModel accepts (without the "builtin:" prefix), for help texts.
std::vector<std::string> builtinModelNames();

/// Builds a built-in model by name: "heart", "tongue", "tongue:N" (1 <= N <= 64). A leading
/// "builtin:" is accepted. Unknown names give an error listing the known ones.
Result<Model> makeBuiltinModel(const std::string& name);

}  // namespace xiray
