#pragma once
/// xiray-precompute --resample: the resample mode's world grid (formats/resample_grid_build.h)
/// built and written to its HDF5 file (formats/resample_grid_io.h).

#include <filesystem>
#include <string>

#include "core/model.h"
#include "core/result.h"
#include "formats/resample_grid_build.h"

namespace xiray {

/// Resolves `fieldSpec` (core/field.h; empty = the model's first field), builds the grid and
/// writes it to `path` (formats/resample_grid_io.h, atomically). Returns a one-line summary
/// (size, inside voxels, seconds, file) for the tool to print.
Result<std::string> precomputeResampleGrid(const Model& model, const std::string& fieldSpec,
                                           const std::filesystem::path& path,
                                           const ResampleOptions& options);

}  // namespace xiray
