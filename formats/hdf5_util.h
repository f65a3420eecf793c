#pragma once
/// HDF5 plumbing shared by xiray's HDF5 writers and readers (the proxy cache,
/// formats/proxy_cache_writer.cpp and proxy_cache_reader.cpp, and the resample grid,
/// formats/resample_grid_io.cpp): an owning identifier, silencing HDF5's error stack, writing
/// string and numeric attributes, reading a fixed-length string attribute and a dataset's
/// shape. What the files mean is in those files; their integrity (CRC-32 per dataset) in
/// formats/hdf5_integrity.h.
///
/// Internal to formats/ (it includes hdf5.h).

#include <hdf5.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/result.h"

namespace xiray::hdf5 {

/// Owns an HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// Turns off HDF5's printing of its error stack: the readers and writers report failures
/// themselves.
void quiet();

/// Opens an existing file read-only (quiet() first). The error, for the caller to prefix with
/// the path: "file not found" (no regular file there) or "cannot be opened as HDF5 (...)".
Result<Handle> openReadOnly(const std::filesystem::path& path);

/// Writes a fixed-length, null-padded string attribute (an empty string as one NUL).
bool writeStringAttr(hid_t loc, const char* name, const std::string& value);

/// Writes a scalar (count 0) or 1-D (count > 0) numeric attribute of `fileType` from `data` in
/// `memType`.
bool writeNumberAttr(hid_t loc, const char* name, hid_t fileType, hid_t memType, hsize_t count,
                     const void* data);

/// Reads an open fixed-length string attribute of file type `type` into `value`, up to its
/// first NUL; false when HDF5 cannot read it.
bool readFixedStringAttr(hid_t attr, hid_t type, std::string& value);

/// The dimensions of a dataset's dataspace (empty for a scalar or an unreadable one).
std::vector<hsize_t> datasetDims(hid_t dataset);

}  // namespace xiray::hdf5
