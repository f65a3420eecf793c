// HDF5 plumbing shared by the proxy-cache and resample-grid files (formats/hdf5_util.h): the
// error-stack switch, the attribute writers, the fixed-length string reader and a dataset's
// shape. Neighbours: formats/hdf5_integrity.cpp (the per-dataset CRC-32), formats/hdf5_probe.cpp
// (what an .h5 file is before any reader runs).
#include "formats/hdf5_util.h"

#include <algorithm>
#include <cstring>

namespace xiray::hdf5 {

void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Result<Handle> openReadOnly(const std::filesystem::path& path) {
  quiet();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{"file not found"};
  Handle file(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid())
    return Error{"cannot be opened as HDF5 (not an HDF5 file, or truncated or corrupted)"};
  return file;
}

bool writeStringAttr(hid_t loc, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<size_t>(value.size(), 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) return false;
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  return H5Awrite(attr.get(), type.get(), padded.data()) >= 0;
}

bool writeNumberAttr(hid_t loc, const char* name, hid_t fileType, hid_t memType, hsize_t count,
                     const void* data) {
  Handle space(count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr),
               H5Sclose);
  Handle attr(H5Acreate2(loc, name, fileType, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return attr.valid() && H5Awrite(attr.get(), memType, data) >= 0;
}

bool readFixedStringAttr(hid_t attr, hid_t type, std::string& value) {
  const size_t size = H5Tget_size(type);
  value.assign(size, '\0');
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), size);
  H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
  if (H5Aread(attr, mem.get(), value.data()) < 0) return false;
  value.resize(std::strlen(value.c_str()));
  return true;
}

std::vector<hsize_t> datasetDims(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(std::max(rank, 0));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

}  // namespace xiray::hdf5
