#pragma once
/// The resampling grid of the `resample` mode (docs/design.md §9) and its HDF5 file (version 1, the
/// conventions of the proxy cache, docs/design.md §8):
///
///   /              attrs format="xiray.resamplegrid", version=1, model_hash (core/model_hash.h),
///                  field (the field specification sampled), field_hash (its values,
///                  core/model_hash.h; optional, absent in older files), generator, created
///                  (ISO 8601)
///   /params        attrs size [3] int32 (n_x, n_y, n_z), origin [3] float64, spacing float64,
///                  value_range [2] float64 (over the inside voxels)
///   /grid/values   [n_z, n_y, n_x] float64, shuffle + deflate, one z-slice per chunk
///   /grid/inside   [n_z, n_y, n_x] uint8 (1 = the voxel centre lies in an element)
///
/// Every dataset carries a uint32 attribute crc32 (formats/hdf5_integrity.h), verified at load.
///
/// Written atomically (formats/atomic_file.h). The reader checks format, major version, model
/// hash, shapes and types; a refusal names the file, the attribute or dataset, the expected and
/// the found value.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/element.h"
#include "core/result.h"

namespace xiray {

inline constexpr const char* kResampleGridFormat = "xiray.resamplegrid";
inline constexpr int kResampleGridVersion = 1;

/// A world-space grid of field samples with cubic voxels of edge `spacing` (world units).
/// Sample (i, j, k) lies at origin + spacing·(i, j, k) (vertex-centred: the samples span the
/// box [origin, origin + spacing·(size − 1)]); arrays are indexed (k·n_y + j)·n_x + i.
/// values[] holds the field where inside[] = 1; an outside voxel next to an inside one (26
/// neighbours) holds the mean of those neighbours, so trilinear filtering near the boundary is
/// not pulled toward an arbitrary fill value; other outside voxels hold 0.
struct ResampleGrid {
  std::array<int, 3> size{0, 0, 0};
  Eigen::Vector3d origin{0, 0, 0};
  double spacing = 0.0;
  std::vector<double> values;
  std::vector<uint8_t> inside;
  double valueMin = 0.0, valueMax = 0.0;  ///< over the inside voxels
  std::string modelHash;                  ///< core/model_hash.h text form
  std::string field;                      ///< field specification (core/field.h)
  /// core/model_hash.h fieldValuesHash text form of the values sampled; empty in files written
  /// before it was stored, whose values cannot be checked against a model's.
  std::string fieldHash;
  std::string generator, created;

  size_t voxelCount() const { return size_t(size[0]) * size[1] * size[2]; }
  size_t index(int i, int j, int k) const { return (size_t(k) * size[1] + j) * size[0] + i; }
  Eigen::Vector3d position(int i, int j, int k) const {
    return origin + spacing * Eigen::Vector3d(i, j, k);
  }
  /// The box the samples span.
  Box3 box() const;
  /// Sizes positive, spacing positive and finite, arrays of voxelCount().
  bool consistent() const;
};

/// Writes `grid` to `path` atomically (temporary file beside it, then rename).
Status writeResampleGrid(const std::filesystem::path& path, const ResampleGrid& grid);

/// Reads and validates a grid file. With a non-empty `expectedModelHash` a grid of other
/// geometry is refused. Every dataset's crc32 checksum is verified (formats/hdf5_integrity.h);
/// a mismatch is refused with the dataset named. A file written before checksums is read
/// unverified: `verified`, when given, says whether the checksums were there and matched.
Result<ResampleGrid> readResampleGrid(const std::filesystem::path& path,
                                      const std::string& expectedModelHash = {},
                                      bool* verified = nullptr);

/// Whether `path` is an HDF5 file whose root attribute format is "xiray.resamplegrid".
bool isResampleGridFile(const std::filesystem::path& path);

}  // namespace xiray
