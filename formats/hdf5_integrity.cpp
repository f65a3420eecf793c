#include "formats/hdf5_integrity.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstdio>
#include <limits>

namespace xiray {

// The checksums are defined over little-endian values; the readers and writers compute them
// over native buffers.
static_assert(std::endian::native == std::endian::little,
              "formats/hdf5_integrity.h: the dataset checksums assume a little-endian host");

namespace {

std::string hex(uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

}  // namespace

uint32_t checksumBytes(const void* data, size_t bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*>(data);
  // crc32 takes 32-bit lengths; feed larger buffers in pieces.
  constexpr size_t piece = size_t{1} << 30;
  while (bytes > 0) {
    const size_t n = std::min(bytes, piece);
    crc = crc32(crc, p, static_cast<uInt>(n));
    p += n;
    bytes -= n;
  }
  return static_cast<uint32_t>(crc);
}

uint32_t combineChecksums(uint32_t first, uint32_t second, uint64_t secondBytes) {
  XIRAY_CHECK(secondBytes <= static_cast<uint64_t>(std::numeric_limits<z_off_t>::max()));
  return static_cast<uint32_t>(crc32_combine(first, second, static_cast<z_off_t>(secondBytes)));
}

bool writeDatasetChecksum(hid_t dataset, uint32_t crc) {
  const hid_t space = H5Screate(H5S_SCALAR);
  if (space < 0) return false;
  const hid_t attr = H5Acreate2(dataset, kDatasetChecksumAttribute, H5T_STD_U32LE, space,
                                H5P_DEFAULT, H5P_DEFAULT);
  const bool ok = attr >= 0 && H5Awrite(attr, H5T_NATIVE_UINT32, &crc) >= 0;
  if (attr >= 0) H5Aclose(attr);
  H5Sclose(space);
  return ok;
}

Result<ChecksumState> checkDatasetChecksum(hid_t dataset, const std::string& name,
                                           const void* data, size_t bytes,
                                           const std::string& rebuild) {
  const htri_t exists = H5Aexists(dataset, kDatasetChecksumAttribute);
  if (exists == 0) return ChecksumState::Missing;
  const std::string attrName = "attribute " + name + "/" + kDatasetChecksumAttribute;
  if (exists < 0) return Error{attrName + " cannot be read: the file is damaged; " + rebuild};
  const hid_t attr = H5Aopen(dataset, kDatasetChecksumAttribute, H5P_DEFAULT);
  if (attr < 0) return Error{attrName + " cannot be opened: the file is damaged; " + rebuild};
  uint32_t stored = 0;
  const hid_t space = H5Aget_space(attr), type = H5Aget_type(attr);
  const bool shapeOk = space >= 0 && H5Sget_simple_extent_npoints(space) == 1 && type >= 0 &&
                       H5Tget_class(type) == H5T_INTEGER;
  const bool readOk = shapeOk && H5Aread(attr, H5T_NATIVE_UINT32, &stored) >= 0;
  if (type >= 0) H5Tclose(type);
  if (space >= 0) H5Sclose(space);
  H5Aclose(attr);
  if (!shapeOk)
    return Error{attrName + ": expected one unsigned integer; the file is damaged; " + rebuild};
  if (!readOk) return Error{attrName + " cannot be read: the file is damaged; " + rebuild};
  const uint32_t computed = checksumBytes(data, bytes);
  if (stored != computed)
    return Error{"dataset " + name + " fails its checksum (stored crc32 " + hex(stored) +
                 ", computed " + hex(computed) + "): the file is damaged; " + rebuild};
  return ChecksumState::Verified;
}

Status ChecksumTally::check(hid_t dataset, const std::string& name, const void* data,
                           size_t bytes) {
  auto state = checkDatasetChecksum(dataset, name, data, bytes, rebuild_);
  if (!state) return Error{state.error()};
  if (*state == ChecksumState::Verified) {
    ++verified_;
  } else if (unverified_++ == 0) {
    firstUnverified_ = name;
  }
  return Ok{};
}

Status ChecksumTally::requireConsistent() const {
  if (verified_ > 0 && unverified_ > 0)
    return Error{"dataset " + firstUnverified_ + " has no crc32 attribute, while " +
                 std::to_string(verified_) + " other dataset(s) have one: the file is damaged; " +
                 rebuild_};
  return Ok{};
}

std::string hdf5ErrorMessage() {
  const hid_t stack = H5Eget_current_stack();
  if (stack < 0) return {};
  std::string message;
  H5Ewalk2(
      stack, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
        if (n == 0 && e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &message);
  H5Eclose_stack(stack);
  return message;
}

std::string unreadableDataset(const std::string& name, const std::string& rebuild) {
  const std::string why = hdf5ErrorMessage();
  return "dataset " + name + " cannot be read (HDF5: " + (why.empty() ? "read failed" : why) +
         "): the file is damaged (a damaged compressed chunk does not inflate) or truncated; " +
         rebuild;
}

}  // namespace xiray
