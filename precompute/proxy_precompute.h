#pragma once
/// The proxy-ray precompute of a whole model (docs/design.md §7): tracing of every element (in
/// parallel, core/parallel.h), clustering of all valid deviation vectors of non-affine
/// elements, and assembly of the ProxyTable that formats/proxy_cache.h writes.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/proxy.h"
#include "core/result.h"
#include "precompute/proxy_cluster.h"
#include "precompute/proxy_trace.h"

namespace xiray {

struct ProxyPrecomputeOptions {
  ProxyTraceOptions trace;
  ClusterOptions cluster;  ///< its tolerance is set from trace.tolerance
  int threads = 0;         ///< 0 = hardware concurrency
  bool progress = true;    ///< progress bar with ETA on stderr (when it is a terminal)
  std::string generator = "xiray-precompute";
};

/// Totals of a precompute run, for the summary table.
struct ProxyPrecomputeReport {
  size_t proxies = 0;          ///< E·P²
  size_t validProxies = 0;
  size_t extendedProxies = 0;  ///< valid proxies traced through the map's continuation
  size_t rejectedProxies = 0;  ///< traced, then invalid by ProxyTraceOptions::maxFitError
  /// Traced beyond the element, then invalid: δ far above the element's (ElementProxies).
  size_t droppedExtendedProxies = 0;
  size_t clusteredVectors = 0; ///< valid proxies of non-affine elements
  size_t clusters = 0;         ///< K (including the zero centroid of affine elements)
  size_t treeClusters = 0, exactClusters = 0;
  int affineElements = 0;
  double maxFitError = 0.0, maxClusterError = 0.0, meanClusterError = 0.0, rmsClusterError = 0.0;
  double traceSeconds = 0.0, clusterSeconds = 0.0;
};

// ---- The steps of precomputeProxyTable, shared with the distributed precompute
// (precompute/mpi_precompute.h), which runs them on a range of elements per rank. ----

/// Checks the options and that the model has elements (the messages precomputeProxyTable
/// returns).
Status checkProxyPrecomputeOptions(const Model& model, const ProxyPrecomputeOptions& options);

/// A table with the header (model hash, generator, created now) and parameters of a precompute
/// of `model`, and `rows` element rows: nothing degenerate or affine, every proxy invalid, zero
/// statistics, no centroids.
ProxyTable makeProxyTableHeader(const Model& model, const ProxyPrecomputeOptions& options,
                                int rows);

/// Traces elements [first, first + count) of the model on options.threads threads, with the
/// progress bar when options.progress is set. Element i of the result is model element
/// first + i. Affine elements come back without control points (ElementProxies::control
/// empty): their proxies are δ ≡ 0.
std::vector<ElementProxies> traceProxyElements(const Model& model, int first, int count,
                                               const ProxyPrecomputeOptions& options);

/// The deviation vectors to cluster: the interior control points of the valid proxies of the
/// non-affine elements, element by element, pair by pair.
struct DeviationVectors {
  std::vector<float> data;   ///< [n·dim]
  std::vector<size_t> owner; ///< [n] row-local proxy index (row·P² + pair) of each vector
};

/// Copies the per-element results of `traced` (row i = traced[i]) into the table's degenerate,
/// affine and stats rows, counts proxies, valid proxies, affine elements and the largest fit
/// error into `report`, and returns the vectors to cluster. Releases every element's control
/// points once they are copied (the rest of each ElementProxies stays), so that the copy and
/// the originals are never held in full at once.
DeviationVectors collectDeviationVectors(std::vector<ElementProxies>& traced, ProxyTable& table,
                                         ProxyPrecomputeReport& report);

/// The assignment step: vector v of `vectors` takes centroid assignment[v] + offset and raises
/// its element's cluster error to error[v].
void applyClusterAssignment(const DeviationVectors& vectors,
                            const std::vector<uint32_t>& assignment,
                            const std::vector<float>& error, uint32_t offset, ProxyTable& table);

/// Valid proxies of affine rows take centroid `zeroCentroid` (all zeros, appended by the caller
/// when this returns true); an affine row's cluster error is its deviation, which the chord
/// drops.
bool assignAffineProxies(const std::vector<ElementProxies>& traced, uint32_t zeroCentroid,
                         ProxyTable& table);

/// Runs the precompute. Fails (with a message) on options out of range.
Result<ProxyTable> precomputeProxyTable(const Model& model, const ProxyPrecomputeOptions& options,
                                        ProxyPrecomputeReport* report = nullptr);

/// The per-element statistics table (affine flag, fit and cluster errors, invalid fraction,
/// seconds, degenerate faces), one line per element (numbered from 1, file order), as the tools
/// print it.
std::string formatProxyElementTable(const ProxyTable& table);

}  // namespace xiray
