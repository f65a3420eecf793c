// Parallel writing of one proxy cache by the ranks of an MPI communicator
// (writeProxyCacheParallel, formats/proxy_cache_mpi.h): parallel HDF5 (MPI-IO) with collective
// writes, per-rank CRC-32s combined into the serial writer's, and the atomic rename by rank 0.
// Only in the -DXIRAY_MPI=ON build (docs/distributed.md). Neighbours: the contents it writes
// are formats/proxy_cache_writer.{h,cpp}'s (the serial writer's), the reader is
// formats/proxy_cache_reader.cpp.
#include "formats/proxy_cache_mpi.h"

#include <hdf5.h>

#ifndef H5_HAVE_PARALLEL
#error "XIRAY_MPI needs the parallel HDF5 library (libhdf5-openmpi-dev)"
#endif

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/hdf5_integrity.h"
#include "formats/hdf5_util.h"
#include "formats/mpi_broadcast.h"
#include "formats/proxy_cache_writer.h"

namespace xiray {

namespace {

using hdf5::Handle;

/// Collective: the CRC-32 of a dataset whose parts (their CRC, byte count and first row) the
/// ranks hold, combined in row order (crc32_combine), so that it equals the serial writer's.
uint32_t wholeChecksum(MPI_Comm comm, uint32_t crc, uint64_t bytes, hsize_t firstRow) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  const uint64_t mine[3] = {static_cast<uint64_t>(firstRow), bytes, crc};
  std::vector<uint64_t> all(3 * static_cast<size_t>(ranks));
  MPI_Allgather(mine, 3, MPI_UINT64_T, all.data(), 3, MPI_UINT64_T, comm);
  std::vector<int> order(ranks);
  for (int r = 0; r < ranks; ++r) order[r] = r;
  // Empty parts add nothing; the others are disjoint, so their first rows order them.
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return all[3 * a] < all[3 * b]; });
  uint32_t whole = checksumBytes(nullptr, 0);
  for (int r : order)
    whole = combineChecksums(whole, static_cast<uint32_t>(all[3 * r + 2]), all[3 * r + 1]);
  return whole;
}

}  // namespace

Status writeProxyCacheParallel(MPI_Comm comm, const std::filesystem::path& path,
                               const ProxyTable& part, const ProxyCacheSlice& slice) {
  XIRAY_CHECK(part.consistent());
  XIRAY_CHECK(slice.firstElement >= 0 &&
              slice.firstElement + part.elementCount <= slice.totalElements);
  XIRAY_CHECK(slice.firstCentroid + part.clusterCount() <= slice.totalCentroids);
  hdf5::quiet();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  // Rank 0 owns the temporary file (beside the final one) and the rename.
  std::unique_ptr<AtomicFile> atomic;
  std::string tmp;
  if (rank == 0) {
    atomic = std::make_unique<AtomicFile>(path);
    tmp = atomic->temporaryPath().string();
  }
  broadcastString(comm, tmp, 0);
  auto failed = [&](int where, const std::string& what) {
    return Error{"proxy cache '" + path.string() + "': rank " + std::to_string(where) + " of " +
                 std::to_string(ranks) + " cannot write " + what + " (temporary '" + tmp + "')"};
  };

  std::string what;
  {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_mpio(fapl.get(), comm, MPI_INFO_NULL);
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!file.valid()) {
      what = "file";
    } else {
      Handle transfer(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
      // Filtered (deflated) datasets are written collectively only.
      H5Pset_dxpl_mpio(transfer.get(), H5FD_MPIO_COLLECTIVE);
      ProxyCachePart mine;
      mine.firstRow = static_cast<hsize_t>(slice.firstElement);
      mine.totalRows = static_cast<hsize_t>(slice.totalElements);
      mine.firstCentroid = slice.firstCentroid;
      mine.totalCentroids = slice.totalCentroids;
      mine.transfer = transfer.get();
      mine.wholeChecksum = [&](uint32_t crc, uint64_t bytes, hsize_t firstRow) {
        return wholeChecksum(comm, crc, bytes, firstRow);
      };
      what = writeProxyCacheContents(file.get(), part, mine);
    }
  }  // the collective close

  // The first rank that failed names the failure; every rank returns it.
  int failing = what.empty() ? ranks : rank, first = ranks;
  MPI_Allreduce(&failing, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first < ranks) {
    broadcastString(comm, what, first);
    return failed(first, what);
  }
  std::string renamed;
  if (rank == 0)
    if (auto s = atomic->commit(); !s) renamed = s.error();
  broadcastString(comm, renamed, 0);
  if (!renamed.empty()) return Error{"proxy cache '" + path.string() + "': " + renamed};
  return Ok{};
}

}  // namespace xiray
