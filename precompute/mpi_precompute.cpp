#include "precompute/mpi_precompute.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <string>

#include "core/check.h"
#include "core/progress.h"
#include "formats/mpi_broadcast.h"
#include "formats/proxy_cache_mpi.h"
#include "precompute/proxy_cluster.h"
#include "precompute/proxy_trace.h"

namespace xiray {

namespace {

using Clock = std::chrono::steady_clock;
using Wide = unsigned __int128;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Every rank learns whether any failed; the first failing rank's message fails all.
Status agree(MPI_Comm comm, const Status& local) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  int failing = local.ok() ? ranks : rank, first = ranks;
  MPI_Allreduce(&failing, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == ranks) return Ok{};
  std::string message = rank == first ? local.error() : std::string{};
  broadcastString(comm, message, first);
  return Error{"rank " + std::to_string(first) + " of " + std::to_string(ranks) + ": " + message};
}

uint64_t sumAll(MPI_Comm comm, uint64_t value) {
  uint64_t total = 0;
  MPI_Allreduce(&value, &total, 1, MPI_UINT64_T, MPI_SUM, comm);
  return total;
}

/// Sum of `value` over the ranks before this one.
uint64_t sumBefore(MPI_Comm comm, uint64_t value) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  uint64_t before = 0;
  MPI_Exscan(&value, &before, 1, MPI_UINT64_T, MPI_SUM, comm);
  return rank == 0 ? 0 : before;  // MPI_Exscan leaves rank 0's result undefined
}

double maxAll(MPI_Comm comm, double value) {
  double out = 0.0;
  MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MAX, comm);
  return out;
}

double sumAllDouble(MPI_Comm comm, double value) {
  double out = 0.0;
  MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_SUM, comm);
  return out;
}

/// An error² in units of 2⁻⁴⁰ (exact integer sums, the same in any order).
Wide squareUnits(float error) {
  const double square = std::min(static_cast<double>(error) * error, 1e6);
  return static_cast<Wide>(std::llround(std::ldexp(square, 40)));
}

void addWide(void* in, void* inout, int* count, MPI_Datatype*) {
  const uint64_t* a = static_cast<const uint64_t*>(in);
  uint64_t* b = static_cast<uint64_t*>(inout);
  for (int i = 0; i + 1 < *count; i += 2) {
    const Wide x = (static_cast<Wide>(a[i + 1]) << 64) | a[i];
    const Wide y = (static_cast<Wide>(b[i + 1]) << 64) | b[i];
    const Wide z = x + y;
    b[i] = static_cast<uint64_t>(z);
    b[i + 1] = static_cast<uint64_t>(z >> 64);
  }
}

Wide sumAllWide(MPI_Comm comm, MPI_Op op, Wide value) {
  uint64_t in[2] = {static_cast<uint64_t>(value), static_cast<uint64_t>(value >> 64)}, out[2];
  MPI_Allreduce(in, out, 2, MPI_UINT64_T, op, comm);
  return (static_cast<Wide>(out[1]) << 64) | out[0];
}

uint32_t floatBits(float value) {
  uint32_t bits;
  static_assert(sizeof bits == sizeof value);
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

/// The Rms criterion on the whole model: the largest threshold (as the bits of a non-negative
/// float, which order like the values) for which the squares of the errors at or below it sum
/// to at most `budget`. Bisection over the bits, one exact sum over all ranks per step.
uint32_t rmsThreshold(MPI_Comm comm, const std::vector<float>& error, Wide budget) {
  MPI_Op op;
  MPI_Op_create(&addWide, 1, &op);
  auto below = [&](uint32_t threshold) {
    Wide sum = 0;
    for (float e : error)
      if (floatBits(e) <= threshold) sum += squareUnits(e);
    return sumAllWide(comm, op, sum);
  };
  uint32_t low = 0, high = 0x7f800000u;  // below(0) sums zeros only; +∞ bounds every error
  if (below(high) <= budget) {
    low = high;
  } else {
    while (high - low > 1) {
      const uint32_t middle = low + (high - low) / 2;
      if (below(middle) <= budget)
        low = middle;
      else
        high = middle;
    }
  }
  MPI_Op_free(&op);
  return low;
}

}  // namespace

