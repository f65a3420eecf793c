#include "formats/hdf5_probe.h"

#include <hdf5.h>

#include "formats/hdf5_integrity.h"

#include <string>

namespace xiray {

bool hasHdf5Signature(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && H5Fis_hdf5(path.string().c_str()) > 0;
}

Hdf5Probe probeHdf5File(const std::filesystem::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Hdf5Probe out;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    out.problem = "file not found";
    return out;
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    out.problem = "not a regular file";
    return out;
  }
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    out.problem = "cannot be read (" + ec.message() + ")";
    return out;
  }
  if (size == 0) {
    out.problem = "file is empty";
    return out;
  }
  const std::string name = path.string();
  if (H5Fis_hdf5(name.c_str()) <= 0) {
    out.problem = "not an HDF5 file (no signature; " + std::to_string(size) + " bytes)";
    return out;
  }
  const hid_t file = H5Fopen(name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    const std::string why = hdf5ErrorMessage();
    out.problem = "truncated or damaged: HDF5 cannot open it (" + std::to_string(size) +
                  " bytes" + (why.empty() ? "" : "; " + why) + ")";
    return out;
  }
  out.readable = true;
  if (H5Aexists(file, "format") > 0) {
    const hid_t attr = H5Aopen(file, "format", H5P_DEFAULT);
    const hid_t type = attr >= 0 ? H5Aget_type(attr) : -1;
    if (type >= 0 && H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0) {
      const size_t n = H5Tget_size(type);
      std::string value(n, '\0');
      const hid_t mem = H5Tcopy(H5T_C_S1);
      H5Tset_size(mem, n);
      H5Tset_strpad(mem, H5T_STR_NULLPAD);
      if (H5Aread(attr, mem, value.data()) >= 0) out.format = value.c_str();
      H5Tclose(mem);
    }
    if (type >= 0) H5Tclose(type);
    if (attr >= 0) H5Aclose(attr);
  }
  H5Fclose(file);
  return out;
}

}  // namespace xiray
