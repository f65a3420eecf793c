#include "precompute/resample_grid.h"

#include <cstdio>

#include "core/field.h"
#include "formats/resample_grid_io.h"

namespace xiray {

Result<std::string> precomputeResampleGrid(const Model& model, const std::string& fieldSpec,
                                           const std::filesystem::path& path,
                                           const ResampleOptions& options) {
  std::string spec = fieldSpec;
  if (spec.empty()) {
    if (model.fields.empty())
      return Error{"resample grid: model '" + model.name + "' has no field; give --field"};
    spec = model.fields.front().name;
  }
  Result<ScalarFieldRef> field = resolveScalarField(model, spec);
  if (!field) return Error{"resample grid: " + field.error()};
  ResampleReport report;
  Result<ResampleGrid> grid = buildResampleGrid(model, *field, options, &report);
  if (!grid) return Error{grid.error()};
  if (Status s = writeResampleGrid(path, *grid); !s) return Error{s.error()};
  char line[512];
  std::snprintf(line, sizeof(line),
                "resample grid  %dx%dx%d (spacing %.6g), field %s, %zu of %zu voxels inside, "
                "%.2f s, written to %s",
                grid->size[0], grid->size[1], grid->size[2], grid->spacing, spec.c_str(),
                report.insideVoxels, report.voxels, report.seconds, path.string().c_str());
  return std::string(line);
}

}  // namespace xiray
