#pragma once
// Test helpers for xiray's HDF5 files: every dataset's crc32 attribute, and where the raw data
// of every dataset lie in the file (contiguous storage, or each chunk of a chunked dataset).
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace xiray::testing {

/// Byte range of a dataset's raw data (one contiguous block or one stored chunk) in the file.
struct RawRange {
  std::string dataset;  ///< "/proxies/cluster"
  uint64_t offset = 0;  ///< file offset
  uint64_t bytes = 0;   ///< stored bytes (after filters)
  bool chunked = false;
};

namespace detail {

inline std::vector<std::string> datasetNames(hid_t file) {
  struct Visit {
    hid_t file;
    std::vector<std::string> names;
  } visit{file, {}};
  H5Lvisit(
      file, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        auto* v = static_cast<Visit*>(data);
        const hid_t object = H5Oopen(v->file, name, H5P_DEFAULT);
        if (object < 0) return 0;
        if (H5Iget_type(object) == H5I_DATASET) v->names.push_back(std::string("/") + name);
        H5Oclose(object);
        return 0;
      },
      &visit);
  return visit.names;
}

}  // namespace detail

/// The crc32 attribute of every dataset (absent ones are left out); empty when the file does
/// not open.
inline std::map<std::string, uint32_t> datasetChecksums(const std::filesystem::path& path) {
  std::map<std::string, uint32_t> out;
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  for (const std::string& name : detail::datasetNames(f)) {
    const hid_t set = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    if (H5Aexists(set, "crc32") > 0) {
      const hid_t a = H5Aopen(set, "crc32", H5P_DEFAULT);
      uint32_t v = 0;
      if (H5Aread(a, H5T_NATIVE_UINT32, &v) >= 0) out[name] = v;
      H5Aclose(a);
    }
    H5Dclose(set);
  }
  H5Fclose(f);
  return out;
}

/// Every dataset's name.
inline std::vector<std::string> datasetList(const std::filesystem::path& path) {
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return {};
  std::vector<std::string> names = detail::datasetNames(f);
  H5Fclose(f);
  return names;
}

/// Where the raw data of every dataset lie: H5Dget_offset for contiguous datasets,
/// H5Dget_num_chunks / H5Dget_chunk_info for chunked ones (HDF5 1.10.5+). Datasets with no
/// stored data (no values) have no range.
inline std::vector<RawRange> rawDataRanges(const std::filesystem::path& path) {
  std::vector<RawRange> out;
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  for (const std::string& name : detail::datasetNames(f)) {
    const hid_t set = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    const hid_t dcpl = H5Dget_create_plist(set);
    const H5D_layout_t layout = H5Pget_layout(dcpl);
    if (layout == H5D_CONTIGUOUS) {
      const haddr_t at = H5Dget_offset(set);
      const hsize_t bytes = H5Dget_storage_size(set);
      if (at != HADDR_UNDEF && bytes > 0) out.push_back({name, at, bytes, false});
    } else if (layout == H5D_CHUNKED) {
      const hid_t space = H5Dget_space(set);
      hsize_t chunks = 0;
      H5Dget_num_chunks(set, space, &chunks);
      for (hsize_t c = 0; c < chunks; ++c) {
        hsize_t origin[8] = {0};
        unsigned mask = 0;
        haddr_t at = HADDR_UNDEF;
        hsize_t bytes = 0;
        if (H5Dget_chunk_info(set, space, c, origin, &mask, &at, &bytes) >= 0 &&
            at != HADDR_UNDEF && bytes > 0)
          out.push_back({name, at, bytes, true});
      }
      H5Sclose(space);
    }
    H5Pclose(dcpl);
    H5Dclose(set);
  }
  H5Fclose(f);
  return out;
}

}  // namespace xiray::testing
