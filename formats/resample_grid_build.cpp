#include "formats/resample_grid_build.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <vector>

#include "core/bvh.h"
#include "core/locate.h"
#include "core/model_hash.h"
#include "core/parallel.h"
#include "core/progress.h"
#include "core/timestamp.h"

namespace xiray {

namespace {

/// Outside voxels with an inside 26-neighbour get the mean of those neighbours (one pass,
/// enough for every trilinear cell that has an inside corner).
void fillBoundary(ResampleGrid& g, int threads) {
  const int nx = g.size[0], ny = g.size[1], nz = g.size[2];
  std::vector<double> filled(g.values);
  parallelFor(size_t(ny) * nz, threads, [&](size_t row) {
    const int j = int(row % ny), k = int(row / ny);
    for (int i = 0; i < nx; ++i) {
      const size_t v = g.index(i, j, k);
      if (g.inside[v]) continue;
      double sum = 0.0;
      int count = 0;
      for (int c = std::max(k - 1, 0); c <= std::min(k + 1, nz - 1); ++c)
        for (int b = std::max(j - 1, 0); b <= std::min(j + 1, ny - 1); ++b)
          for (int a = std::max(i - 1, 0); a <= std::min(i + 1, nx - 1); ++a) {
            const size_t n = g.index(a, b, c);
            if (g.inside[n]) {
              sum += g.values[n];
              ++count;
            }
          }
      filled[v] = count > 0 ? sum / count : 0.0;
    }
  });
  g.values.swap(filled);
}

}  // namespace

Result<ResampleGrid> buildResampleGrid(const Model& model, const ScalarFieldRef& field,
                                       const ResampleOptions& options, ResampleReport* report) {
  const auto start = std::chrono::steady_clock::now();
  if (options.samples < 2 || options.samples > 4096)
    return Error{"resample grid: expected 2..4096 samples on the longest axis, found " +
                 std::to_string(options.samples)};
  if (model.elements.empty()) return Error{"resample grid: model '" + model.name + "' has no elements"};
  const Box3 box = model.bounds();
  const Eigen::Vector3d extent = box.hi - box.lo;
  const double longest = extent.maxCoeff();
  if (!(longest > 0.0) || !std::isfinite(longest))
    return Error{"resample grid: model '" + model.name + "' has an empty bounding box"};

  ResampleGrid g;
  g.spacing = longest / (options.samples - 1);
  g.origin = box.lo;
  for (int a = 0; a < 3; ++a) {
    // The smallest count whose span covers the extent (a relative 1e-9 absorbs rounding).
    const int n = int(std::ceil(extent[a] / g.spacing - 1e-9)) + 1;
    g.size[a] = std::max(n, 2);
  }
  g.size[std::distance(extent.data(), std::max_element(extent.data(), extent.data() + 3))] =
      options.samples;
  g.values.assign(g.voxelCount(), 0.0);
  g.inside.assign(g.voxelCount(), 0);
  g.modelHash = modelGeometryHashString(model);
  g.field = field.label;
  g.fieldHash = fieldValuesHashString(model, field);
  g.generator = options.generator;
  g.created = isoTimestampUtc();

  const std::vector<Box3> boxes = elementBoxes(model, 1e-9);
  const Bvh bvh(boxes);
  const int nx = g.size[0], ny = g.size[1], nz = g.size[2];
  ProgressBar progress("resample " + std::to_string(nx) + "x" + std::to_string(ny) + "x" +
                           std::to_string(nz),
                       size_t(nz), options.progress);
  std::vector<std::atomic<int>> rowsLeft(nz);
  for (auto& r : rowsLeft) r = ny;
  std::atomic<size_t> undefined{0};
  parallelFor(size_t(ny) * nz, options.threads, [&](size_t row) {
    const int j = int(row % ny), k = int(row / ny);
    PointLocation previous;
    bool havePrevious = false;
    size_t rowUndefined = 0;
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3d x = g.position(i, j, k);
      const std::optional<PointLocation> loc =
          locatePoint(model, bvh, x, havePrevious ? &previous : nullptr, options.newton);
      havePrevious = loc.has_value();
      if (!loc) continue;
      previous = *loc;
      double value = 0.0;
      if (!evaluateScalar(model, field, loc->element, loc->xi, value)) {
        ++rowUndefined;
        continue;
      }
      const size_t v = g.index(i, j, k);
      g.values[v] = value;
      g.inside[v] = 1;
    }
    undefined += rowUndefined;
    if (--rowsLeft[k] == 0) progress.advance();
  });
  progress.finish();

  size_t insideCount = 0;
  g.valueMin = 1e300;
  g.valueMax = -1e300;
  for (size_t v = 0; v < g.voxelCount(); ++v)
    if (g.inside[v]) {
      ++insideCount;
      g.valueMin = std::min(g.valueMin, g.values[v]);
      g.valueMax = std::max(g.valueMax, g.values[v]);
    }
  if (insideCount == 0) g.valueMin = g.valueMax = 0.0;
  fillBoundary(g, options.threads);
  if (report) {
    report->voxels = g.voxelCount();
    report->insideVoxels = insideCount;
    report->undefinedVoxels = undefined;
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return g;
}

}  // namespace xiray
