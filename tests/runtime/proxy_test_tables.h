#pragma once
// The proxy tables and models the [gpu] proxy tests share (test_vulkan_proxy.cpp,
// test_vulkan_proxy_lookup.cpp): each built once per test executable.
#include <string>

#include "core/model.h"
#include "core/proxy.h"

namespace xiray::test {

/// A quick precompute of `model`: k = 5, C = 8, M = 16 continuation steps, K = 4096 fixed
/// clusters. `baselineDegree` and `baselineSpline` 0: the ξ-chord and affine coordinate
/// baselines; otherwise the fitted baselines at tolerance 1e-5 (at the default 1e-3 the heart's
/// elements are all affine).
ProxyTable precomputeTestTable(const Model& model, int baselineDegree, int baselineSpline);

/// builtin:heart, loaded once.
const Model& heartModel();

/// builtin:NAME (a tongue) with a 9×9×9 grid copy "fibre_grid" of component 0 of its first
/// field, which every renderer (the reference included) samples.
Model tongueWithGridField(const std::string& name);

/// tongueWithGridField(name), built once per name.
const Model& tongueModel(const std::string& name);

/// precomputeTestTable(model, ...), built once per model and baseline choice.
const ProxyTable& tableFor(const Model& model, int baselineDegree = 0, int baselineSpline = 0);

}  // namespace xiray::test
