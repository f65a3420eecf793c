#include "tools/inspect_cache.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "core/model_hash.h"
#include "formats/atomic_file.h"
#include "formats/image_io.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "precompute/proxy_precompute.h"
#include "precompute/proxy_trace.h"
#include "precompute/proxy_validate.h"
#include "tools/cli_common.h"

namespace xiray {

bool isProxyCachePath(const std::filesystem::path& path) { return isProxyCacheFile(path); }

namespace {

using nlohmann::json;

json errorsJson(const LookupErrors& e) {
  return {{"segments", e.segments},       {"fallbacks", e.fallbacks},
          {"fallback_rate", e.fallbackRate()}, {"samples", e.samples},
          {"max_xi_error", e.maxXi},      {"mean_xi_error", e.meanXi},
          {"max_world_error", e.maxWorld}, {"mean_world_error", e.meanWorld},
          {"max_world_error_relative", e.maxWorldRelative},
          {"segment_max_xi_error_p50", e.segmentQuantile(0.5)},
          {"segment_max_xi_error_p90", e.segmentQuantile(0.9)},
          {"segment_max_xi_error_p99", e.segmentQuantile(0.99)},
          {"fraction_within_1e-3", e.fractionWithin(1e-3)}};
}

/// Whether every error figure of `e` is finite. The max figures alone do not tell: std::max
/// drops a nan, the means and the per-segment values keep it.
bool finiteErrors(const LookupErrors& e) {
  for (double v : {e.maxXi, e.meanXi, e.maxWorld, e.meanWorld, e.maxWorldRelative})
    if (!std::isfinite(v)) return false;
  for (float v : e.segmentMaxXi)
    if (!std::isfinite(v)) return false;
  return true;
}

/// "element 3, 7 and 12" (1-based), at most `shown` of them named.
std::string elementList(const std::vector<int>& elements, size_t shown = 12) {
  std::string text = elements.size() == 1 ? "element " : "elements ";
  for (size_t i = 0; i < elements.size() && i < shown; ++i) {
    if (i > 0) text += i + 1 == elements.size() ? " and " : ", ";
    text += std::to_string(elements[i] + 1);
  }
  if (elements.size() > shown)
    text += ", … (" + std::to_string(elements.size() - shown) + " more)";
  return text;
}

void printErrors(const char* name, const LookupErrors& e) {
  std::printf("  %-8s segments %zu, fallback %.3f %%, ξ error max %.3g mean %.3g, world error "
              "max %.3g mean %.3g (max %.3g of the element diameter)\n",
              name, e.segments, 100.0 * e.fallbackRate(), e.maxXi, e.meanXi, e.maxWorld,
              e.meanWorld, e.maxWorldRelative);
  std::printf("  %-8s per-segment max ξ error p50 %.3g p90 %.3g p99 %.3g; %.2f %% of segments "
              "within 1e-3\n",
              "", e.segmentQuantile(0.5), e.segmentQuantile(0.9), e.segmentQuantile(0.99),
              100.0 * e.fractionWithin(1e-3));
}

/// Element E's valid proxy chords as VTK PolyData XML (ASCII): one polyline per proxy with
/// `samples` points, point data xi (the cached reconstruction) and deviation |δ|.
Status exportRays(const std::filesystem::path& path, const Model& model, const ProxyTable& t,
                  int e, int samples) {
  const Element& element = model.elements[e];
  const int p = t.pointsPerElement();
  std::vector<Eigen::Vector3d> points, xis;
  std::vector<double> deviation;
  std::vector<int> pairIn, pairOut;
  for (int a = 0; a < p; ++a)
    for (int b = 0; b < p; ++b) {
      if (a == b || t.clusterOf(e, a, b) == kInvalidProxy) continue;
      int fa, fb;
      double ua, va, ub, vb;
      proxyPointFaceUv(a, t.facePoints, fa, ua, va);
      proxyPointFaceUv(b, t.facePoints, fb, ub, vb);
      const ProxyCurve c =
          lookupProxyCurve(t, e, fa, {ua, va}, fb, {ub, vb}, ProxyLookupMode::Nearest);
      const Eigen::Vector3d xiA = faceXi(fa, ua, va), xiB = faceXi(fb, ub, vb);
      const Eigen::Vector3d xA = element.worldFromXi(xiA), xB = element.worldFromXi(xiB);
      const ProxySegmentBaseline line = proxySegmentBaseline(t, e, element, xiA, xiB, xA, xB);
      for (int s = 0; s < samples; ++s) {
        const double tt = static_cast<double>(s) / (samples - 1);
        points.push_back(xA + tt * (xB - xA));
        xis.push_back(proxyXi(c, line, tt, points.back()));
        deviation.push_back(proxyDeviation(c, tt).norm());
      }
      pairIn.push_back(a);
      pairOut.push_back(b);
    }
  const size_t lines = pairIn.size();
  std::ostringstream o;
  o.precision(9);
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" "
       "byte_order=\"LittleEndian\">\n<PolyData>\n<Piece NumberOfPoints=\""
    << points.size() << "\" NumberOfLines=\"" << lines << "\">\n<Points>\n"
    << "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& x : points) o << x[0] << ' ' << x[1] << ' ' << x[2] << '\n';
  o << "</DataArray>\n</Points>\n<PointData Vectors=\"xi\">\n"
    << "<DataArray type=\"Float64\" Name=\"xi\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& x : xis) o << x[0] << ' ' << x[1] << ' ' << x[2] << '\n';
  o << "</DataArray>\n<DataArray type=\"Float64\" Name=\"deviation\" format=\"ascii\">\n";
  for (double d : deviation) o << d << '\n';
  o << "</DataArray>\n</PointData>\n<CellData>\n"
    << "<DataArray type=\"Int32\" Name=\"point_in\" format=\"ascii\">\n";
  for (int v : pairIn) o << v << '\n';
  o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"point_out\" format=\"ascii\">\n";
  for (int v : pairOut) o << v << '\n';
  o << "</DataArray>\n</CellData>\n<Lines>\n"
    << "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (size_t i = 0; i < points.size(); ++i) o << i << (i % samples == size_t(samples - 1) ? '\n' : ' ');
  o << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (size_t l = 0; l < lines; ++l) o << (l + 1) * samples << '\n';
  o << "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return writeFileAtomically(path, o.str());
}

/// Histogram of log10 per-segment max ξ errors, blend (blue) and nearest (orange) side by side.
Image errorHistogram(const ValidationReport& v) {
  const int bins = 56, width = 800, height = 400, margin = 30;
  const double lo = -8.0, hi = 0.0;
  std::vector<double> counts[2] = {std::vector<double>(bins, 0.0), std::vector<double>(bins, 0.0)};
  const std::vector<float>* sets[2] = {&v.blend.segmentMaxXi, &v.nearest.segmentMaxXi};
  double top = 1.0;
  for (int s = 0; s < 2; ++s)
    for (float e : *sets[s]) {
      const double l = std::log10(std::max(static_cast<double>(e), 1e-300));
      const int b = std::clamp(static_cast<int>((l - lo) / (hi - lo) * bins), 0, bins - 1);
      top = std::max(top, ++counts[s][b]);
    }
  Image img(width, height, {1.0f, 1.0f, 1.0f, 1.0f});
  const Rgba colour[2] = {{0.2f, 0.4f, 0.8f, 1.0f}, {0.9f, 0.5f, 0.1f, 1.0f}};
  const double binWidth = static_cast<double>(width - 2 * margin) / bins;
  for (int s = 0; s < 2; ++s)
    for (int b = 0; b < bins; ++b) {
      const int h = static_cast<int>(counts[s][b] / top * (height - 2 * margin));
      const int x0 = margin + static_cast<int>(b * binWidth + s * binWidth / 2);
      const int x1 = margin + static_cast<int>(b * binWidth + (s + 1) * binWidth / 2) - 1;
      for (int x = x0; x <= x1; ++x)
        for (int y = height - margin - h; y < height - margin; ++y) img.at(x, y) = colour[s];
    }
  // Axis and decade ticks (10^-8 .. 10^0), and a red line at the 1e-3 target.
  for (int x = margin; x < width - margin; ++x) img.at(x, height - margin) = {0, 0, 0, 1};
  for (int d = 0; d <= 8; ++d) {
    const int x = margin + static_cast<int>(d * (width - 2 * margin) / 8.0);
    const bool target = d == 5;
    for (int y = target ? margin : height - margin; y < height - margin + 8; ++y)
      img.at(std::min(x, width - 1), y) = target ? Rgba{0.9f, 0.1f, 0.1f, 1.0f} : Rgba{0, 0, 0, 1};
  }
  return img;
}

}  // namespace

int inspectCacheMain(int argc, char** argv) {
  CLI::App app{"xiray-inspect CACHE: header, parameters, storage and per-element statistics of "
               "a proxy cache; with --model, validation of the lookup against Newton."};
  std::string cachePath, modelSpec, exportPath, plotPath;
  int validate = 0, element = -1, samples = 17, threads = 0;
  unsigned seed = 1;
  bool jsonOut = false, quiet = false;
  app.add_option("CACHE", cachePath, "proxy cache (.h5)")->required();
  app.add_option("--model", modelSpec, "the model the cache was computed for");
  app.add_option("--validate", validate, "random entry/exit pairs per element to validate; "
                                         "exit 1 where the errors are not finite")
      ->check(cli::NonNegative);
  app.add_option("--element", element, "element N for --export (1-based, file order, as in the "
                                        "element table)")
      ->check(cli::Positive);
  app.add_option("--export", exportPath, "write the element's proxy chords (.vtp)");
  app.add_option("--samples", samples, "points per exported chord")->check(CLI::Range(2, 1000));
  app.add_option("--plot", plotPath, "write a histogram of the validation errors (.png)");
  app.add_option("--seed", seed, "random seed of the validation pairs");
  app.add_option("--threads", threads, "worker threads (0 = all cores)")
      ->check(cli::NonNegative);
  app.add_flag("--json", jsonOut, "print every report as one JSON object");
  app.add_flag("--quiet,-q", quiet, "no progress bar");
  try {
    app.parse(argc, argv);
    if ((validate > 0 || !exportPath.empty()) && modelSpec.empty())
      throw CLI::ValidationError("--model", "--validate and --export need --model MODEL");
    if (!exportPath.empty() && element < 1)
      throw CLI::ValidationError("--element", "--export needs --element N");
    if (!plotPath.empty() && validate == 0)
      throw CLI::ValidationError("--plot", "--plot needs --validate N");
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  // Before any work: the outputs can be written.
  if (auto code = checkOutputs("xiray-inspect", {{"--export", exportPath}, {"--plot", plotPath}}))
    return *code;

  Model model;
  std::string expectedHash;
  if (!modelSpec.empty()) {
    auto m = loadModel(modelSpec);
    if (!m) {
      std::fprintf(stderr, "xiray-inspect: %s\n", m.error().c_str());
      return 1;
    }
    model = std::move(*m);
    expectedHash = modelGeometryHashString(model);
  }
  auto cache = readProxyCache(cachePath, expectedHash);
  if (!cache) {
    std::fprintf(stderr, "xiray-inspect: %s\n", cache.error().c_str());
    return 1;
  }
  const ProxyTable& t = *cache;
  auto storage = proxyCacheStorage(cachePath);
  if (!storage) {
    std::fprintf(stderr, "xiray-inspect: %s\n", storage.error().c_str());
    return 1;
  }
  if (element > t.elementCount) {
    std::fprintf(stderr, "xiray-inspect: --element %d: expected 1..%d (the cache has %d "
                         "elements), found %d\n",
                 element, t.elementCount, t.elementCount, element);
    return 2;
  }

  json j;
  j["cache"] = cachePath;
  j["header"] = {{"format", kProxyCacheFormat}, {"version", t.formatVersion},
                 {"model_hash", t.modelHash}, {"generator", t.generator},
                 {"created", t.created}};
  j["params"] = {{"face_points", t.facePoints}, {"control_points", t.controlPoints},
                 {"clusters", t.clusterCount()}, {"tolerance", t.tolerance},
                 {"baseline_degree", t.baselineDegree},
                 {"steps", t.steps}};
  size_t valid = 0, affine = 0;
  for (uint32_t c : t.cluster) valid += c != kInvalidProxy;
  for (uint8_t a : t.affine) affine += a;
  j["elements"] = t.elementCount;
  j["proxies"] = t.cluster.size();
  j["valid_proxies"] = valid;
  j["affine_elements"] = affine;
  json st = json::array();
  for (const auto& d : storage->datasets)
    st.push_back({{"name", d.name}, {"shape", d.shape}, {"type", d.type},
                  {"logical_bytes", d.logicalBytes}, {"stored_bytes", d.storedBytes}});
  j["storage"] = {{"file_bytes", storage->fileBytes}, {"datasets", st}};
  json per = json::array();
  for (int e = 0; e < t.elementCount; ++e) {
    json faces = json::array();
    for (int f = 0; f < 6; ++f)
      if (t.degenerate[e * 6 + f]) faces.push_back(f);
    const auto& s = t.stats[e];
    per.push_back({{"element", e + 1}, {"index", e}, {"affine", t.affine[e] != 0},
                   {"baseline", toString(t.baselineOf(e))}, {"degenerate_faces", faces},
                   {"fit_error", s.fitError}, {"cluster_error", s.clusterError},
                   {"invalid_fraction", s.invalidFraction}, {"seconds", s.seconds}});
  }
  j["per_element"] = per;

  if (!jsonOut) {
    std::printf("proxy cache    %s\n", cachePath.c_str());
    std::printf("format         %s version %d%s\n", kProxyCacheFormat, t.formatVersion,
                t.formatVersion < kProxyCacheVersion
                    ? " (older than this build's; xiray-precompute writes the current one)"
                    : "");
    std::printf("model hash     %s%s\n", t.modelHash.c_str(),
                expectedHash.empty() ? "" : " (matches the model)");
    std::printf("generator      %s, created %s\n", t.generator.c_str(), t.created.c_str());
    std::printf("parameters     k = %d, C = %d, K = %zu, tolerance = %g, M = %d, baseline "
                "degree %d\n",
                t.facePoints, t.controlPoints, t.clusterCount(), t.tolerance, t.steps,
                t.baselineDegree);
    std::printf("proxies        %zu, valid %zu (%.2f %%), affine elements %zu of %d\n",
                t.cluster.size(), valid, 100.0 * valid / std::max<size_t>(t.cluster.size(), 1),
                affine, t.elementCount);
    std::printf("storage        %llu bytes in the file\n",
                static_cast<unsigned long long>(storage->fileBytes));
    for (const auto& d : storage->datasets) {
      std::string shape;
      for (size_t i = 0; i < d.shape.size(); ++i) {
        if (i > 0) shape += "x";
        shape += std::to_string(d.shape[i]);
      }
      std::printf("  %-26s %-8s %-14s %12llu logical %12llu stored\n", d.name.c_str(),
                  d.type.c_str(), shape.c_str(), static_cast<unsigned long long>(d.logicalBytes),
                  static_cast<unsigned long long>(d.storedBytes));
    }
    std::fputs(formatProxyElementTable(t).c_str(), stdout);
  }

  std::vector<int> nonFinite;  ///< elements whose validation errors are nan or inf
  if (validate > 0) {
    if (static_cast<int>(model.elements.size()) != t.elementCount) {
      std::fprintf(stderr, "xiray-inspect: the model has %zu elements, the cache %d\n",
                   model.elements.size(), t.elementCount);
      return 1;
    }
    ValidationOptions vo;
    vo.pairsPerElement = validate;
    vo.seed = seed;
    vo.threads = threads;
    vo.progress = !quiet && !jsonOut;
    const ValidationReport v = validateProxyTable(model, t, vo);
    json elements = json::array();
    for (const auto& ev : v.elements)
      elements.push_back({{"element", ev.element + 1}, {"index", ev.element}, {"drawn", ev.drawn},
                          {"blend", errorsJson(ev.blend)}, {"nearest", errorsJson(ev.nearest)}});
    j["validation"] = {{"pairs_per_element", validate}, {"seed", seed},
                       {"blend", errorsJson(v.blend)}, {"nearest", errorsJson(v.nearest)},
                       {"per_element", elements}};
    if (!jsonOut) {
      std::printf("validation     %d pairs per element (seed %u), errors over %zu stations per "
                  "chord; fallback segments excluded\n",
                  validate, seed, traceStations(t.steps, t.controlPoints).size());
      printErrors("blend", v.blend);
      printErrors("nearest", v.nearest);
    }
    for (const auto& ev : v.elements)
      if (!finiteErrors(ev.blend) || !finiteErrors(ev.nearest)) nonFinite.push_back(ev.element);
    if (nonFinite.empty() && (!finiteErrors(v.blend) || !finiteErrors(v.nearest)))
      nonFinite.push_back(-1);
    if (!plotPath.empty()) {
      if (auto s = writePng(plotPath, errorHistogram(v)); !s) {
        std::fprintf(stderr, "xiray-inspect: %s\n", s.error().c_str());
        return 1;
      }
      j["plot"] = plotPath;
      if (!jsonOut)
        std::printf("plot           %s (log10 of per-segment max ξ error, 1e-8 .. 1; blue "
                    "blend, orange nearest, red line 1e-3)\n",
                    plotPath.c_str());
    }
  }
  if (!exportPath.empty()) {
    if (auto s = exportRays(exportPath, model, t, element - 1, samples); !s) {
      std::fprintf(stderr, "xiray-inspect: %s\n", s.error().c_str());
      return 1;
    }
    j["export"] = {{"element", element}, {"index", element - 1}, {"path", exportPath},
                   {"samples", samples}};
    if (!jsonOut) std::printf("exported       element %d chords to %s\n", element, exportPath.c_str());
  }
  if (jsonOut) std::printf("%s\n", j.dump(2).c_str());
  if (!nonFinite.empty()) {
    const bool named = nonFinite.front() >= 0;
    std::fprintf(stderr, "xiray-inspect: validation failed: the lookup errors are not finite (nan "
                         "or inf) %s%s; the cache holds non-finite values or does not belong to "
                         "this model\n",
                 named ? "in " : "over the whole model",
                 named ? elementList(nonFinite).c_str() : "");
    return 1;
  }
  return 0;
}

}  // namespace xiray
