#pragma once
/// One entry point for every tool: a model specification → a Model.
///
/// Accepted specifications:
/// - `builtin:heart`, `builtin:tongue`, `builtin:tongue:N` (core/builtin.h);
/// - a `.vtu` file (VTK Lagrange or linear hexahedra, formats/vtu.h);
/// - an EX file (`.exfile`, `.exf`, `.ex2`, `.ex3`, `.exnode`, `.exelem`, each optionally `.gz`);
/// - several EX files joined by commas (`heart.exnode,heart.exelem`);
/// - a folder: every EX file in it, read as one model.

#include <filesystem>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/result.h"

namespace xiray {

/// Loads a model from a specification (see above). Errors name the file and the problem.
Result<Model> loadModel(const std::string& spec);

/// Whether a path names an EX file by its extension (".gz" stripped first).
bool isExFileName(const std::filesystem::path& path);

/// One line for --help texts describing the accepted specifications.
std::string modelSpecHelp();

}  // namespace xiray
