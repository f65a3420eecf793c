#pragma once
/// EX reader: the θ wrap. A component whose modify function is not "no modify" holds an angle
/// (θ of a prolate spheroidal or cylindrical polar geometry) that jumps by 2π somewhere in the
/// element; Zinc makes it continuous before it evaluates the basis (FE_basis_modify_theta_in_xi1,
/// docs/ex-format.md §9). This is the same fix-up, applied to the assembled parameters of one
/// component.
///
/// Neighbours: formats/ex_assembler.h calls it for every component with a Modify
/// (formats/ex_records.h) after mapping the node values to the element's parameters.

#include <vector>

#include "formats/ex_basis.h"
#include "formats/ex_records.h"

namespace xiray::ex {

/// Wraps `values`, the parameters of one component of basis `bases` in EX function order: the
/// apex copy (a collapsed ξ2 or ξ3 side takes the angles of the row next to it), then the walk
/// along xi1 rows with row and layer offsets.
void modifyTheta(const std::vector<ExBasis1D>& bases, Modify mode, std::vector<double>& values);

}  // namespace xiray::ex
