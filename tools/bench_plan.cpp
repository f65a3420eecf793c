// Planning an xiray-bench run (tools/bench_plan.h): the command line's lists (sizes, modes,
// resample grid sizes) and settings parsed and checked into the columns and sizes the run
// renders. Neighbours: tools/bench_run.cpp (the run), tools/bench_reports.cpp (the reports).
#include "tools/bench_plan.h"

#include <algorithm>
#include <exception>
#include <sstream>

#include "tools/cli_common.h"

namespace xiray::bench {

/// Splits "a,b,c" into items; empty items are an error.
bool splitList(const std::string& text, std::vector<std::string>& out) {
  out.clear();
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (item.empty()) return false;
    else out.push_back(item);
  return !out.empty() && text.back() != ',';
}

bool parseInt(const std::string& text, int& value) {
  try {
    size_t used = 0;
    const long long v = std::stoll(text, &used);
    if (used != text.size() || v < -1000000000LL || v > 1000000000LL) return false;
    value = static_cast<int>(v);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::optional<Failure> plan(const BenchRequest& r, BenchPlan& p) {
  std::vector<std::string> items;
  if (!splitList(r.sizes, items))
    return Failure{kExitUsage, "--sizes: expected a comma-separated list such as 128,256,512, "
                               "found '" + r.sizes + "'"};
  for (const std::string& item : items) {
    int s = 0;
    if (!parseInt(item, s) || s < 8 || s > 8192)
      return Failure{kExitUsage, "--sizes: expected image sizes 8..8192 (pixels per side), "
                                 "found '" + item + "'"};
    if (std::find(p.sizes.begin(), p.sizes.end(), s) == p.sizes.end()) p.sizes.push_back(s);
  }
  std::sort(p.sizes.begin(), p.sizes.end());
  std::vector<int> resampleN;
  if (!splitList(r.resampleN, items))
    return Failure{kExitUsage, "--resample-n: expected a comma-separated list such as 256,500, "
                               "found '" + r.resampleN + "'"};
  for (const std::string& item : items) {
    int n = 0;
    if (!parseInt(item, n) || n < 2 || n > 4096)
      return Failure{kExitUsage, "--resample-n: expected 2..4096 samples on the longest axis, "
                                 "found '" + item + "'"};
    if (std::find(resampleN.begin(), resampleN.end(), n) == resampleN.end()) resampleN.push_back(n);
  }
  if (!splitList(r.modes, items))
    return Failure{kExitUsage, "--modes: expected a comma-separated list of reference, direct, "
                               "proxy, resample; found '" + r.modes + "'"};
  std::vector<RenderMode> modes;
  for (const std::string& item : items) {
    auto mode = parseRenderMode(item);
    if (!mode) return Failure{kExitUsage, "--modes: " + mode.error()};
    if (std::find(modes.begin(), modes.end(), *mode) != modes.end())
      return Failure{kExitUsage, "--modes: '" + item + "' is listed twice"};
    modes.push_back(*mode);
  }
  for (RenderMode m : allRenderModes()) {
    if (std::find(modes.begin(), modes.end(), m) == modes.end()) continue;
    if (m == RenderMode::Resample)
      for (int n : resampleN) p.columns.push_back({m, n});
    else
      p.columns.push_back({m, 0});
  }
  if (r.repeat < 1 || r.repeat > 1000)
    return Failure{kExitUsage, "--repeat: expected 1..1000 frames per cell"};
  if (r.warmup < 0 || r.warmup > 100)
    return Failure{kExitUsage, "--warmup: expected 0..100 frames per cell"};
  if (!(r.threshold >= 0.0 && r.threshold < 1.0))
    return Failure{kExitUsage, "--threshold: expected a per-pixel error in [0, 1)"};
  if (!(r.heatmapScale > 0.0 && r.heatmapScale <= 1.0))
    return Failure{kExitUsage, "--heatmap-scale: expected an error in (0, 1]"};
  if (r.threads < 0) return Failure{kExitUsage, "--threads: expected >= 0 (0 = all cores)"};
  if (r.step < 0.0) return Failure{kExitUsage, "--step: expected a world step >= 0 (0 = default)"};
  Result<IntegrationMethod> integration = parseIntegrationMethod(r.integration);
  if (!integration) return Failure{kExitUsage, "--integration: " + integration.error()};
  p.integration = *integration;
  if (!(r.fovDegrees > 0.0 && r.fovDegrees < 180.0))
    return Failure{kExitUsage, "--fov: expected degrees in (0, 180)"};
  if (r.panelSize != 0) {
    if (std::find(p.sizes.begin(), p.sizes.end(), r.panelSize) == p.sizes.end())
      return Failure{kExitUsage, "--panel-size " + std::to_string(r.panelSize) +
                                     " is not one of --sizes " + r.sizes};
    p.panelSize = r.panelSize;
  } else {
    p.panelSize = p.sizes.front();
    for (int s : p.sizes)
      if (s <= 512) p.panelSize = s;
  }
  p.lookup = r.proxyLookup == "nearest" ? ProxyLookupMode::Nearest : ProxyLookupMode::Blend;
  p.precompute.trace.facePoints = r.facePoints;
  p.precompute.threads = r.threads;
  p.precompute.progress = !r.quiet;
  p.precompute.generator = "xiray-bench " XIRAY_VERSION;
  if (r.clusters == "auto") {
    p.precompute.cluster.mode = ClusterMode::Auto;
  } else if (r.clusters == "none") {
    p.precompute.cluster.mode = ClusterMode::None;
  } else {
    int k = 0;
    if (!parseInt(r.clusters, k) || k < 1)
      return Failure{kExitUsage, "--clusters: expected a positive number, 'auto' or 'none', "
                                 "found '" + r.clusters + "'"};
    p.precompute.cluster.mode = ClusterMode::Fixed;
    p.precompute.cluster.clusters = static_cast<size_t>(k);
  }
  return std::nullopt;
}

}  // namespace xiray::bench
