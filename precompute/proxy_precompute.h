#pragma once
/// The proxy-ray precompute of a whole model (DESIGN.md §7): tracing of every element (in
/// parallel, core/parallel.h), clustering of all valid deviation vectors of non-affine
/// elements, and assembly of the ProxyTable that formats/proxy_cache.h writes.

#include <string>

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
  size_t clusteredVectors = 0; ///< valid proxies of non-affine elements
  size_t clusters = 0;         ///< K (including the zero centroid of affine elements)
  size_t treeClusters = 0, exactClusters = 0;
  int affineElements = 0;
  double maxFitError = 0.0, maxClusterError = 0.0, meanClusterError = 0.0, rmsClusterError = 0.0;
  double traceSeconds = 0.0, clusterSeconds = 0.0;
};

/// Runs the precompute. Fails (with a message) on options out of range.
Result<ProxyTable> precomputeProxyTable(const Model& model, const ProxyPrecomputeOptions& options,
                                        ProxyPrecomputeReport* report = nullptr);

/// The per-element statistics table (affine flag, fit and cluster errors, invalid fraction,
/// seconds, degenerate faces), one line per element, as the tools print it.
std::string formatProxyElementTable(const ProxyTable& table);

/// Current UTC time in ISO 8601 ("2026-12-13T01:02:03Z").
std::string isoTimestampUtc();

}  // namespace xiray
