#pragma once
/// The proxy cache file (docs/design.md §8; version 4, docs/formats.md), HDF5:
///
///   /                     attrs format="xiray.proxycache", version=4, model_hash, generator,
///                         created (ISO 8601)
///   /params               attrs face_points k, control_points C, clusters K, tolerance, steps M
///   /elements/degenerate  [E,6] uint8
///   /elements/affine      [E] uint8
///   /elements/baseline    [E] uint8 (core/proxy.h ProxyBaseline; version 2)
///   /elements/baseline_matrix  [E,3,3] float64 (M of the coordinate baseline; version 2)
///   /elements/stations    [E] uint8 (run-time stations per segment, 2..8; version 4)
///   /proxies/cluster      [E,P,P] uint16 (K ≤ 65535) or uint32; all ones = invalid; chunked
///                         one element per chunk, shuffle + deflate
///   /proxies/centroids    [K,C−2,3] float32
///   /stats/{fit_error,cluster_error,invalid_fraction,seconds}  [E] float64
///
/// Written atomically (formats/atomic_file.h). The reader checks format, major version, model
/// hash, dataset shapes and types, and that every cluster index is < K or the invalid value;
/// a refusal names the file, the attribute or dataset, the expected and the found value.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/proxy.h"
#include "core/result.h"

namespace xiray {

inline constexpr const char* kProxyCacheFormat = "xiray.proxycache";
/// Version 2 adds /elements/baseline [E] uint8 and /elements/baseline_matrix [E,3,3] float64
/// (core/proxy.h ProxyBaseline); version 1 caches are read as all ξ-chord. Version 3 adds the
/// polynomial and spline baselines. Version 4 adds /elements/stations [E] uint8 (the run-time
/// stations per segment, core/proxy.h ProxyStations); older caches are read with
/// kProxyDefaultStations for every element.
inline constexpr int kProxyCacheVersion = 4;

/// Writes `table` to `path` (atomically: temporary file beside it, then rename).
Status writeProxyCache(const std::filesystem::path& path, const ProxyTable& table);

/// Reads and validates a cache. With a non-empty `expectedModelHash` (core/model_hash.h text
/// form) a cache for other geometry is refused.
Result<ProxyTable> readProxyCache(const std::filesystem::path& path,
                                  const std::string& expectedModelHash = {});

/// Whether `path` is an HDF5 file whose root attribute format is "xiray.proxycache".
bool isProxyCacheFile(const std::filesystem::path& path);

/// One dataset's storage, for xiray-inspect's breakdown.
struct ProxyCacheDatasetStorage {
  std::string name;                 ///< "/proxies/cluster"
  std::vector<uint64_t> shape;
  std::string type;                 ///< "uint8", "uint16", "uint32", "float32", "float64"
  uint64_t logicalBytes = 0;        ///< elements × element size
  uint64_t storedBytes = 0;         ///< bytes in the file (after compression)
  bool hasChecksum = false;         ///< carries the crc32 attribute (formats/hdf5_integrity.h)
};

struct ProxyCacheStorage {
  uint64_t fileBytes = 0;
  std::vector<ProxyCacheDatasetStorage> datasets;
};

/// Storage breakdown of every dataset of a cache.
Result<ProxyCacheStorage> proxyCacheStorage(const std::filesystem::path& path);

}  // namespace xiray
