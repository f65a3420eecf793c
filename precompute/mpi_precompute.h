#pragma once
/// The distributed proxy-ray precompute (docs/design.md §12, docs/distributed.md), in the
/// -DXIRAY_MPI=ON build only: the ranks of an MPI communicator each trace a contiguous,
/// cost-balanced range of elements on their threads (precompute/proxy_precompute.h steps),
/// cluster consistently (one K and one set of centroids for the whole model) and write one
/// cache through parallel HDF5 (formats/proxy_cache_mpi.h).
///
/// Clustering, none of it dependent on the partition, so N ranks write the cache one rank
/// writes (the created time and /stats/seconds aside):
/// 1. Candidates: every deviation vector, or every s-th by global index (element, then pair
///    order) when there are more than candidateLimit; gathered on rank 0 in that order and
///    clustered there (clusterDeviations, the options' mode, criterion and seed).
/// 2. The candidate centroids are broadcast; every rank assigns its own vectors to the nearest
///    (assignToCentroids, the same seeded k-means search tree everywhere).
/// 3. Auto mode: vectors that the criterion on the whole model needs become centroids of their
///    own, numbered in global order: Max, every error over the tolerance; Rms, every error
///    over the largest threshold T for which the squares of the errors ≤ T sum to at most
///    tolerance² × n (exact integer sums, 2⁻⁴⁰ units, so the sum is the same in any order).
///    Fixed mode keeps the candidate cut; None makes every vector its own centroid.
/// The centroids differ from a serial run's (which updates them from all vectors), K is close.

#include <cstddef>
#include <filesystem>
#include <vector>

#include <mpi.h>

#include "core/model.h"
#include "core/result.h"
#include "precompute/proxy_precompute.h"

namespace xiray {

struct MpiPrecomputeOptions {
  ProxyPrecomputeOptions precompute;  ///< the progress bar shows on rank 0 only
  /// Most candidate vectors clustered on rank 0 (memory there: candidateLimit × (C−2)·3 floats).
  /// Rank 0 clusters alone, so this bounds the part that does not scale with the ranks; the
  /// other vectors are assigned on their ranks and the whole model's criterion made to hold.
  size_t candidateLimit = size_t{1} << 16;
};

struct MpiPrecomputeReport {
  ProxyPrecomputeReport totals;  ///< the whole model; traceSeconds is the slowest rank's
  int ranks = 1;
  std::vector<int> firstElement;    ///< [ranks + 1]: rank r traced [first[r], first[r + 1])
  std::vector<double> rankSeconds;  ///< [ranks] tracing seconds of each rank
  size_t candidates = 0;            ///< vectors clustered on rank 0
  size_t candidateClusters = 0;     ///< K of the candidate clustering (k-means + exact)
  size_t modelExact = 0;            ///< vectors made exact for the whole-model criterion
  double writeSeconds = 0.0;
};

/// Estimated tracing cost of an element: its Bernstein control points (the work of one Newton
/// step) × its non-degenerate faces squared (the pairs that are traced).
double elementTraceCost(const Element& element);

/// Splits the elements into `ranks` contiguous ranges of about equal total cost: [ranks + 1]
/// first elements, non-decreasing, from 0 to E (a range may be empty when E < ranks).
std::vector<int> partitionElements(const Model& model, int ranks);

/// Collective over `comm`: every rank passes the same model, path and options. Runs the
/// precompute and writes the cache to `out`. Returns the same status on every rank: a failure
/// on any rank (options, tracing, writing) fails all with that rank's message, and no file
/// appears at `out`. The report is complete on every rank.
Status precomputeProxyCacheMpi(MPI_Comm comm, const Model& model,
                               const std::filesystem::path& out,
                               const MpiPrecomputeOptions& options,
                               MpiPrecomputeReport* report = nullptr);

}  // namespace xiray
