// xiray-view: the interactive viewer (docs/design.md §9). A GLFW window with a Vulkan swapchain
// on the context the renderers share; the model rendered by a RenderSession in the chosen
// mode, shown under a Dear ImGui panel (mode, field, transfer-function editor, step, proxy
// lookup, precision, camera, screenshots, frame and GPU pass times).
//
// Mouse: left drag orbits, middle drag or shift + left drag pans, the wheel zooms. Keys
// (outside the panel): R reset view, S screenshot, P hide/show the panel, Q or Esc quit.
// While the view moves, frames are rendered at the interaction scale and refined when still.
// The reference mode renders still frames only, on CPU threads in the background (with a
// progress bar), and shows the GPU preview while the view moves.
//
// This file is the command line (options, checks, the window and the Viewer of viewer_app.h).
//
// Exit codes: 0 success, 1 runtime failure (no display or Vulkan device, unreadable input, a
// script action that fails), 2 usage error.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "formats/json_io.h"
#include "formats/model_io.h"
#include "tools/cli_common.h"
#include "tools/xiray_view/viewer_app.h"

namespace {

using namespace xiray;

bool parseSize(const std::string& text, int& w, int& h) {
  const auto x = text.find('x');
  if (x == std::string::npos) return false;
  try {
    size_t a = 0, b = 0;
    w = std::stoi(text.substr(0, x), &a);
    h = std::stoi(text.substr(x + 1), &b);
    return a == x && b == text.size() - x - 1 && w >= 16 && h >= 16 && w <= 8192 && h <= 8192;
  } catch (const std::exception&) {
    return false;
  }
}

int runViewer(const ViewRequest& r) {
  int width = 0, height = 0;
  if (!parseSize(r.size, width, height)) {
    std::fprintf(stderr, "xiray-view: --size: expected WxH with 16 <= W, H <= 8192, found '%s'\n",
                 r.size.c_str());
    return kExitUsage;
  }
  if (!(r.interactionScale > 0.0 && r.interactionScale <= 1.0)) {
    std::fprintf(stderr, "xiray-view: --interaction-scale: expected a value in (0, 1]\n");
    return kExitUsage;
  }
  if (!(r.frameBudgetMs >= 0.0 && std::isfinite(r.frameBudgetMs))) {
    std::fprintf(stderr, "xiray-view: --frame-budget: expected milliseconds >= 0, found %g\n",
                 r.frameBudgetMs);
    return kExitUsage;
  }
  RenderMode mode = r.cache.empty() ? RenderMode::Direct : RenderMode::Proxy;
  if (!r.mode.empty()) {
    auto m = parseRenderMode(r.mode);
    if (!m) {
      std::fprintf(stderr, "xiray-view: --mode: %s\n", m.error().c_str());
      return kExitUsage;
    }
    mode = *m;
  }
  if (mode == RenderMode::Proxy && r.cache.empty()) {
    std::fprintf(stderr, "xiray-view: --mode proxy needs --cache CACHE\n");
    return kExitUsage;
  }
  if (mode == RenderMode::Resample && r.grid.empty() && r.resampleSamples == 0) {
    std::fprintf(stderr, "xiray-view: --mode resample needs --grid GRID.h5 or --resample N\n");
    return kExitUsage;
  }
  if (!r.grid.empty() && r.resampleSamples != 0) {
    std::fprintf(stderr, "xiray-view: --grid and --resample exclude each other\n");
    return kExitUsage;
  }
  OrbitParameters orbit;
  if (auto message = parseOrbitOptions(r.orbit, "", orbit)) {
    std::fprintf(stderr, "xiray-view: %s\n", message->c_str());
    return kExitUsage;
  }
  if (!(r.fovDegrees > 0.0 && r.fovDegrees < 180.0)) {
    std::fprintf(stderr, "xiray-view: --fov: expected degrees in (0, 180)\n");
    return kExitUsage;
  }

  std::vector<ScriptAction> script;
  if (!r.script.empty()) {
    auto parsed = readScript(r.script);
    if (!parsed) {
      std::fprintf(stderr, "xiray-view: %s\n", parsed.error().c_str());
      return kExitFailure;
    }
    script = std::move(*parsed);
  }
  auto loaded = loadModel(r.model);
  if (!loaded) {
    std::fprintf(stderr, "xiray-view: %s\n", loaded.error().c_str());
    return kExitFailure;
  }
  const Model model = std::move(*loaded);
  if (model.elements.empty()) {
    std::fprintf(stderr, "xiray-view: model '%s' has no elements\n", r.model.c_str());
    return kExitFailure;
  }
  TransferFunction tf;
  if (auto preset = transferFunctionPreset(r.tf)) {
    tf = std::move(*preset);
  } else {
    auto file = readTransferFunction(r.tf);
    if (!file) {
      std::fprintf(stderr,
                   "xiray-view: --tf '%s' is neither a preset (%s) nor a readable file: %s\n",
                   r.tf.c_str(), preset.error().c_str(), file.error().c_str());
      return kExitFailure;
    }
    tf = std::move(*file);
  }
  OrbitController controller(model.bounds(), orbit, r.fovDegrees);
  if (!r.cameraFile.empty()) {
    auto camera = readCamera(r.cameraFile);
    if (!camera) {
      std::fprintf(stderr, "xiray-view: %s\n", camera.error().c_str());
      return kExitFailure;
    }
    controller.setCamera(*camera);
  }

  WindowOptions wo;
  wo.width = width;
  wo.height = height;
  wo.title = "xiray-view: " + model.name;
  wo.deviceName = r.device;
  auto window = ViewerWindow::create(wo);
  if (!window) {
    std::fprintf(stderr, "xiray-view: %s\n", window.error().c_str());
    return kExitFailure;
  }
  Viewer viewer(r, model, **window, std::move(script), controller, tf, mode);
  std::string field = r.field;
  if (field.empty()) field = model.fields.empty() ? "xi3" : model.fields.front().name;
  if (!viewer.initField(field)) {
    std::fprintf(stderr, "xiray-view: %s\n", viewer.error().c_str());
    return kExitUsage;
  }
  return viewer.run();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "xiray-view: the interactive viewer. Left drag orbits, middle or shift + left drag pans, "
      "the wheel zooms; keys R (reset view), S (screenshot), P (panel), Q or Esc (quit).\n"
      "  xiray-view MODEL [--cache CACHE] [--script FILE] [--mode MODE] [--field NAME] "
      "[--tf PRESET|FILE] [--size WxH]\n"
      "Exit codes: 0 ok, 1 runtime failure, 2 usage error."};
  ViewRequest r;
  std::string presets;
  for (const auto& p : transferFunctionPresetNames()) presets += (presets.empty() ? "" : ", ") + p;
  app.add_option("MODEL", r.model, modelSpecHelp())->required();
  app.add_option("--cache", r.cache,
                 "proxy cache (HDF5, from xiray-precompute); enables the "
                 "proxy mode, the default with a cache");
  auto* grid = app.add_option("--grid", r.grid, "resample grid (HDF5); enables the resample mode");
  app.add_option("--resample", r.resampleSamples,
                 "build an N-sample resample grid on first use "
                 "of the resample mode")
      ->excludes(grid);
  app.add_option("--script", r.script, "a script of timed actions (see docs/user-guide.md)");
  app.add_option("--mode", r.mode,
                 "first mode: reference, direct, proxy, resample (default: "
                 "proxy with --cache, else direct)");
  app.add_option("--field", r.field,
                 "scalar to render, as xiray-render --field (default: the "
                 "first field)");
  app.add_option("--tf", r.tf, "transfer function: a preset (" + presets + ") or a JSON file")
      ->capture_default_str();
  app.add_option("--size", r.size, "window size WxH (the full render size)")->capture_default_str();
  app.add_flag("--edges", r.edges, "draw the element boundaries over the volume (toggle in the "
                                   "panel)");
  app.add_option("--interaction-scale", r.interactionScale,
                 "render scale while the view moves, in (0, 1]: the first, which --frame-budget "
                 "then adapts")
      ->capture_default_str();
  app.add_option("--frame-budget", r.frameBudgetMs,
                 "while the view moves, the frame time in ms that the render scale adapts to "
                 "(0 = keep --interaction-scale)")
      ->capture_default_str();
  auto* camera = app.add_option("--camera", r.cameraFile, "initial camera JSON file");
  app.add_option("--orbit", r.orbit,
                 "initial orbit AZ,EL,DIST (as xiray-render; default "
                 "30,20,0)")
      ->excludes(camera);
  app.add_option("--fov", r.fovDegrees, "vertical field of view (degrees)")->capture_default_str();
  app.add_option("--step", r.step, "world sampling step (0 = diagonal / 512)")
      ->capture_default_str();
  std::string integration = "preintegrated";
  app.add_option("--integration", integration,
                 "classification: preintegrated or sampled (as xiray-render)")
      ->capture_default_str();
  app.add_option("--device", r.device, "Vulkan device: a substring of its name");
  app.add_option("--threads", r.threads, "CPU threads for the reference mode (0 = all)")
      ->capture_default_str();
  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  if (r.threads < 0 || r.step < 0.0) {
    std::fprintf(stderr, "xiray-view: --threads and --step must be >= 0\n");
    return kExitUsage;
  }
  Result<IntegrationMethod> method = parseIntegrationMethod(integration);
  if (!method) {
    std::fprintf(stderr, "xiray-view: --integration: %s\n", method.error().c_str());
    return kExitUsage;
  }
  r.integration = *method;
  return runViewer(r);
}
