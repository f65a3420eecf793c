// Reading and writing the resample grid file (formats/resample_grid_io.h, "xiray.resamplegrid"):
// the volume datasets with their CRC-32s, the checked attribute reads. Neighbours:
// formats/resample_grid_build.cpp (building a grid from a model), formats/hdf5_util.h (the
// HDF5 handle and attribute writers shared with the proxy cache).
#include "formats/resample_grid_io.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/hdf5_integrity.h"
#include "formats/hdf5_probe.h"
#include "formats/hdf5_util.h"

namespace xiray {

namespace {

using hdf5::Handle;

bool writeVolume(hid_t loc, const char* name, hid_t fileType, hid_t memType,
                 const std::array<int, 3>& size, const void* data) {
  const hsize_t dims[3] = {hsize_t(size[2]), hsize_t(size[1]), hsize_t(size[0])};
  const hsize_t chunk[3] = {1, dims[1], dims[2]};
  Handle space(H5Screate_simple(3, dims, nullptr), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl.get(), 3, chunk);
  H5Pset_shuffle(dcpl.get());
  H5Pset_deflate(dcpl.get(), 4);
  Handle set(H5Dcreate2(loc, name, fileType, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
             H5Dclose);
  const size_t bytes = size_t(dims[0]) * dims[1] * dims[2] * H5Tget_size(memType);
  return set.valid() && H5Dwrite(set.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0 &&
         writeDatasetChecksum(set.get(), checksumBytes(data, bytes));
}

struct Reader {
  explicit Reader(std::filesystem::path p) : path(std::move(p)) {}

  std::filesystem::path path;

  Error fail(const std::string& what) const {
    return Error{"resample grid '" + path.string() + "': " + what};
  }

  Result<std::string> stringAttr(hid_t loc, const std::string& full, const char* name) const {
    if (H5Aexists(loc, name) <= 0) return fail("attribute " + full + " missing");
    Handle attr(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
    Handle type(H5Aget_type(attr.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0)
      return fail("attribute " + full + ": expected a fixed-length string");
    std::string value;
    if (!hdf5::readFixedStringAttr(attr.get(), type.get(), value))
      return fail("attribute " + full + ": unreadable");
    return value;
  }

  /// A numeric attribute of exactly `count` values (1 for a scalar).
  template <typename T>
  Status numberAttr(hid_t loc, const std::string& full, const char* name, hid_t memType,
                    size_t count, T* out) const {
    if (H5Aexists(loc, name) <= 0) return fail("attribute " + full + " missing");
    Handle attr(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
    Handle space(H5Aget_space(attr.get()), H5Sclose);
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    if (n != hssize_t(count))
      return fail("attribute " + full + ": expected " + std::to_string(count) +
                  " value(s), found " + std::to_string(n));
    Handle type(H5Aget_type(attr.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT)
      return fail("attribute " + full + ": expected a number");
    if (H5Aread(attr.get(), memType, out) < 0) return fail("attribute " + full + ": unreadable");
    return Ok{};
  }

  /// Reads /grid/`name` of `size` in `memType` and verifies its checksum.
  Status volume(hid_t file, const char* name, const std::array<int, 3>& size, hid_t memType,
                H5T_class_t expectedClass, void* out) {
    const std::string full = std::string("/grid/") + name;
    if (H5Lexists(file, "grid", H5P_DEFAULT) <= 0 ||
        H5Lexists(file, full.c_str(), H5P_DEFAULT) <= 0)
      return fail("dataset " + full + " missing");
    Handle set(H5Dopen2(file, full.c_str(), H5P_DEFAULT), H5Dclose);
    if (!set.valid()) return fail("dataset " + full + " cannot be opened");
    Handle space(H5Dget_space(set.get()), H5Sclose);
    hsize_t dims[3] = {0, 0, 0};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank == 3) H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    const auto shape = [](hsize_t a, hsize_t b, hsize_t c) {
      return "[" + std::to_string(a) + "," + std::to_string(b) + "," + std::to_string(c) + "]";
    };
    if (rank != 3 || dims[0] != hsize_t(size[2]) || dims[1] != hsize_t(size[1]) ||
        dims[2] != hsize_t(size[0]))
      return fail("dataset " + full + ": expected shape " + shape(size[2], size[1], size[0]) +
                  " (/params/size), found " +
                  (rank == 3 ? shape(dims[0], dims[1], dims[2])
                             : "rank " + std::to_string(rank)));
    Handle type(H5Dget_type(set.get()), H5Tclose);
    if (H5Tget_class(type.get()) != expectedClass)
      return fail("dataset " + full + ": expected " +
                  (expectedClass == H5T_FLOAT ? "floating-point" : "integer") + " values");
    if (H5Dread(set.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
      return fail(unreadableDataset(full, checksums.rebuild()));
    const size_t bytes = size_t(dims[0]) * dims[1] * dims[2] * H5Tget_size(memType);
    if (Status s = checksums.check(set.get(), full, out, bytes); !s) return fail(s.error());
    return Ok{};
  }

  Status requireConsistentChecksums() const {
    if (Status s = checksums.requireConsistent(); !s) return fail(s.error());
    return Ok{};
  }

  ChecksumTally checksums{"rebuild it with xiray-precompute --resample"};
};

}  // namespace

Box3 ResampleGrid::box() const {
  Box3 b;
  b.extend(origin);
  b.extend(position(size[0] - 1, size[1] - 1, size[2] - 1));
  return b;
}

bool ResampleGrid::consistent() const {
  return size[0] >= 2 && size[1] >= 2 && size[2] >= 2 && std::isfinite(spacing) &&
         spacing > 0.0 && origin.allFinite() && values.size() == voxelCount() &&
         inside.size() == voxelCount();
}

Status writeResampleGrid(const std::filesystem::path& path, const ResampleGrid& grid) {
  XIRAY_CHECK(grid.consistent());
  hdf5::quiet();
  AtomicFile atomic(path);
  const std::string tmp = atomic.temporaryPath().string();
  auto failed = [&](const std::string& what) {
    return Error{"resample grid '" + path.string() + "': cannot write " + what +
                 " (temporary '" + tmp + "')"};
  };
  {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) return failed("file");
    const hid_t f = file.get();
    const int32_t version = kResampleGridVersion;
    if (!hdf5::writeStringAttr(f, "format", kResampleGridFormat) ||
        !hdf5::writeNumberAttr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT32, 0, &version) ||
        !hdf5::writeStringAttr(f, "model_hash", grid.modelHash) ||
        !hdf5::writeStringAttr(f, "field", grid.field) ||
        (!grid.fieldHash.empty() && !hdf5::writeStringAttr(f, "field_hash", grid.fieldHash)) ||
        !hdf5::writeStringAttr(f, "generator", grid.generator) ||
        !hdf5::writeStringAttr(f, "created", grid.created))
      return failed("root attributes");
    {
      Handle params(H5Gcreate2(f, "params", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      const int32_t size[3] = {grid.size[0], grid.size[1], grid.size[2]};
      const double origin[3] = {grid.origin[0], grid.origin[1], grid.origin[2]};
      const double range[2] = {grid.valueMin, grid.valueMax};
      const hid_t g = params.get();
      if (!params.valid() ||
          !hdf5::writeNumberAttr(g, "size", H5T_STD_I32LE, H5T_NATIVE_INT32, 3, size) ||
          !hdf5::writeNumberAttr(g, "origin", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, origin) ||
          !hdf5::writeNumberAttr(g, "spacing", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 0, &grid.spacing) ||
          !hdf5::writeNumberAttr(g, "value_range", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, range))
        return failed("/params");
    }
    {
      Handle g(H5Gcreate2(f, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!g.valid() ||
          !writeVolume(g.get(), "values", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, grid.size,
                       grid.values.data()) ||
          !writeVolume(g.get(), "inside", H5T_STD_U8LE, H5T_NATIVE_UINT8, grid.size,
                       grid.inside.data()))
        return failed("/grid");
    }
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) return failed("file (flush)");
  }
  return atomic.commit();
}

Result<ResampleGrid> readResampleGrid(const std::filesystem::path& path,
                                      const std::string& expectedModelHash, bool* verified) {
  Reader rd{path};
  Result<Handle> file = hdf5::openReadOnly(path);
  if (!file) return rd.fail(file.error());
  const hid_t f = file->get();

  ResampleGrid g;
  Result<std::string> format = rd.stringAttr(f, "/format", "format");
  if (!format) return Error{format.error()};
  if (*format != kResampleGridFormat)
    return rd.fail("attribute /format: expected \"" + std::string(kResampleGridFormat) +
                   "\", found \"" + *format + "\"");
  int32_t version = 0;
  if (Status s = rd.numberAttr(f, "/version", "version", H5T_NATIVE_INT32, 1, &version); !s)
    return Error{s.error()};
  if (version != kResampleGridVersion)
    return rd.fail("attribute /version: expected " + std::to_string(kResampleGridVersion) +
                   ", found " + std::to_string(version));
  Result<std::string> hash = rd.stringAttr(f, "/model_hash", "model_hash");
  if (!hash) return Error{hash.error()};
  if (!expectedModelHash.empty() && *hash != expectedModelHash)
    return rd.fail("attribute /model_hash: expected \"" + expectedModelHash +
                   "\" (the model's geometry), found \"" + *hash +
                   "\": the grid belongs to other geometry");
  g.modelHash = *hash;
  if (H5Aexists(f, "field_hash") > 0) {
    Result<std::string> fieldHash = rd.stringAttr(f, "/field_hash", "field_hash");
    if (!fieldHash) return Error{fieldHash.error()};
    g.fieldHash = *fieldHash;
  }
  for (auto [name, member] : {std::pair{"field", &ResampleGrid::field},
                              std::pair{"generator", &ResampleGrid::generator},
                              std::pair{"created", &ResampleGrid::created}}) {
    Result<std::string> s = rd.stringAttr(f, std::string("/") + name, name);
    if (!s) return Error{s.error()};
    g.*member = *s;
  }

  if (H5Lexists(f, "params", H5P_DEFAULT) <= 0) return rd.fail("group /params missing");
  Handle params(H5Gopen2(f, "params", H5P_DEFAULT), H5Gclose);
  int32_t size[3] = {0, 0, 0};
  double origin[3] = {0, 0, 0}, range[2] = {0, 0};
  for (Status s : {rd.numberAttr(params.get(), "/params/size", "size", H5T_NATIVE_INT32, 3, size),
                   rd.numberAttr(params.get(), "/params/origin", "origin", H5T_NATIVE_DOUBLE, 3,
                                 origin),
                   rd.numberAttr(params.get(), "/params/spacing", "spacing", H5T_NATIVE_DOUBLE, 1,
                                 &g.spacing),
                   rd.numberAttr(params.get(), "/params/value_range", "value_range",
                                 H5T_NATIVE_DOUBLE, 2, range)})
    if (!s) return Error{s.error()};
  for (int a = 0; a < 3; ++a)
    if (size[a] < 2 || size[a] > 65536)
      return rd.fail("attribute /params/size: expected 2..65536 per axis, found " +
                     std::to_string(size[a]) + " on axis " + std::to_string(a));
  if (!(std::isfinite(g.spacing) && g.spacing > 0.0))
    return rd.fail("attribute /params/spacing: expected a positive finite world length, found " +
                   std::to_string(g.spacing));
  g.size = {size[0], size[1], size[2]};
  g.origin = {origin[0], origin[1], origin[2]};
  if (!g.origin.allFinite()) return rd.fail("attribute /params/origin: expected finite values");
  g.valueMin = range[0];
  g.valueMax = range[1];
  g.values.resize(g.voxelCount());
  g.inside.resize(g.voxelCount());
  if (Status s = rd.volume(f, "values", g.size, H5T_NATIVE_DOUBLE, H5T_FLOAT, g.values.data()); !s)
    return Error{s.error()};
  if (Status s = rd.volume(f, "inside", g.size, H5T_NATIVE_UINT8, H5T_INTEGER, g.inside.data());
      !s)
    return Error{s.error()};
  for (size_t i = 0; i < g.inside.size(); ++i)
    if (g.inside[i] > 1)
      return rd.fail("dataset /grid/inside: expected 0 or 1, found " +
                     std::to_string(g.inside[i]) + " at voxel " + std::to_string(i));
  if (Status s = rd.requireConsistentChecksums(); !s) return Error{s.error()};
  if (verified) *verified = rd.checksums.allVerified();
  return g;
}

bool isResampleGridFile(const std::filesystem::path& path) {
  const Hdf5Probe probe = probeHdf5File(path);
  return probe.readable && probe.format == kResampleGridFormat;
}

}  // namespace xiray
