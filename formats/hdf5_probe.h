#pragma once
/// What an .h5 file is before any reader runs (docs/formats.md "Checksums"): an empty,
/// truncated or foreign file is told from an xiray HDF5 file (proxy cache, resample grid), so
/// that xiray-inspect can say why an .h5 file cannot be read. No HDF5 header is needed here.

#include <filesystem>
#include <string>

namespace xiray {

/// What an HDF5 file is, as far as it can be opened.
struct Hdf5Probe {
  bool readable = false;  ///< HDF5 opens it
  std::string format;     ///< the root attribute `format` ("" when absent or unreadable)
  /// When not readable: why, e.g. "file is empty", "not an HDF5 file (no signature)",
  /// "truncated or damaged: HDF5 cannot open it (truncated file: eof = 96, ...)".
  std::string problem;
};

/// Whether the file holds the HDF5 signature (at offset 0, 512, 1024, …; H5Fis_hdf5).
bool hasHdf5Signature(const std::filesystem::path& path);

/// Looks at the file's HDF5 signature, opens it and reads the root `format` attribute.
Hdf5Probe probeHdf5File(const std::filesystem::path& path);

}  // namespace xiray
