#include "precompute/proxy_cluster.h"

#include <algorithm>
#include <cmath>

#include <flann/flann.hpp>

#include "core/check.h"
#include "core/parallel.h"

namespace xiray {

namespace {

double vectorError(const float* a, const float* b, int dim) {
  double worst = 0.0;
  for (int i = 0; i < dim; i += 3) {
    const double dx = a[i] - b[i], dy = a[i + 1] - b[i + 1], dz = a[i + 2] - b[i + 2];
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(worst);
}

/// Nearest centroid of every vector, approximately: a search of a hierarchical k-means tree
/// over the centroids, built from FLANN's generator seeded with `seed`, which gives the same
/// assignment on every run and process (see proxy_cluster.h).
void nearestCentroids(const std::vector<float>& data, int dim, const std::vector<float>& centroids,
                      int threads, unsigned seed, std::vector<uint32_t>& assignment) {
  const size_t n = data.size() / dim, k = centroids.size() / dim;
  assignment.assign(n, 0);
  if (k <= 1) return;
  flann::Matrix<float> centres(const_cast<float*>(centroids.data()), k, dim);
  flann::seed_random(seed);
  flann::Index<flann::L2<float>> index(
      centres, flann::KMeansIndexParams(16, 7, flann::FLANN_CENTERS_KMEANSPP));
  index.buildIndex();
  std::vector<int> nearest(n);
  std::vector<float> distances(n);
  // Concurrent searches of one built index are safe (FLANN's own OpenMP search does the same).
  const size_t chunk = 4096, chunks = (n + chunk - 1) / chunk;
  parallelFor(chunks, threads, [&](size_t c) {
    const size_t first = c * chunk, count = std::min(chunk, n - first);
    flann::Matrix<float> queries(const_cast<float*>(data.data()) + first * dim, count, dim);
    flann::Matrix<int> indices(nearest.data() + first, count, 1);
    flann::Matrix<float> dists(distances.data() + first, count, 1);
    flann::SearchParams params(32);
    params.cores = 1;
    index.knnSearch(queries, indices, dists, 1, params);
  });
  for (size_t i = 0; i < n; ++i) assignment[i] = static_cast<uint32_t>(nearest[i]);
}

void assignmentErrors(const std::vector<float>& data, int dim, const std::vector<float>& centroids,
                      const std::vector<uint32_t>& assignment, std::vector<float>& error) {
  const size_t n = data.size() / dim;
  error.resize(n);
  for (size_t i = 0; i < n; ++i)
    error[i] = static_cast<float>(
        vectorError(&data[i * dim], &centroids[assignment[i] * dim], dim));
}

/// Assigns every vector to a near centroid (approximate, seeded search), replaces each
/// centroid by the mean of its members and records the errors.
void assignAndUpdate(const std::vector<float>& data, int dim, std::vector<float>& centroids,
                     int threads, unsigned seed, ClusterOutcome& out) {
  const size_t n = data.size() / dim, k = centroids.size() / dim;
  nearestCentroids(data, dim, centroids, threads, seed, out.assignment);
  std::vector<double> sum(k * dim, 0.0);
  std::vector<size_t> count(k, 0);
  for (size_t i = 0; i < n; ++i) {
    const uint32_t c = out.assignment[i];
    ++count[c];
    for (int d = 0; d < dim; ++d) sum[c * dim + d] += data[i * dim + d];
  }
  for (size_t c = 0; c < k; ++c)
    if (count[c] > 0)
      for (int d = 0; d < dim; ++d)
        centroids[c * dim + d] = static_cast<float>(sum[c * dim + d] / count[c]);
  assignmentErrors(data, dim, centroids, out.assignment, out.error);
}

/// Cut of the k-means tree at (at most) `clusters`, assignment and update; then, unless
/// `augment` is false, vectors become centroids of their own until the criterion holds: every
/// vector over the tolerance (Max), or the largest errors until the RMS error meets it (Rms).
ClusterOutcome cut(flann::KMeansIndex<flann::L2<float>>& tree, const std::vector<float>& data,
                   int dim, size_t clusters, bool augment, ClusterCriterion criterion,
                   double tolerance, int threads, unsigned seed) {
  ClusterOutcome out;
  std::vector<float> centres(clusters * dim);
  flann::Matrix<float> m(centres.data(), clusters, dim);
  const int got = tree.getClusterCenters(m);
  centres.resize(static_cast<size_t>(got) * dim);
  assignAndUpdate(data, dim, centres, threads, seed, out);
  out.treeClusters = got;
  const size_t n = data.size() / dim;
  auto makeExact = [&](size_t i) {
    out.assignment[i] = static_cast<uint32_t>(centres.size() / dim);
    centres.insert(centres.end(), data.begin() + i * dim, data.begin() + (i + 1) * dim);
    out.error[i] = 0.0f;
    ++out.exactClusters;
  };
  if (augment && criterion == ClusterCriterion::Max) {
    for (size_t i = 0; i < n; ++i)
      if (out.error[i] > tolerance) makeExact(i);
  } else if (augment) {
    double squares = 0.0;
    for (float e : out.error) squares += static_cast<double>(e) * e;
    const double budget = tolerance * tolerance * static_cast<double>(n);
    if (squares > budget) {
      std::vector<uint32_t> order(n);
      for (size_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
      std::sort(order.begin(), order.end(),
                [&](uint32_t a, uint32_t b) { return out.error[a] > out.error[b]; });
      for (size_t r = 0; r < n && squares > budget; ++r) {
        squares -= static_cast<double>(out.error[order[r]]) * out.error[order[r]];
        makeExact(order[r]);
      }
    }
  }
  out.centroids = std::move(centres);
  return out;
}

void summarise(ClusterOutcome& out) {
  double sum = 0.0, squares = 0.0, worst = 0.0;
  for (float e : out.error) {
    sum += e;
    squares += static_cast<double>(e) * e;
    worst = std::max(worst, static_cast<double>(e));
  }
  out.maxError = worst;
  out.meanError = out.error.empty() ? 0.0 : sum / out.error.size();
  out.rmsError = out.error.empty() ? 0.0 : std::sqrt(squares / out.error.size());
}

}  // namespace

void assignToCentroids(const std::vector<float>& data, int dim, const std::vector<float>& centroids,
                       int threads, unsigned seed, std::vector<uint32_t>& assignment,
                       std::vector<float>& error) {
  XIRAY_CHECK(dim > 0 && dim % 3 == 0 && data.size() % dim == 0 && centroids.size() % dim == 0);
  XIRAY_CHECK(data.empty() || !centroids.empty());
  nearestCentroids(data, dim, centroids, threads, seed, assignment);
  assignmentErrors(data, dim, centroids, assignment, error);
}

ClusterOutcome clusterDeviations(const std::vector<float>& data, int dim,
                                 const ClusterOptions& options) {
  XIRAY_CHECK(dim > 0 && dim % 3 == 0 && data.size() % dim == 0);
  const size_t n = data.size() / dim;
  ClusterOutcome out;
  if (n == 0) return out;
  if (options.mode == ClusterMode::None) {
    out.centroids = data;
    out.assignment.resize(n);
    for (size_t i = 0; i < n; ++i) out.assignment[i] = static_cast<uint32_t>(i);
    out.error.assign(n, 0.0f);
    out.exactClusters = n;
    return out;
  }
  // The k-means tree is built on an even subsample of at most treeSample vectors: FLANN's
  // build is single-threaded and O(n log n), and its cut only proposes centres, which
  // assignAndUpdate then fits to every vector (in parallel) before the criterion is checked.
  std::vector<float> sample;
  const float* treeData = data.data();
  size_t treeCount = n;
  if (options.treeSample > 0 && n > options.treeSample) {
    treeCount = options.treeSample;
    sample.resize(treeCount * dim);
    for (size_t i = 0; i < treeCount; ++i) {
      const size_t from = i * n / treeCount;
      std::copy(data.begin() + from * dim, data.begin() + (from + 1) * dim,
                sample.begin() + i * dim);
    }
    treeData = sample.data();
  }
  flann::seed_random(options.seed);
  flann::Matrix<float> points(const_cast<float*>(treeData), treeCount, dim);
  flann::KMeansIndex<flann::L2<float>> tree(
      points, flann::KMeansIndexParams(options.branching, options.iterations,
                                       flann::FLANN_CENTERS_KMEANSPP));
  tree.buildIndex();

  if (options.mode == ClusterMode::Fixed) {
    XIRAY_CHECK(options.clusters >= 1);
    out = cut(tree, data, dim, std::min(options.clusters, treeCount), false, options.criterion,
              options.tolerance, options.threads, options.seed);
    summarise(out);
    return out;
  }
  // Cuts of 2^j clusters; total K = cut + vectors made exact to meet the criterion. Keep the
  // smallest total.
  bool have = false;
  size_t previous = 0;
  for (size_t request = 16;; request *= 2) {
    // 65,535 rather than 65,536 keeps uint16 indices in the cache (docs/design.md §12).
    const size_t asked = std::min(request == 65536 ? size_t{65535} : request, treeCount);
    ClusterOutcome candidate =
        cut(tree, data, dim, asked, true, options.criterion, options.tolerance, options.threads,
            options.seed);
    const size_t k = candidate.centroids.size() / dim;
    const bool exhausted = candidate.treeClusters <= previous || asked >= treeCount;
    const bool done = candidate.exactClusters == 0;
    previous = candidate.treeClusters;
    if (!have || k < out.centroids.size() / dim) {
      out = std::move(candidate);
      have = true;
    }
    // Larger cuts cannot beat a cut that needed no exact vectors, nor a best total that the
    // next cut alone would exceed.
    if (done || exhausted || 2 * request > out.centroids.size() / dim) break;
  }
  summarise(out);
  return out;
}

}  // namespace xiray
