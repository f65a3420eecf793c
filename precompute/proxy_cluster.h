#pragma once
/// Clustering of proxy deviation vectors (docs/design.md §7): FLANN hierarchical k-means
/// (flann::KMeansIndex, a cut of its tree at K clusters; the tree is built on an even
/// subsample of at most ClusterOptions::treeSample vectors), nearest-centroid assignment of
/// every vector and one centroid update (mean of the members).
///
/// Repeatable: the nearest-centroid search is a hierarchical k-means tree over the centroids
/// built from FLANN's generator seeded with the options' seed (FLANN's randomised kd-trees are
/// not used: Debian's FLANN shuffles them from std::random_device, which no seed reaches), and
/// the searches run in parallel over fixed chunks of vectors, each writing only its own
/// results, so the outcome does not depend on the threads' order either.
///
/// The error of a vector is the largest distance (ξ units, Euclidean per control point) between
/// its control points and its centroid's. Automatic K (ClusterMode::Auto) meets the tolerance
/// under one of two criteria by adding, to a cut of the tree, vectors as centroids of their
/// own, and takes the smallest total over cuts of 16, 32, 64, … clusters:
/// - Rms (default): the root mean square of the errors ≤ tolerance (the largest errors are made
///   exact first). Compresses; single proxies may exceed the tolerance (the max is reported).
/// - Max: every error ≤ tolerance. On strongly curved models (the heart) this stores nearly
///   every curve exactly.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace xiray {

enum class ClusterMode {
  Auto,   ///< the smallest K (over cuts 2^n) for which the tolerance holds
  Fixed,  ///< a cut of at most the requested K, no tolerance augmentation
  None,   ///< unclustered (exact): every vector its own centroid
};

enum class ClusterCriterion { Rms, Max };

struct ClusterOptions {
  ClusterMode mode = ClusterMode::Auto;
  ClusterCriterion criterion = ClusterCriterion::Rms;
  size_t clusters = 0;      ///< requested K for Fixed
  double tolerance = 1e-3;  ///< ξ units, for Auto (see the criteria above)
  /// FLANN's random centre initialisation (flann::seed_random before every index is built):
  /// equal inputs and seed give equal results on every run, thread count and process.
  unsigned seed = 1;
  int branching = 16;       ///< k-means tree branching factor
  int iterations = 7;       ///< k-means iterations per tree node
  int threads = 0;          ///< threads of the nearest-centroid search (0 = all cores)
  /// The k-means tree is built on at most this many vectors, evenly spaced in the input
  /// (0 = all); the centres of its cut are then fitted to every vector.
  size_t treeSample = size_t{1} << 17;
};

struct ClusterOutcome {
  /// [K·dim] centroids.
  std::vector<float> centroids;
  /// [n] centroid index of every vector.
  std::vector<uint32_t> assignment;
  /// [n] error of every vector: max over its control points of |centroid − vector| (ξ).
  std::vector<float> error;
  size_t treeClusters = 0;  ///< clusters from the k-means cut (before augmentation)
  size_t exactClusters = 0; ///< vectors added as their own centroid
  double maxError = 0.0;
  double meanError = 0.0;
  double rmsError = 0.0;
};

/// Clusters n vectors of `dim` floats (dim a multiple of 3: control points × ξ components).
ClusterOutcome clusterDeviations(const std::vector<float>& data, int dim,
                                 const ClusterOptions& options);

/// Assigns each of n vectors of `dim` floats to a near one of the K fixed `centroids` (the
/// seeded search above, so equal inputs give equal assignments on every run and process) and writes the error of every vector against its
/// centroid (see above). Nothing is updated.
void assignToCentroids(const std::vector<float>& data, int dim, const std::vector<float>& centroids,
                       int threads, unsigned seed, std::vector<uint32_t>& assignment,
                       std::vector<float>& error);

}  // namespace xiray
