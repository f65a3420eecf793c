#pragma once
/// Parallel writing of one proxy cache (docs/design.md §8, §12) by the ranks of an MPI
/// communicator, through parallel HDF5 (MPI-IO): every rank writes its contiguous rows of the
/// element datasets and its contiguous part of /proxies/centroids in collective writes. Only in
/// the -DXIRAY_MPI=ON build (docs/distributed.md); the file is the one writeProxyCache writes.

#include <cstdint>
#include <filesystem>

#include <mpi.h>

#include "core/proxy.h"
#include "core/result.h"

namespace xiray {

/// Where one rank's part of the cache lies in the whole.
struct ProxyCacheSlice {
  int firstElement = 0;   ///< the part's element rows are [firstElement, + elementCount)
  int totalElements = 0;  ///< E of the whole model
  uint64_t firstCentroid = 0;   ///< the part's centroids are [firstCentroid, + clusterCount())
  uint64_t totalCentroids = 0;  ///< K of the whole cache
};

/// Collective over `comm`: writes the cache whose rows and centroids each rank holds in `part`
/// (its elementCount rows, its centroids; header and parameters equal on every rank) to
/// `path`, atomically: the ranks write a temporary file beside `path` that rank 0 names, close
/// it collectively, and rank 0 renames it only when every rank wrote its part. Returns the same
/// status on every rank; on failure no file appears at `path` (a rank killed mid-write can
/// leave the temporary file).
Status writeProxyCacheParallel(MPI_Comm comm, const std::filesystem::path& path,
                               const ProxyTable& part, const ProxyCacheSlice& slice);

}  // namespace xiray
