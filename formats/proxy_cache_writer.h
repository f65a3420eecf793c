#pragma once
/// The proxy-cache writing that the serial writer (writeProxyCache, formats/proxy_cache.h) and
/// the MPI one (writeProxyCacheParallel, formats/proxy_cache_mpi.h) share: where one writer's
/// part lies in the whole file, and the writing of the attributes, groups and datasets of
/// docs/design.md §8 into an open file. Code in formats/proxy_cache_writer.cpp; the parallel
/// writer in formats/proxy_cache_mpi.cpp, the reader in formats/proxy_cache_reader.cpp.
///
/// Internal to formats/ (it includes hdf5.h).

#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <string>

#include "core/proxy.h"

namespace xiray {

/// Where one writer's part of a cache lies: `table` holds element rows [firstRow, firstRow +
/// table.elementCount) of totalRows and centroids [firstCentroid, firstCentroid +
/// table.clusterCount()) of totalCentroids. A serial write holds all of both.
struct ProxyCachePart {
  hsize_t firstRow = 0, totalRows = 0;
  hsize_t firstCentroid = 0, totalCentroids = 0;
  hid_t transfer = H5P_DEFAULT;  ///< dataset transfer properties (collective MPI-IO when parallel)
  /// The CRC-32 of a whole dataset from this writer's part of it: its CRC, its byte count and
  /// its first row (formats/hdf5_integrity.h). Collective in a parallel write; empty (the part
  /// is the whole) in a serial one.
  std::function<uint32_t(uint32_t crc, uint64_t bytes, hsize_t first)> wholeChecksum;
};

/// Writes the attributes, groups and datasets of docs/design.md §8 into an open file; returns the
/// name of what could not be written, or an empty string. Every rank of a parallel write calls
/// it with the same header and totals.
std::string writeProxyCacheContents(hid_t file, const ProxyTable& table,
                                    const ProxyCachePart& part);

}  // namespace xiray
