// xiray-render: renders a model to a PNG (and a float image) in one of the rendering modes
// (docs/design.md §9, §10), or compares two images (--compare A B).
//
// Exit codes: 0 success, 1 runtime failure (a file that cannot be read, an output that cannot
// be written, a frame larger than the memory, a render that fails), 2 usage error (bad or
// missing options, a mode this tool does not offer).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/edges.h"
#include "core/integral.h"
#include "core/transfer_function.h"
#include "formats/image_io.h"
#include "formats/json_io.h"
#include "formats/model_io.h"
#include "runtime/reference_renderer.h"
#include "runtime/render_session.h"
#include "runtime/surface_renderer.h"
#include "tools/cli_common.h"

namespace {

using namespace xiray;


/// Everything the command line says about a render.
struct RenderRequest {
  std::string model;
  std::string mode = "reference";
  std::string field;
  std::string tf = "cool-warm";
  std::string tfName;
  std::string size = "512x512";
  std::string cameraFile;
  std::string orbit;
  std::string up = "0,0,1";
  double fovDegrees = 30.0;
  bool orthographic = false;
  double step = 0.0;
  std::string integration = "preintegrated";
  bool converged = false;
  double convergedTolerance = 1e-4;
  std::string out;
  std::string floatOut;
  std::string saveCamera;
  bool json = false;
  bool keepAlpha = false;
  int threads = 0;
  std::string background = "0,0,0";
  std::string cache;          ///< proxy: the proxy cache
  std::string grid;           ///< resample: a grid file
  int resampleSamples = 0;    ///< resample: build an N-sample grid on the fly (0 = use --grid)
  std::string proxyLookup = "blend";
  std::string precision;      ///< "", "float" or "double"
  std::string device;         ///< Vulkan device name (substring)
  std::string surface;        ///< --surface FIELD: colour-map FIELD on the surface
  std::string isolines;       ///< v1,v2,...
  std::string surfaceFaces = "exterior";
  double surfaceOpacity = 1.0;
  bool edges = false;         ///< draw the element boundaries over the volume
  std::string edgeColour = "1,1,1";
  double edgeOpacity = 0.8;
};

/// A prepared render: model, field, transfer function and camera resolved.
struct RenderJob {
  RenderMode mode = RenderMode::Reference;
  const Model* model = nullptr;
  ScalarFieldRef field;
  TransferFunction tf;
  Camera camera;
  int width = 0, height = 0;
  double step = 0.0;
  IntegrationMethod integration = IntegrationMethod::Preintegrated;
  int threads = 0;
  Eigen::Vector3d background{0, 0, 0};
  bool progress = true;
  std::optional<EdgeStyle> edges;  ///< --edges
  std::optional<ScalarFieldRef> surfaceField;  ///< --surface
  TransferFunction surfaceTf;                  ///< job.tf on the surface field's values
  SurfaceOptions surface;
};

/// Host memory a w × h frame takes at its peak: the float RGBA image, plus the larger of the
/// PNG's 8-bit RGBA rows and the PFM's float RGB buffer (written one after the other).
uint64_t frameBytes(int w, int h, const RenderRequest& r) {
  const uint64_t pixels = static_cast<uint64_t>(w) * static_cast<uint64_t>(h);
  const uint64_t encode = std::max<uint64_t>(r.out.empty() ? 0 : 4, r.floatOut.empty() ? 0 : 12);
  return pixels * (sizeof(Rgba) + encode);
}

std::string frameBytesExplained(const RenderRequest& r) {
  std::string text = std::to_string(sizeof(Rgba)) + " bytes per pixel float RGBA";
  if (!r.floatOut.empty())
    text += " + 12 for the PFM";
  else if (!r.out.empty())
    text += " + 4 for the PNG";
  return text;
}

/// A usage problem (exit 2) or a runtime failure (exit 1).
struct Failure {
  int code;
  std::string message;
};

std::optional<Failure> prepare(const RenderRequest& r, Model& model, RenderJob& job) {
  auto mode = parseRenderMode(r.mode);
  if (!mode) return Failure{kExitUsage, mode.error()};
  job.mode = *mode;
  if (r.mode == "proxy" && r.cache.empty())
    return Failure{kExitUsage, "--mode proxy needs --cache CACHE (written by xiray-precompute "
                               "MODEL --out CACHE)"};
  if (r.mode != "proxy" && !r.cache.empty())
    return Failure{kExitUsage, "--cache is read by --mode proxy only"};
  if (r.mode == "resample" && r.grid.empty() == (r.resampleSamples == 0))
    return Failure{kExitUsage, "--mode resample needs exactly one of --grid GRID.h5 (written by "
                               "xiray-precompute MODEL --resample N --resample-out GRID.h5) or "
                               "--resample N (build the grid now)"};
  if (r.mode != "resample" && (!r.grid.empty() || r.resampleSamples != 0))
    return Failure{kExitUsage, "--grid and --resample are for --mode resample only"};
  if (r.resampleSamples != 0 && (r.resampleSamples < 2 || r.resampleSamples > 4096))
    return Failure{kExitUsage, "--resample: expected 2..4096 samples on the longest axis, found " +
                                   std::to_string(r.resampleSamples)};
  if (r.mode == "reference" && r.precision == "float")
    return Failure{kExitUsage, "--precision float: the reference mode is double precision only"};
  if ((r.mode == "proxy" || r.mode == "resample") && r.precision == "double")
    return Failure{kExitUsage, "--precision double: the " + r.mode + " mode has float shaders "
                               "only (double is offered by --mode direct and --mode reference)"};
  std::vector<double> v;
  int w = 0, h = 0;
  {
    const auto x = r.size.find('x');
    std::vector<double> a, b;
    if (x == std::string::npos || !parseNumbers(r.size.substr(0, x), ',', 1, a) ||
        !parseNumbers(r.size.substr(x + 1), ',', 1, b) || a[0] != std::floor(a[0]) ||
        b[0] != std::floor(b[0]) || a[0] < 1 || b[0] < 1 || a[0] > 32768 || b[0] > 32768)
      return Failure{kExitUsage, "--size: expected WxH with 1 <= W, H <= 32768, found '" +
                                     r.size + "'"};
    w = static_cast<int>(a[0]);
    h = static_cast<int>(b[0]);
  }
  if (!parseNumbers(r.background, ',', 3, v))
    return Failure{kExitUsage, "--background: expected r,g,b, found '" + r.background + "'"};
  job.background = {v[0], v[1], v[2]};
  if (r.edges) {
    if (!parseNumbers(r.edgeColour, ',', 3, v) ||
        !std::all_of(v.begin(), v.end(), [](double c) { return c >= 0.0 && c <= 1.0; }))
      return Failure{kExitUsage,
                     "--edge-colour: expected r,g,b in [0, 1], found '" + r.edgeColour + "'"};
    if (!(r.edgeOpacity >= 0.0 && r.edgeOpacity <= 1.0))
      return Failure{kExitUsage, "--edge-opacity: expected a value in [0, 1], found " +
                                     formatNumber(r.edgeOpacity)};
    job.edges = EdgeStyle{{v[0], v[1], v[2]}, r.edgeOpacity};
  }
  OrbitParameters orbit;
  if (auto message = parseOrbitOptions(r.orbit, r.up, orbit))
    return Failure{kExitUsage, *message};
  if (!(r.fovDegrees > 0.0 && r.fovDegrees < 180.0))
    return Failure{kExitUsage, "--fov: expected degrees in (0, 180)"};
  if (!(std::isfinite(r.step) && r.step >= 0.0))
    return Failure{kExitUsage, "--step: expected a finite world step >= 0 (0 = default), found " +
                                   formatNumber(r.step)};
  Result<IntegrationMethod> integration = parseIntegrationMethod(r.integration);
  if (!integration) return Failure{kExitUsage, "--integration: " + integration.error()};
  job.integration = *integration;
  if (r.converged && r.mode != "reference")
    return Failure{kExitUsage, "--converged: only the reference mode refines its step (found "
                               "--mode " + r.mode + ")"};
  if (!(r.convergedTolerance > 0.0 && r.convergedTolerance < 1.0))
    return Failure{kExitUsage, "--converged-tolerance: expected an RMSE in (0, 1), found " +
                                   formatNumber(r.convergedTolerance)};

  // Before any work: every output can be written, and the frame fits into memory.
  for (const auto& [option, path] : {std::pair{"--out", r.out}, std::pair{"--float", r.floatOut},
                                     std::pair{"--save-camera", r.saveCamera}})
    if (!path.empty())
      if (auto s = checkOutputPath(path); !s)
        return Failure{kExitFailure, std::string(option) + ": " + s.error()};
  if (auto s = checkHostMemory(frameBytes(w, h, r), "--size " + r.size + ": the frame (" +
                                                         frameBytesExplained(r) + ")");
      !s)
    return Failure{kExitFailure, s.error()};

  auto loaded = loadModel(r.model);
  if (!loaded) return Failure{kExitFailure, loaded.error()};
  model = std::move(*loaded);
  if (model.elements.empty())
    return Failure{kExitFailure, "model '" + r.model + "' has no elements"};
  std::string fieldSpec = r.field;
  if (fieldSpec.empty()) fieldSpec = model.fields.empty() ? "xi3" : model.fields.front().name;
  auto field = resolveScalarField(model, fieldSpec);
  if (!field) return Failure{kExitUsage, "--field: " + field.error()};

  auto preset = transferFunctionPreset(r.tf);
  if (preset) {
    job.tf = std::move(*preset);
  } else {
    auto file = readTransferFunction(r.tf, r.tfName);
    if (!file)
      return Failure{kExitFailure, "--tf '" + r.tf + "' is neither a preset (" +
                                       preset.error() + ") nor a readable file: " + file.error()};
    job.tf = std::move(*file);
  }
  if (!r.surface.empty()) {
    auto surfaceField = resolveScalarField(model, r.surface);
    if (!surfaceField) return Failure{kExitUsage, "--surface: " + surfaceField.error()};
    job.surfaceField = *surfaceField;
    auto faces = parseSurfaceFaces(r.surfaceFaces);
    if (!faces) return Failure{kExitUsage, "--surface-faces: " + faces.error()};
    job.surface.face = *faces;
    std::vector<double> iso;
    const size_t isoCount = 1 + std::count(r.isolines.begin(), r.isolines.end(), ',');
    if (!r.isolines.empty() && !parseNumbers(r.isolines, ',', isoCount, iso))
      return Failure{kExitUsage, "--isolines: expected field values v1,v2,..., found '" +
                                     r.isolines + "'"};
    job.surface.isolines = iso;
    if (!(r.surfaceOpacity >= 0.0 && r.surfaceOpacity <= 1.0))
      return Failure{kExitUsage, "--surface-opacity: expected a value in [0, 1], found " +
                                     formatNumber(r.surfaceOpacity)};
    job.surface.opacity = r.surfaceOpacity;
    job.surface.threads = r.threads;
    job.surfaceTf = job.tf;
    if (job.surfaceTf.rescale) {
      auto range = scalarFieldRange(model, *surfaceField);
      if (!range) return Failure{kExitFailure, "--surface: " + range.error()};
      job.surfaceTf = job.surfaceTf.rescaledTo(range->first, range->second);
    }
  }
  if (!r.cameraFile.empty()) {
    auto camera = readCamera(r.cameraFile);
    if (!camera) return Failure{kExitFailure, camera.error()};
    job.camera = *camera;
  } else {
    job.camera = orbitCamera(model.bounds(), orbit, r.fovDegrees, r.orthographic);
  }
  job.model = &model;
  job.field = *field;
  job.width = w;
  job.height = h;
  job.step = r.step;
  job.threads = r.threads;
  return std::nullopt;
}

int runRender(const RenderRequest& r) {
  Model model;
  RenderJob job;
  job.progress = !r.json;
  if (auto f = prepare(r, model, job)) {
    std::fprintf(stderr, "xiray-render: %s\n", f->message.c_str());
    return f->code;
  }
  if (!r.saveCamera.empty()) {
    if (auto s = writeCamera(r.saveCamera, job.camera); !s) {
      std::fprintf(stderr, "xiray-render: %s\n", s.error().c_str());
      return kExitFailure;
    }
  }
  RenderSessionOptions so;
  so.cachePath = r.cache;
  so.gridPath = r.grid;
  so.resampleSamples = r.resampleSamples;
  so.deviceName = r.device;
  so.applicationName = "xiray-render";
  so.threads = r.threads;
  so.progress = job.progress;
  RenderSession session(*job.model, job.field, so);
  FrameSettings fs;
  fs.camera = job.camera;
  fs.width = job.width;
  fs.height = job.height;
  fs.transferFunction = job.tf;
  fs.step = job.step;
  fs.integration = job.integration;
  fs.converged = r.converged;
  fs.convergedTolerance = r.convergedTolerance;
  fs.background = job.background;
  fs.lookup = r.proxyLookup == "nearest" ? ProxyLookupMode::Nearest : ProxyLookupMode::Blend;
  fs.doublePrecision = r.mode == "direct" && r.precision == "double";
  auto outcome = session.render(job.mode, fs);
  if (!outcome) {
    std::fprintf(stderr, "xiray-render: %s\n", outcome.error().c_str());
    return kExitFailure;
  }
  if (job.surfaceField)
    drawSurface(outcome->image, *job.model, *job.surfaceField, job.surfaceTf, job.camera,
                job.surface);
  if (job.edges)
    drawEdges(outcome->image, *job.model, modelEdges(*job.model), job.camera, *job.edges);
  // The PFM holds r, g, b only; it is written first, so that the PNG's alpha can be set in
  // place (a copy of the frame would double its memory).
  if (!r.floatOut.empty())
    if (auto s = writePfm(r.floatOut, outcome->image); !s) {
      std::fprintf(stderr, "xiray-render: %s\n", s.error().c_str());
      return kExitFailure;
    }
  // The colour is already composited over the background, so the PNG is opaque unless the
  // accumulated opacity is asked for as its alpha channel.
  if (!r.out.empty()) {
    Image& png = outcome->image;
    if (!r.keepAlpha)
      for (auto& p : png.pixels()) p.a = 1.0f;
    if (auto s = writeImage(r.out, png); !s) {
      std::fprintf(stderr, "xiray-render: %s\n", s.error().c_str());
      return kExitFailure;
    }
  }
  const FrameOutcome& o = *outcome;
  if (r.json) {
    nlohmann::json j;
    j["mode"] = r.mode;
    j["model"] = r.model;
    j["field"] = job.field.label;
    j["transferFunction"] = job.tf.name;
    j["width"] = job.width;
    j["height"] = job.height;
    j["precision"] = r.mode == "reference" || fs.doublePrecision ? "double" : "float";
    j["seconds"] = o.seconds;
    j["setupSeconds"] = session.setupSeconds(job.mode);
    j["warmupSeconds"] = session.warmupSeconds(job.mode);
    if (!o.device.empty()) j["device"] = o.device;
    for (const auto& [name, value] : o.counters) j[name] = value;
    nlohmann::json gpu = nlohmann::json::object();
    for (const PassTiming& p : o.passes) gpu[p.name] = p.milliseconds;
    j["gpuMs"] = gpu;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::string line = r.mode + " " + std::to_string(job.width) + "x" +
                       std::to_string(job.height) + ": ";
    char text[64];
    std::snprintf(text, sizeof(text), "%.3f s", o.seconds);
    line += text;
    for (const auto& [name, value] : o.counters) {
      line += ", " + name + " ";
      if (value.is_string())
        line += value.get<std::string>();
      else if (value.is_number_float()) {
        std::snprintf(text, sizeof(text), "%.4g", value.get<double>());
        line += text;
      } else {
        line += value.dump();
      }
    }
    if (!o.passes.empty()) {
      line += "; GPU";
      for (const PassTiming& p : o.passes) {
        std::snprintf(text, sizeof(text), " %s %.3f ms", p.name.c_str(), p.milliseconds);
        line += text;
      }
    }
    if (!o.device.empty()) line += " on " + o.device;
    // The one-off costs, apart from the frame: context, upload, cache read or grid build, and
    // the warm-up frame in which the driver compiles the shaders.
    std::snprintf(text, sizeof(text), "; setup %.3f s (warm-up frame %.3f s)",
                  session.setupSeconds(job.mode), session.warmupSeconds(job.mode));
    line += text;
    std::printf("%s\n", line.c_str());
  }
  return kExitOk;
}

int runCompare(const std::vector<std::string>& files, const std::string& out, double threshold,
               double scale, bool json) {
  if (auto code = checkOutputs("xiray-render", {{"--out", out}})) return *code;
  auto a = readImage(files[0]);
  if (!a) {
    std::fprintf(stderr, "xiray-render: %s\n", a.error().c_str());
    return kExitFailure;
  }
  auto b = readImage(files[1]);
  if (!b) {
    std::fprintf(stderr, "xiray-render: %s\n", b.error().c_str());
    return kExitFailure;
  }
  if (a->width() != b->width() || a->height() != b->height()) {
    std::fprintf(stderr, "xiray-render: cannot compare '%s' (%dx%d) with '%s' (%dx%d): sizes differ\n",
                 files[0].c_str(), a->width(), a->height(), files[1].c_str(), b->width(),
                 b->height());
    return kExitFailure;
  }
  const ImageDifference d = compareImages(*a, *b, threshold);
  const double heatScale = scale > 0.0 ? scale : (d.maxAbsError > 0.0 ? d.maxAbsError : 1.0);
  if (!out.empty())
    if (auto s = writePng(out, differenceHeatmap(*a, *b, heatScale)); !s) {
      std::fprintf(stderr, "xiray-render: %s\n", s.error().c_str());
      return kExitFailure;
    }
  if (json) {
    nlohmann::json j;
    j["a"] = files[0];
    j["b"] = files[1];
    j["width"] = a->width();
    j["height"] = a->height();
    j["rmse"] = d.rmse;
    j["psnr"] = std::isinf(d.psnr) ? nlohmann::json("inf") : nlohmann::json(d.psnr);
    j["maxAbsError"] = d.maxAbsError;
    j["threshold"] = d.threshold;
    j["fractionAboveThreshold"] = d.fractionAboveThreshold;
    j["heatmapScale"] = heatScale;
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("RMSE %.6g, PSNR %.2f dB, max |A-B| %.6g, %.4f%% of pixels above %.4g "
                "(heatmap scale %.4g)\n",
                d.rmse, d.psnr, d.maxAbsError, 100.0 * d.fractionAboveThreshold, d.threshold,
                heatScale);
  }
  return kExitOk;
}

/// Runs `work`; an allocation that fails anyway (the memory check is an estimate, and other
/// processes allocate too) ends in a message and exit 1 instead of an abort.
template <typename Work>
int guardMemory(Work&& work) {
  try {
    return work();
  } catch (const std::bad_alloc&) {
    const MemoryBudget budget = hostMemoryBudget();
    std::fprintf(stderr, "xiray-render: out of memory (std::bad_alloc); %s can be used (%s): "
                         "try a smaller --size\n",
                 budget.bytes ? formatByteCount(budget.bytes).c_str() : "an unknown amount",
                 budget.bytes ? budget.source.c_str() : "nothing could be read");
    return kExitFailure;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "xiray-render: render a finite element model by direct volume rendering in material "
      "coordinates, or compare two images.\n"
      "  xiray-render MODEL --mode reference|direct|proxy|resample --field NAME --tf PRESET|FILE "
      "--size WxH (--camera FILE | --orbit AZ,EL,DIST) --out image.png [--float image.pfm] "
      "[--cache CACHE] [--grid GRID.h5 | --resample N] [--device NAME]\n"
      "  xiray-render --compare A B [--out diff.png] [--threshold T]\n"
      "Exit codes: 0 ok, 1 runtime failure, 2 usage error."};
  RenderRequest r;
  std::vector<std::string> compare;
  double threshold = 1.0 / 255.0, scale = 0.0;
  std::string presets;
  for (const auto& p : transferFunctionPresetNames()) presets += (presets.empty() ? "" : ", ") + p;

  app.add_option("MODEL", r.model, modelSpecHelp());
  app.add_option("--mode", r.mode, "rendering mode: reference (CPU, double, exact), direct "
                                   "(GPU, Newton per sample), proxy (GPU, proxy rays; needs "
                                   "--cache), resample (GPU, world grid; needs --grid or "
                                   "--resample N)")
      ->capture_default_str();
  app.add_option("--field", r.field, "scalar to render: NAME, NAME[i], NAME.COMPONENT, "
                                     "NAME:magnitude, xi1, xi2, xi3, detJ (default: the first "
                                     "field)");
  app.add_option("--tf", r.tf, "transfer function: a preset (" + presets +
                                   ") or a JSON file (ours or a ParaView preset export)")
      ->capture_default_str();
  app.add_option("--tf-name", r.tfName, "preset name inside a ParaView preset file");
  app.add_option("--size", r.size, "image size WxH")->capture_default_str();
  auto* cameraOpt = app.add_option("--camera", r.cameraFile, "camera JSON file");
  app.add_option("--orbit", r.orbit, "orbit camera AZ,EL,DIST in degrees, degrees and world units "
                                     "around the bounding-box centre (DIST 0 = fit); default "
                                     "30,20,0")
      ->excludes(cameraOpt);
  app.add_option("--up", r.up, "orbit up axis x,y,z")->capture_default_str();
  app.add_option("--fov", r.fovDegrees, "orbit vertical field of view (degrees, in (0, 180))")
      ->capture_default_str();
  app.add_flag("--ortho", r.orthographic, "orthographic orbit camera");
  app.add_option("--save-camera", r.saveCamera, "write the camera used to this JSON file");
  app.add_option("--step", r.step, "world sampling step Δ (0 = bounding-box diagonal / 512)")
      ->check(cli::NonNegative)
      ->capture_default_str();
  app.add_option("--integration", r.integration,
                 "classification: preintegrated (the transfer function integrated exactly "
                 "between samples, for a field linear between them: no rings on narrow bands) "
                 "or sampled (the transfer function at each sample)")
      ->capture_default_str();
  app.add_flag("--converged", r.converged,
               "reference mode: halve the step from --step until the image changes by an RMSE "
               "below --converged-tolerance (at most 6 halvings; the step reached is printed)");
  app.add_option("--converged-tolerance", r.convergedTolerance,
                 "--converged: the RMSE between successive images that ends the refinement")
      ->capture_default_str();
  app.add_option("--out", r.out, "output PNG (8-bit RGBA); with --compare: the heatmap PNG");
  app.add_option("--float", r.floatOut, "output float image (PFM, RGB float32)");
  app.add_flag("--json", r.json, "print the statistics as one JSON object");
  app.add_flag("--keep-alpha", r.keepAlpha, "write the accumulated opacity A as the PNG's alpha "
                                            "(default: opaque; the colour is composited over "
                                            "--background either way)");
  app.add_option("--threads", r.threads, "worker threads (0 = all cores)")
      ->check(cli::NonNegative)
      ->capture_default_str();
  app.add_option("--surface", r.surface, "colour-map this field (as --field) with --tf on the "
                                         "model's surface, drawn over the volume at "
                                         "--surface-opacity (1: instead of it)");
  app.add_option("--isolines", r.isolines, "--surface: isolines at these field values v1,v2,...");
  app.add_option("--surface-faces", r.surfaceFaces, "--surface: the faces: exterior, or one "
                                                    "face set of it, xiN=0 or xiN=1 (the "
                                                    "heart's xi3=0 is its endocardium)")
      ->capture_default_str();
  app.add_option("--surface-opacity", r.surfaceOpacity, "--surface: its opacity over the "
                                                        "volume, in [0, 1]")
      ->capture_default_str();
  app.add_flag("--edges", r.edges, "draw the element boundaries (every element's curved "
                                   "edges, shared ones once) over the volume, into --out and "
                                   "--float");
  app.add_option("--edge-colour", r.edgeColour, "--edges: their colour r,g,b in [0, 1]")
      ->capture_default_str();
  app.add_option("--edge-opacity", r.edgeOpacity, "--edges: their opacity over the volume, "
                                                  "in [0, 1]")
      ->capture_default_str();
  app.add_option("--background", r.background, "background colour r,g,b in [0, 1]")
      ->capture_default_str();
  app.add_option("--cache", r.cache, "proxy mode: the proxy cache (HDF5, from xiray-precompute; "
                                     "its model hash must match MODEL)");
  auto* gridOpt = app.add_option("--grid", r.grid, "resample mode: the grid file (HDF5, from "
                                                   "xiray-precompute --resample N "
                                                   "--resample-out GRID.h5)");
  app.add_option("--resample", r.resampleSamples, "resample mode: build an N-sample grid (N on "
                                                  "the longest axis, cubic voxels) now instead "
                                                  "of reading --grid")
      ->excludes(gridOpt);
  app.add_option("--proxy-lookup", r.proxyLookup, "proxy mode: blend (16-proxy multilinear) or "
                                                  "nearest (the seed's; shows seams)")
      ->check(CLI::IsMember({"blend", "nearest"}))
      ->capture_default_str();
  app.add_option("--precision", r.precision, "float or double: direct has both (double needs a "
                                             "device with shaderFloat64), reference is double, "
                                             "proxy and resample are float; default: the mode's "
                                             "own")
      ->check(CLI::IsMember({"float", "double"}));
  app.add_option("--device", r.device, "Vulkan device: a substring of its name (default: "
                                       "discrete, else integrated GPU, else lavapipe)");
  app.add_option("--compare", compare, "compare two images (PNG or PFM): RMSE, PSNR, max error, "
                                       "fraction above --threshold, heatmap to --out")
      ->expected(2);
  app.add_option("--threshold", threshold, "per-pixel error threshold for --compare")
      ->check(cli::NonNegative)
      ->capture_default_str();
  app.add_option("--scale", scale, "error mapped to white in the heatmap (0 = the max error)")
      ->check(cli::NonNegative)
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  if (!compare.empty()) {
    if (!r.model.empty()) {
      std::fprintf(stderr, "xiray-render: --compare takes two images and no MODEL\n");
      return kExitUsage;
    }
    if (!(std::isfinite(threshold) && threshold >= 0.0) ||
        !(std::isfinite(scale) && scale >= 0.0)) {
      std::fprintf(stderr, "xiray-render: --threshold and --scale must be finite and >= 0\n");
      return kExitUsage;
    }
    return guardMemory([&] { return runCompare(compare, r.out, threshold, scale, r.json); });
  }
  if (r.model.empty()) {
    std::fprintf(stderr, "xiray-render: a MODEL is required (or --compare A B); see --help\n");
    return kExitUsage;
  }
  if (r.out.empty() && r.floatOut.empty()) {
    std::fprintf(stderr, "xiray-render: expected --out and/or --float\n");
    return kExitUsage;
  }
  if (r.threads < 0) {
    std::fprintf(stderr, "xiray-render: --threads must be >= 0\n");
    return kExitUsage;
  }
  return guardMemory([&] { return runRender(r); });
}
