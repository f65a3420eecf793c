#pragma once
/// Writer for EX Version 3 (docs/ex-format.md), the dialect current Zinc/CMGUI
/// reads and writes.
///
/// The canonical Bernstein form is written so that it reads back exactly (to rounding): each
/// element gets its own lattice of nodes per field (nodes whose parameters coincide exactly
/// are shared), with a Lagrange basis of the element's degree per direction (Bernstein →
/// Lagrange at equispaced nodes is exact for the same degree), or c.Hermite in a cubic
/// direction where the element's `basis` string says c.Hermite (node values and ξ-derivatives,
/// no scale factors). Degree 0 is raised to linear (exact). The coordinate system is kept:
/// prolate spheroidal and cylindrical polar components are interpolated as such and never
/// refit in Cartesian form; θ needs no wrap ("no modify") because node values are per element.
/// Grid fields cannot be expressed in EX and are skipped (their names are returned).

#include <filesystem>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/result.h"

namespace xiray {

/// Writes `model` to `file` atomically (formats/atomic_file.h). The geometry becomes the field
/// "coordinates"; every Bernstein field is written under its name. Names of skipped (grid)
/// fields go to `skippedFields` when given; the caller prints the warning. Fails if the
/// elements do not share one coordinate system.
Status writeExModel(const Model& model, const std::filesystem::path& file,
                    std::vector<std::string>* skippedFields = nullptr);

/// The EX Version 3 text writeExModel writes.
Result<std::string> exModelText(const Model& model,
                                std::vector<std::string>* skippedFields = nullptr);

}  // namespace xiray
