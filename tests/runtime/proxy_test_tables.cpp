// The proxy tables and models the [gpu] proxy tests share (tests/runtime/proxy_test_tables.h).
#include "tests/runtime/proxy_test_tables.h"

#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>

#include "core/builtin.h"
#include "core/check.h"
#include "core/field.h"
#include "precompute/proxy_precompute.h"

namespace xiray::test {

// k = 5, C = 8 (the defaults); M = 16 continuation steps instead of 64 (the control points are
// traced stations either way, M only sets the continuation's step) and a fixed cut of K = 4096
// clusters instead of the automatic search, so that a table costs seconds, not a minute.
// `baselineDegree` and `baselineSpline` 0: the ξ-chord and affine coordinate baselines (so that
// the blend, not the baseline, carries the accuracy); otherwise the fitted baselines with a
// tolerance of 1e-5, so that proxies sit on top (at the default 1e-3 the heart's elements are
// all affine).
ProxyTable precomputeTestTable(const Model& model, int baselineDegree, int baselineSpline) {
  ProxyPrecomputeOptions o;
  o.trace.baselineDegree = baselineDegree;
  o.trace.baselineSpline = baselineSpline;
  if (baselineDegree > 0 || baselineSpline > 0) o.trace.tolerance = 1e-5;
  o.trace.steps = 16;
  o.cluster.mode = ClusterMode::Fixed;
  o.cluster.clusters = 4096;
  o.progress = false;
  o.threads = 2;
  ProxyPrecomputeReport report;
  const auto start = std::chrono::steady_clock::now();
  Result<ProxyTable> t = precomputeProxyTable(model, o, &report);
  if (!t) FAIL(t.error());
  std::printf("proxy table for %s: %zu valid of %zu proxies, K = %zu, max cluster error %.4f, "
              "%.1f s\n",
              model.name.c_str(), report.validProxies, report.proxies, report.clusters,
              report.maxClusterError,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return std::move(*t);
}

const Model& heartModel() {
  static const Model m = [] {
    Result<Model> r = makeBuiltinModel("heart");
    XIRAY_CHECK(r.ok());
    return std::move(*r);
  }();
  return m;
}

// The tongue's fields are nodal tricubic (Bernstein) fields, which the GPU packer does not
// take yet (runtime/gpu_model.h): the test adds a 9×9×9 grid copy of component 0 of its first
// field, and every renderer (the reference included) samples that copy.
Model tongueWithGridField(const std::string& name) {
  Result<Model> r = makeBuiltinModel(name);
  XIRAY_CHECK(r.ok());
  Model m = std::move(*r);
  XIRAY_CHECK(!m.fields.empty());
  const Field& source = m.fields[0];
  Field grid;
  grid.name = "fibre_grid";
  grid.components = 1;
  grid.representation = FieldRepresentation::Grid;
  std::vector<double> value(source.components);
  for (int e = 0; e < static_cast<int>(m.elements.size()); ++e) {
    GridSamples g;
    g.n = {9, 9, 9};
    for (int c = 0; c < 9; ++c)
      for (int b = 0; b < 9; ++b)
        for (int a = 0; a < 9; ++a) {
          XIRAY_CHECK(source.evaluate(e, Eigen::Vector3d(a / 8.0, b / 8.0, c / 8.0), value.data()));
          g.values.push_back(value[0]);
        }
    grid.grid.push_back(std::move(g));
  }
  m.fields.push_back(std::move(grid));
  return m;
}

const Model& tongueModel(const std::string& name) {
  static std::map<std::string, Model> models;
  auto it = models.find(name);
  if (it == models.end()) it = models.emplace(name, tongueWithGridField(name)).first;
  return it->second;
}

const ProxyTable& tableFor(const Model& model, int baselineDegree, int baselineSpline) {
  static std::map<std::tuple<const Model*, int, int>, ProxyTable> tables;
  const auto key = std::make_tuple(&model, baselineDegree, baselineSpline);
  auto it = tables.find(key);
  if (it == tables.end())
    it = tables.emplace(key, precomputeTestTable(model, baselineDegree, baselineSpline)).first;
  return it->second;
}

}  // namespace xiray::test
