#pragma once
/// Integrity of xiray's HDF5 files (the proxy cache, formats/proxy_cache.h, and the resample
/// grid, formats/resample_grid_io.h; docs/formats.md "Checksums"):
///
/// - Every dataset carries a scalar uint32 attribute `crc32`: the CRC-32 (zlib's crc32, the
///   polynomial of gzip and PNG) of the dataset's values in row-major order, each value in the
///   dataset's little-endian file type, so independent of chunking, compression and of how
///   the writer split its writes (the MPI writer combines per-rank CRCs with crc32_combine).
///   The reader computes it over the values it read and refuses a mismatch; a dataset without
///   the attribute (a file written before checksums) is read as "not verified".
///
/// Internal to formats/ (it includes hdf5.h); the tests use it too.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "core/result.h"

namespace xiray {

inline constexpr const char* kDatasetChecksumAttribute = "crc32";

/// CRC-32 of `bytes` bytes (zlib crc32, any length).
uint32_t checksumBytes(const void* data, size_t bytes);

/// The CRC-32 of A followed by B from crc(A), crc(B) and B's length (zlib crc32_combine).
uint32_t combineChecksums(uint32_t first, uint32_t second, uint64_t secondBytes);

/// Writes the `crc32` attribute of an open dataset (collective in a parallel file: every rank
/// passes the same value).
bool writeDatasetChecksum(hid_t dataset, uint32_t crc);

/// What checkDatasetChecksum found.
enum class ChecksumState {
  Verified,  ///< the stored CRC-32 equals the one of the values read
  Missing,   ///< no `crc32` attribute (written before checksums): not verified
};

/// Compares the `crc32` attribute of `dataset` (called `name`, e.g. "/proxies/cluster") with
/// the CRC-32 of the `bytes` bytes at `data`, the values just read in the dataset's
/// little-endian memory type. A mismatch (or an unreadable attribute) is an Error whose text
/// (without the file's name, which the caller prefixes) names the dataset, the stored and the
/// computed CRC and ends with `rebuild` (e.g. "rebuild it with xiray-precompute").
Result<ChecksumState> checkDatasetChecksum(hid_t dataset, const std::string& name,
                                           const void* data, size_t bytes,
                                           const std::string& rebuild);

/// The checksums of one file's datasets as its reader meets them: check() verifies each
/// dataset just read (checkDatasetChecksum) and counts it, requireConsistent() refuses a file
/// that has checksums on some datasets but not on others.
class ChecksumTally {
 public:
  /// `rebuild` ends every refusal, e.g. "rebuild it with xiray-precompute".
  explicit ChecksumTally(std::string rebuild) : rebuild_(std::move(rebuild)) {}
  Status check(hid_t dataset, const std::string& name, const void* data, size_t bytes);
  /// A file written with checksums has them on every dataset: one without it among others
  /// with it is damage (a flipped byte in its attribute's header), not an older file. The
  /// error text is without the file's name, which the caller prefixes.
  Status requireConsistent() const;
  /// No dataset met so far lacked its checksum.
  bool allVerified() const { return unverified_ == 0; }
  const std::string& rebuild() const { return rebuild_; }

 private:
  std::string rebuild_;
  int verified_ = 0;    ///< datasets whose checksum matched
  int unverified_ = 0;  ///< datasets without a checksum (written before checksums)
  std::string firstUnverified_;
};

/// The innermost (most specific) message of the current HDF5 error stack, e.g. "truncated
/// file: eof = 96, …" or "filter returned failure during read"; "" when there is none. Call it
/// right after the failing HDF5 call.
std::string hdf5ErrorMessage();

/// The tail of a refusal of a dataset that HDF5 cannot read (the caller prefixes the file):
/// "dataset NAME cannot be read (HDF5: MESSAGE): the file is damaged (…); REBUILD".
std::string unreadableDataset(const std::string& name, const std::string& rebuild);

}  // namespace xiray