double elementTraceCost(const Element& element) {
  int faces = 0;
  for (int f = 0; f < kFaceCount; ++f) faces += proxyFaceDegenerate(element, f) ? 0 : 1;
  return static_cast<double>(element.geometry().controlPointCount()) * (1 + faces * faces);
}

std::vector<int> partitionElements(const Model& model, int ranks) {
  XIRAY_CHECK(ranks >= 1);
  const size_t e = model.elements.size();
  std::vector<double> prefix(e + 1, 0.0);
  for (size_t i = 0; i < e; ++i) prefix[i + 1] = prefix[i] + elementTraceCost(model.elements[i]);
  std::vector<int> first(ranks + 1, 0);
  for (int r = 1; r < ranks; ++r) {
    const double target = prefix[e] * r / ranks;
    // The range boundary nearest the target share.
    size_t i = std::lower_bound(prefix.begin(), prefix.end(), target) - prefix.begin();
    if (i > 0 && target - prefix[i - 1] < prefix[i] - target) --i;
    first[r] = std::max(first[r - 1], static_cast<int>(std::min(i, e)));
  }
  first[ranks] = static_cast<int>(e);
  return first;
}

Status precomputeProxyCacheMpi(MPI_Comm comm, const Model& model,
                               const std::filesystem::path& out,
                               const MpiPrecomputeOptions& options, MpiPrecomputeReport* report) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const ProxyPrecomputeOptions& po = options.precompute;
  {
    Status checked = checkProxyPrecomputeOptions(model, po);
    if (checked && options.candidateLimit < 1)
      checked = Error{"candidate limit: expected at least 1"};
    const int dimension = (po.trace.controlPoints - 2) * 3;
    if (checked && options.candidateLimit > static_cast<size_t>(INT_MAX / dimension))
      checked = Error{"candidate limit: expected at most " + std::to_string(INT_MAX / dimension) +
                      " for C = " + std::to_string(po.trace.controlPoints) + ", found " +
                      std::to_string(options.candidateLimit)};
    if (auto s = agree(comm, checked); !s) return s;
  }
  const int e = static_cast<int>(model.elements.size());
  const int dim = (po.trace.controlPoints - 2) * 3;
  const std::vector<int> partition = partitionElements(model, ranks);
  const int first = partition[rank], count = partition[rank + 1] - partition[rank];

  ProxyPrecomputeOptions mine = po;
  mine.progress = po.progress && rank == 0;
  ProxyTable table = makeProxyTableHeader(model, mine, count);
  broadcastString(comm, table.created, 0);  // one header on every rank

  // Tracing, each rank its range on its threads.
  const auto t0 = Clock::now();
  std::vector<ElementProxies> traced;
  {
    Status traceStatus = Ok{};
    try {
      traced = traceProxyElements(model, first, count, mine);
    } catch (const std::exception& ex) {
      traceStatus = Error{"tracing elements " + std::to_string(first) + ".." +
                          std::to_string(first + count - 1) + ": " + ex.what()};
    }
    if (auto s = agree(comm, traceStatus); !s) return s;
  }
  const auto t1 = Clock::now();
  const double traceSeconds = seconds(t0, t1);

  ProxyPrecomputeReport local;
  const DeviationVectors vectors = collectDeviationVectors(traced, table, local);
  const uint64_t n = vectors.owner.size();
  const uint64_t offset = sumBefore(comm, n), total = sumAll(comm, n);
  if (total >= kInvalidProxy)
    return Error{"clustering: " + std::to_string(total) + " curves, expected fewer than " +
                 std::to_string(kInvalidProxy)};

  ClusterOptions co = po.cluster;
  co.tolerance = po.trace.tolerance;
  co.threads = po.threads;
  std::vector<uint32_t> assignment;
  std::vector<float> error;
  std::vector<float> centroids;  // this rank's part of the centroids
  uint64_t firstCentroid = 0, candidateK = 0, exactTotal = 0;
  size_t candidates = 0, treeClusters = 0, candidateExact = 0;
  if (co.mode == ClusterMode::None) {
    // Every vector its own centroid, numbered in global order.
    centroids = vectors.data;
    assignment.resize(n);
    for (uint64_t v = 0; v < n; ++v) assignment[v] = static_cast<uint32_t>(offset + v);
    error.assign(n, 0.0f);
    firstCentroid = offset;
    exactTotal = total;
  } else if (total > 0) {
    // 1. Candidates: every s-th vector by global index, gathered on rank 0 in that order.
    const uint64_t stride = (total + options.candidateLimit - 1) / options.candidateLimit;
    std::vector<float> mineCandidates;
    for (uint64_t v = 0; v < n; ++v)
      if ((offset + v) % stride == 0)
        mineCandidates.insert(mineCandidates.end(), vectors.data.begin() + v * dim,
                              vectors.data.begin() + (v + 1) * dim);
    const int sending = static_cast<int>(mineCandidates.size());
    std::vector<int> counts(ranks), displacements(ranks, 0);
    MPI_Gather(&sending, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
    std::vector<float> gathered;
    if (rank == 0) {
      for (int r = 1; r < ranks; ++r) displacements[r] = displacements[r - 1] + counts[r - 1];
      gathered.resize(static_cast<size_t>(displacements[ranks - 1]) + counts[ranks - 1]);
    }
    MPI_Gatherv(mineCandidates.data(), sending, MPI_FLOAT, gathered.data(), counts.data(),
                displacements.data(), MPI_FLOAT, 0, comm);
    mineCandidates = {};
    // 2. Rank 0 clusters the candidates; every rank gets the centroids.
    std::vector<float> shared;
    uint64_t header[3] = {0, 0, 0};  // K, tree clusters, exact clusters
    if (rank == 0) {
      ProgressBar bar("clustering " + std::to_string(gathered.size() / dim) + " of " +
                          std::to_string(total) + " curves",
                      1, mine.progress);
      ClusterOutcome clustered = clusterDeviations(gathered, dim, co);
      bar.advance();
      bar.finish();
      shared = std::move(clustered.centroids);
      header[0] = shared.size() / dim;
      header[1] = clustered.treeClusters;
      header[2] = clustered.exactClusters;
    }
    candidates = sumAll(comm, sending) / dim;
    MPI_Bcast(header, 3, MPI_UINT64_T, 0, comm);
    candidateK = header[0];
    treeClusters = header[1];
    candidateExact = header[2];
    shared.resize(candidateK * dim);
    MPI_Bcast(shared.data(), static_cast<int>(shared.size()), MPI_FLOAT, 0, comm);
    // 3. Local assignment.
    assignToCentroids(vectors.data, dim, shared, po.threads, co.seed, assignment, error);
    // 4. The whole model's criterion.
    std::vector<uint8_t> exact(n, 0);
    if (co.mode == ClusterMode::Auto && co.criterion == ClusterCriterion::Max) {
      for (uint64_t v = 0; v < n; ++v) exact[v] = error[v] > co.tolerance;
    } else if (co.mode == ClusterMode::Auto) {
      const Wide budget =
          static_cast<Wide>(std::llround(std::ldexp(co.tolerance * co.tolerance, 40))) * total;
      const uint32_t threshold = rmsThreshold(comm, error, budget);
      for (uint64_t v = 0; v < n; ++v) exact[v] = floatBits(error[v]) > threshold;
    }
    uint64_t made = 0;
    for (uint8_t x : exact) made += x;
    const uint64_t madeBefore = sumBefore(comm, made);
    exactTotal = sumAll(comm, made);
    if (rank == 0) centroids = std::move(shared);
    uint64_t next = candidateK + madeBefore;
    for (uint64_t v = 0; v < n; ++v) {
      if (!exact[v]) continue;
      assignment[v] = static_cast<uint32_t>(next++);
      error[v] = 0.0f;
      centroids.insert(centroids.end(), vectors.data.begin() + v * dim,
                       vectors.data.begin() + (v + 1) * dim);
    }
    firstCentroid = rank == 0 ? 0 : candidateK + madeBefore;
  }
  uint64_t clusters = candidateK + exactTotal;
  if (clusters >= kInvalidProxy)
    return Error{"clustering: K = " + std::to_string(clusters) + ", expected fewer than " +
                 std::to_string(kInvalidProxy)};
  applyClusterAssignment(vectors, assignment, error, 0, table);
  // Valid proxies of affine elements index one all-zero centroid after all others, held by
  // the last rank.
  int usedZero = assignAffineProxies(traced, static_cast<uint32_t>(clusters), table) ? 1 : 0;
  int anyZero = 0;
  MPI_Allreduce(&usedZero, &anyZero, 1, MPI_INT, MPI_LOR, comm);
  if (anyZero) {
    if (rank == ranks - 1) {
      if (centroids.empty()) firstCentroid = clusters;
      centroids.insert(centroids.end(), dim, 0.0f);
    }
    ++clusters;
  }
  table.centroids = std::move(centroids);
  if (table.centroids.empty()) firstCentroid = 0;
  XIRAY_CHECK(table.consistent());
  const auto t2 = Clock::now();

  ProxyCacheSlice slice;
  slice.firstElement = first;
  slice.totalElements = e;
  slice.firstCentroid = firstCentroid;
  slice.totalCentroids = clusters;
  Status written = writeProxyCacheParallel(comm, out, table, slice);
  const auto t3 = Clock::now();

  if (report) {
    MpiPrecomputeReport r;
    ProxyPrecomputeReport& t = r.totals;
    t.proxies = sumAll(comm, local.proxies);
    t.validProxies = sumAll(comm, local.validProxies);
    t.extendedProxies = sumAll(comm, local.extendedProxies);
    t.rejectedProxies = sumAll(comm, local.rejectedProxies);
    t.droppedExtendedProxies = sumAll(comm, local.droppedExtendedProxies);
    t.clusteredVectors = total;
    t.clusters = clusters;
    t.treeClusters = treeClusters;
    t.exactClusters = candidateExact + exactTotal;
    t.affineElements = static_cast<int>(sumAll(comm, local.affineElements));
    t.maxFitError = maxAll(comm, local.maxFitError);
    double worst = 0.0, sum = 0.0, squares = 0.0;
    for (const auto& st : table.stats) worst = std::max(worst, st.clusterError);
    for (float x : error) {
      sum += x;
      squares += static_cast<double>(x) * x;
    }
    t.maxClusterError = maxAll(comm, worst);
    sum = sumAllDouble(comm, sum);
    squares = sumAllDouble(comm, squares);
    t.meanClusterError = total > 0 ? sum / total : 0.0;
    t.rmsClusterError = total > 0 ? std::sqrt(squares / total) : 0.0;
    t.traceSeconds = maxAll(comm, traceSeconds);
    t.clusterSeconds = maxAll(comm, seconds(t1, t2));
    r.ranks = ranks;
    r.firstElement = partition;
    r.rankSeconds.resize(ranks);
    MPI_Allgather(&traceSeconds, 1, MPI_DOUBLE, r.rankSeconds.data(), 1, MPI_DOUBLE, comm);
    r.candidates = candidates;
    r.candidateClusters = candidateK;
    r.modelExact = co.mode == ClusterMode::None ? 0 : exactTotal;
    r.writeSeconds = maxAll(comm, seconds(t2, t3));
    *report = std::move(r);
  }
  return written;
}

}  // namespace xiray
