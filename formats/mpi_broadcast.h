#pragma once
/// Broadcasting a string over an MPI communicator, for the MPI build's two users: the parallel
/// proxy-cache writer (formats/proxy_cache_mpi.cpp) and the distributed precompute
/// (precompute/mpi_precompute.cpp). Only in the -DXIRAY_MPI=ON build (docs/distributed.md).

#include <cstdint>
#include <string>

#include <mpi.h>

namespace xiray {

/// Collective: every rank's `text` becomes `root`'s.
inline void broadcastString(MPI_Comm comm, std::string& text, int root) {
  uint64_t size = text.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, root, comm);
  text.resize(size);
  if (size > 0) MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, root, comm);
}

}  // namespace xiray
