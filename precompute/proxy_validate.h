#pragma once
/// Validation of a proxy table against direct tracing (xiray-inspect --validate): random
/// entry/exit pairs per element (uniform points on uniformly chosen non-degenerate faces, the
/// chord between them inside the element), traced by Newton continuation and compared with the
/// proxy lookup at the trace stations, for the blend and the nearest lookup.

#include <cstdint>
#include <vector>

#include "core/model.h"
#include "core/proxy.h"

namespace xiray {

/// Error figures of one lookup mode.
struct LookupErrors {
  size_t segments = 0;   ///< segments looked up
  size_t fallbacks = 0;  ///< segments that fell back to direct Newton (not in the errors)
  size_t samples = 0;    ///< compared stations of non-fallback segments
  double maxXi = 0.0, meanXi = 0.0;        ///< |ξ_lookup − ξ_traced| (Euclidean, ξ units)
  double maxWorld = 0.0, meanWorld = 0.0;  ///< |X(ξ_lookup) − chord(t)| (world units)
  double maxWorldRelative = 0.0;           ///< maxWorld / element diameter
  /// Per non-fallback segment: its largest ξ error (for histograms).
  std::vector<float> segmentMaxXi;

  double fallbackRate() const { return segments ? double(fallbacks) / segments : 0.0; }
  /// The q-quantile (0 ≤ q ≤ 1) of the per-segment max ξ errors (0 without segments).
  double segmentQuantile(double q) const;
  /// Fraction of non-fallback segments whose max ξ error is ≤ `bound`.
  double fractionWithin(double bound) const;
  void merge(const LookupErrors& other);
};

struct ValidationOptions {
  int pairsPerElement = 2000;
  unsigned seed = 1;
  int threads = 0;
  /// Tries per requested pair before giving up on an element (chords that leave it are
  /// redrawn).
  int maxTriesPerPair = 50;
  bool progress = true;
};

struct ElementValidation {
  int element = 0;
  size_t drawn = 0;  ///< pairs drawn (including chords that left the element)
  LookupErrors blend, nearest;
};

struct ValidationReport {
  std::vector<ElementValidation> elements;
  LookupErrors blend, nearest;  ///< over all elements
};

/// Validates `table` on `model` (same geometry: the caller checks the model hash).
ValidationReport validateProxyTable(const Model& model, const ProxyTable& table,
                                    const ValidationOptions& options);

}  // namespace xiray
