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
// Exit codes: 0 success, 1 runtime failure (no display or Vulkan device, unreadable input, a
// script action that fails), 2 usage error.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_stdlib.h>

#include <CLI/CLI.hpp>

#include "core/camera.h"
#include "core/transfer_function.h"
#include "formats/image_io.h"
#include "formats/json_io.h"
#include "formats/model_io.h"
#include "runtime/reference_renderer.h"
#include "runtime/render_session.h"
#include "tools/cli_common.h"
#include "tools/xiray_view/viewer_orbit.h"
#include "tools/xiray_view/viewer_reference.h"
#include "tools/xiray_view/viewer_script.h"
#include "tools/xiray_view/viewer_tf_editor.h"
#include "tools/xiray_view/viewer_window.h"

namespace {

using namespace xiray;
using Clock = std::chrono::steady_clock;

/// What the command line asks for.
struct ViewRequest {
  std::string model;
  std::string cache;
  std::string grid;
  int resampleSamples = 0;
  std::string script;
  std::string mode;  ///< empty: proxy with --cache, else direct
  std::string field;
  std::string tf = "cool-warm";
  std::string size = "1024x768";
  double interactionScale = 0.5;
  std::string cameraFile;
  std::string orbit;
  double fovDegrees = 30.0;
  double step = 0.0;
  std::string device;
  int threads = 0;
};

/// The field choices of the panel: a field (or a derived quantity) and a component.
struct FieldChoice {
  int field = -1;       ///< index into Model::fields, -1 = derived
  std::string derived;  ///< "xi1", "xi2", "xi3", "detJ"
  int component = -1;   ///< vector fields: -1 = magnitude
};

std::string fieldSpec(const Model& model, const FieldChoice& c) {
  if (c.field < 0) return c.derived;
  const Field& f = model.fields[c.field];
  if (f.components == 1) return f.name;
  if (c.component < 0) return f.name + ":magnitude";
  return f.name + "[" + std::to_string(c.component) + "]";
}

double secondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

class Viewer {
 public:
  Viewer(const ViewRequest& request, const Model& model, ViewerWindow& window,
         std::vector<ScriptAction> script, OrbitController orbit, TransferFunction tf,
         RenderMode mode)
      : request_(request),
        model_(model),
        window_(window),
        script_(std::move(script)),
        orbit_(std::move(orbit)),
        reference_(model),
        mode_(mode),
        previewMode_(request.cache.empty() ? RenderMode::Direct : RenderMode::Proxy),
        interactionScale_(request.interactionScale) {
    settings_.transferFunction = std::move(tf);
    settings_.step = request.step;
  }

  /// Sets the first field; false with error() set when it does not resolve.
  bool initField(const std::string& spec);
  /// The event loop; returns the exit code.
  int run();
  const std::string& error() const { return error_; }

 private:
  bool setField(const std::string& spec);
  bool modeAvailable(RenderMode m) const;
  void handleInput();
  void drawPanel();
  void renderIfNeeded(bool interacting);
  bool ready() const {
    return shown_.version == version_ && shown_.full &&
           (mode_ != RenderMode::Reference || shown_.reference || !error_.empty());
  }
  /// Runs the due script actions; false = stop with exit code exitCode_.
  bool runScript(double t);
  Status execute(const ScriptAction& a);
  Status writeScreenshot(const std::string& path) const;
  void changed() { ++version_; }
  void fail(const std::string& message) {
    std::fprintf(stderr, "xiray-view: %s\n", message.c_str());
    exitCode_ = kExitFailure;
    quit_ = true;
  }

  const ViewRequest& request_;
  const Model& model_;
  ViewerWindow& window_;
  std::vector<ScriptAction> script_;
  size_t nextAction_ = 0;
  OrbitController orbit_;
  std::unique_ptr<RenderSession> session_;
  BackgroundReference reference_;
  TransferFunctionEditor editor_;
  FrameSettings settings_;
  FieldChoice fieldChoice_;
  RenderMode mode_;
  RenderMode previewMode_;
  bool doublePrecision_ = false;
  double interactionScale_;
  long version_ = 0;
  struct Shown {
    Image image;
    long version = -1;
    bool full = false;
    bool reference = false;
    int windowWidth = 0, windowHeight = 0;
    RenderMode mode = RenderMode::Direct;
    double renderMs = 0.0;
    std::vector<PassTiming> passes;
  } shown_;
  std::string error_;
  std::string status_;
  bool showPanel_ = true;
  bool quit_ = false;
  int exitCode_ = kExitOk;
  Clock::time_point lastInteraction_{};
  Clock::time_point referenceStart_{};
  double frameMs_ = 0.0;  ///< smoothed frame time
  int screenshotCount_ = 0;
  std::string screenshotPath_ = "xiray-view.png";
  std::string cameraPath_ = "camera.json";
  std::string windowShotPath_;  ///< a window capture requested
  int windowShotDelay_ = 0;     ///< frames to wait before it
  // spin (script): frames left, degrees per frame, full size or not, and the tallies.
  int spinLeft_ = 0, spinFrames_ = 0;
  double spinDegrees_ = 0.0;
  bool spinFull_ = false;
  double spinFrameSeconds_ = 0.0, spinRenderSeconds_ = 0.0;
  std::vector<PassTiming> spinPasses_;
  int spinWidth_ = 0, spinHeight_ = 0;
};

bool Viewer::initField(const std::string& spec) {
  RenderSessionOptions so;
  so.cachePath = request_.cache;
  so.gridPath = request_.grid;
  if (request_.resampleSamples > 0) so.resampleSamples = request_.resampleSamples;
  so.deviceName = request_.device;
  so.applicationName = "xiray-view";
  so.threads = request_.threads;
  so.progress = false;
  so.context = &window_.context();
  auto ref = resolveScalarField(model_, spec);
  if (!ref) {
    error_ = "--field: " + ref.error();
    return false;
  }
  session_ = std::make_unique<RenderSession>(model_, *ref, so);
  return setField(spec);
}

bool Viewer::setField(const std::string& spec) {
  auto ref = resolveScalarField(model_, spec);
  if (!ref) {
    error_ = ref.error();
    return false;
  }
  if (session_->field().label != ref->label) session_->setField(*ref);
  // The panel's choice follows the spec.
  fieldChoice_ = {};
  if (ref->kind == ScalarFieldRef::Kind::Xi ||
      ref->kind == ScalarFieldRef::Kind::JacobianDeterminant) {
    fieldChoice_.derived =
        ref->kind == ScalarFieldRef::Kind::Xi ? "xi" + std::to_string(ref->component + 1) : "detJ";
  } else {
    fieldChoice_.field = ref->field;
    fieldChoice_.component =
        ref->kind == ScalarFieldRef::Kind::FieldMagnitude ? -1 : ref->component;
  }
  auto range = scalarFieldRange(model_, *ref);
  if (range) {
    editor_.setField(range->first, range->second,
                     fieldHistogram(model_, *ref, range->first, range->second, 64));
  }
  changed();
  return true;
}

bool Viewer::modeAvailable(RenderMode m) const {
  switch (m) {
    case RenderMode::Proxy: return !request_.cache.empty();
    case RenderMode::Resample: return !request_.grid.empty() || request_.resampleSamples > 0;
    default: return true;
  }
}

void Viewer::handleInput() {
  ImGuiIO& io = ImGui::GetIO();
  bool moved = false;
  if (!io.WantCaptureMouse) {
    const ImVec2 d = io.MouseDelta;
    const bool hasDelta = (d.x != 0.0f || d.y != 0.0f) && std::isfinite(d.x) && std::isfinite(d.y);
    if (hasDelta && ((io.MouseDown[0] && io.KeyShift) || io.MouseDown[2])) {
      orbit_.pan(d.x, d.y, window_.height());
      moved = true;
    } else if (hasDelta && io.MouseDown[0]) {
      orbit_.orbit(-0.4 * d.x, 0.4 * d.y);
      moved = true;
    }
    if (io.MouseWheel != 0.0f) {
      orbit_.zoom(std::pow(0.9, io.MouseWheel));
      moved = true;
    }
  }
  if (!io.WantCaptureKeyboard) {
    if (ImGui::IsKeyPressed(GLFW_KEY_R, false)) {
      orbit_.reset();
      moved = true;
    }
    if (ImGui::IsKeyPressed(GLFW_KEY_P, false)) showPanel_ = !showPanel_;
    if (ImGui::IsKeyPressed(GLFW_KEY_Q, false) || ImGui::IsKeyPressed(GLFW_KEY_ESCAPE, false))
      quit_ = true;
    if (ImGui::IsKeyPressed(GLFW_KEY_S, false)) {
      const std::string path = "xiray-view-" + std::to_string(++screenshotCount_) + ".png";
      auto s = writeScreenshot(path);
      status_ = s ? "wrote " + path : s.error();
    }
  }
  if (moved) {
    lastInteraction_ = Clock::now();
    changed();
  }
}

Status Viewer::writeScreenshot(const std::string& path) const {
  if (shown_.image.empty()) return Error{"screenshot '" + path + "': nothing rendered yet"};
  // As xiray-render writes it: the colour over the background, opaque.
  Image png = shown_.image;
  for (auto& p : png.pixels()) p.a = 1.0f;
  return writePng(path, png);
}

void Viewer::drawPanel() {
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowBgAlpha(0.85f);
  ImGui::Begin("xiray-view", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::PushItemWidth(250.0f);
  ImGui::Text("%s  (%zu elements)", model_.name.c_str(), model_.elements.size());
  ImGui::TextDisabled("%s", window_.context().describe().c_str());
  ImGui::Text("%.3g fps (%.1f ms/frame)", frameMs_ > 0.0 ? 1000.0 / frameMs_ : 0.0, frameMs_);
  if (!shown_.image.empty()) {
    ImGui::Text("%s %dx%d%s: %.1f ms", toString(shown_.mode), shown_.image.width(),
                shown_.image.height(), shown_.full ? "" : " (moving)", shown_.renderMs);
    for (const PassTiming& p : shown_.passes)
      ImGui::Text("  GPU %-10s %8.2f ms", p.name.c_str(), p.milliseconds);
  }

  // Mode.
  if (ImGui::BeginCombo("mode", toString(mode_))) {
    for (RenderMode m : allRenderModes()) {
      ImGui::BeginDisabled(!modeAvailable(m));
      if (ImGui::Selectable(toString(m), m == mode_) && m != mode_) {
        mode_ = m;
        changed();
      }
      ImGui::EndDisabled();
    }
    ImGui::EndCombo();
  }
  if (mode_ == RenderMode::Reference) {
    if (reference_.running()) {
      ImGui::ProgressBar(static_cast<float>(reference_.progress()), ImVec2(-1, 0));
    } else {
      ImGui::TextDisabled(shown_.reference ? "reference frame done"
                                           : "reference renders when the view is still");
    }
  }

  // Field and component.
  const std::string fieldLabel =
      fieldChoice_.field >= 0 ? model_.fields[fieldChoice_.field].name : fieldChoice_.derived;
  if (ImGui::BeginCombo("field", fieldLabel.c_str())) {
    for (int i = 0; i < static_cast<int>(model_.fields.size()); ++i)
      if (ImGui::Selectable(model_.fields[i].name.c_str(), i == fieldChoice_.field))
        setField(model_.fields[i].name);
    for (const char* d : {"xi1", "xi2", "xi3", "detJ"})
      if (ImGui::Selectable(d, fieldChoice_.field < 0 && fieldChoice_.derived == d)) setField(d);
    ImGui::EndCombo();
  }
  if (fieldChoice_.field >= 0 && model_.fields[fieldChoice_.field].components > 1) {
    const Field& f = model_.fields[fieldChoice_.field];
    auto componentName = [&](int c) {
      if (c < 0) return std::string("magnitude");
      return c < static_cast<int>(f.componentNames.size()) ? f.componentNames[c]
                                                           : "[" + std::to_string(c) + "]";
    };
    if (ImGui::BeginCombo("component", componentName(fieldChoice_.component).c_str())) {
      for (int c = -1; c < f.components; ++c)
        if (ImGui::Selectable(componentName(c).c_str(), c == fieldChoice_.component)) {
          FieldChoice choice = fieldChoice_;
          choice.component = c;
          setField(fieldSpec(model_, choice));
        }
      ImGui::EndCombo();
    }
  }

  // Sampling and precision.
  double step = settings_.step;
  if (ImGui::InputDouble("step", &step, 0.0, 0.0, "%.5g", ImGuiInputTextFlags_EnterReturnsTrue) &&
      step >= 0.0 && std::isfinite(step)) {
    settings_.step = step;
    changed();
  }
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("world step; 0 = bounding-box diagonal / 512");
  ImGui::BeginDisabled(mode_ != RenderMode::Proxy && previewMode_ != RenderMode::Proxy);
  int lookup = settings_.lookup == ProxyLookupMode::Blend ? 0 : 1;
  ImGui::Text("proxy lookup");
  ImGui::SameLine();
  bool lookupChanged = ImGui::RadioButton("blend", &lookup, 0);
  ImGui::SameLine();
  lookupChanged |= ImGui::RadioButton("nearest", &lookup, 1);
  if (lookupChanged) {
    settings_.lookup = lookup == 0 ? ProxyLookupMode::Blend : ProxyLookupMode::Nearest;
    changed();
  }
  ImGui::EndDisabled();
  ImGui::BeginDisabled(mode_ != RenderMode::Direct || !window_.context().hasShaderFloat64());
  int precision = doublePrecision_ ? 1 : 0;
  ImGui::Text("GPU precision");
  ImGui::SameLine();
  bool precisionChanged = ImGui::RadioButton("float", &precision, 0);
  ImGui::SameLine();
  precisionChanged |= ImGui::RadioButton("double", &precision, 1);
  if (precisionChanged) {
    doublePrecision_ = precision == 1;
    changed();
  }
  ImGui::EndDisabled();
  float scale = static_cast<float>(interactionScale_);
  if (ImGui::SliderFloat("moving scale", &scale, 0.1f, 1.0f, "%.2f")) interactionScale_ = scale;

  if (ImGui::CollapsingHeader("Transfer function", ImGuiTreeNodeFlags_DefaultOpen))
    if (editor_.draw(settings_.transferFunction)) {
      changed();
      // Dragging a control point is interaction: reduced frames until it stops.
      if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) lastInteraction_ = Clock::now();
    }

  if (ImGui::CollapsingHeader("Camera and screenshot")) {
    if (ImGui::Button("Reset view (R)")) {
      orbit_.reset();
      changed();
    }
    ImGui::InputText("camera", &cameraPath_);
    if (ImGui::Button("Save camera")) {
      auto s = writeCamera(cameraPath_, orbit_.camera());
      status_ = s ? "saved " + cameraPath_ : s.error();
    }
    ImGui::SameLine();
    if (ImGui::Button("Load camera")) {
      auto c = readCamera(cameraPath_);
      if (c) {
        orbit_.setCamera(*c);
        changed();
        status_ = "loaded " + cameraPath_;
      } else {
        status_ = c.error();
      }
    }
    ImGui::InputText("png", &screenshotPath_);
    if (ImGui::Button("Screenshot (S)")) {
      auto s = writeScreenshot(screenshotPath_);
      status_ = s ? "wrote " + screenshotPath_ : s.error();
    }
  }
  ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + 380.0f);
  if (!status_.empty()) ImGui::TextUnformatted(status_.c_str());
  if (!error_.empty()) ImGui::TextColored(ImVec4(1.0f, 0.4f, 0.4f, 1.0f), "%s", error_.c_str());
  ImGui::PopTextWrapPos();
  ImGui::PopItemWidth();
  ImGui::End();
}

void Viewer::renderIfNeeded(bool interacting) {
  // A resized window needs a frame of its new size.
  if (shown_.full &&
      (shown_.windowWidth != window_.width() || shown_.windowHeight != window_.height()))
    changed();
  const bool current = shown_.version == version_;
  const RenderMode gpuMode = mode_ == RenderMode::Reference ? previewMode_ : mode_;
  if (!current || (!shown_.full && !interacting)) {
    const bool full = !interacting;
    if (mode_ != RenderMode::Reference || reference_.jobId() != version_) reference_.cancel();
    const double scale = full ? 1.0 : interactionScale_;
    FrameSettings fs = settings_;
    fs.camera = orbit_.camera();
    fs.width = std::max(1, static_cast<int>(std::lround(window_.width() * scale)));
    fs.height = std::max(1, static_cast<int>(std::lround(window_.height() * scale)));
    fs.doublePrecision = doublePrecision_ && gpuMode == RenderMode::Direct;
    auto out = session_->render(gpuMode, fs);
    shown_.version = version_;
    shown_.windowWidth = window_.width();
    shown_.windowHeight = window_.height();
    shown_.full = full;
    shown_.reference = false;
    if (!out) {
      error_ = out.error();
      shown_.full = true;
      return;
    }
    error_.clear();
    shown_.image = std::move(out->image);
    shown_.mode = gpuMode;
    shown_.renderMs = 1000.0 * out->seconds;
    shown_.passes = out->passes;
    return;
  }
  if (mode_ == RenderMode::Reference && current && shown_.full && !shown_.reference &&
      error_.empty()) {
    if (reference_.jobId() != version_) {
      ReferenceJob job;
      job.camera = orbit_.camera();
      job.width = window_.width();
      job.height = window_.height();
      job.field = session_->field();
      job.transferFunction = settings_.transferFunction;
      job.step = settings_.step;
      job.background = settings_.background;
      job.threads = request_.threads;
      reference_.start(job, version_);
      referenceStart_ = Clock::now();
    } else if (auto done = reference_.take()) {
      if (!*done) {
        error_ = done->error();
      } else {
        shown_.image = std::move(**done);
        shown_.reference = true;
        shown_.mode = RenderMode::Reference;
        shown_.renderMs = 1000.0 * secondsBetween(referenceStart_, Clock::now());
        shown_.passes.clear();
      }
    }
  }
}

Status Viewer::execute(const ScriptAction& a) {
  const auto& n = a.numbers;
  switch (a.verb) {
    case ScriptVerb::Orbit:
      orbit_.orbit(n[0], n[1]);
      changed();
      return Ok{};
    case ScriptVerb::Pan:
      orbit_.pan(n[0], n[1], window_.height());
      changed();
      return Ok{};
    case ScriptVerb::Zoom:
      orbit_.zoom(n[0]);
      changed();
      return Ok{};
    case ScriptVerb::Reset:
      orbit_.reset();
      changed();
      return Ok{};
    case ScriptVerb::Mode: {
      auto m = parseRenderMode(a.text);
      if (!m) return Error{m.error()};
      if (!modeAvailable(*m))
        return Error{std::string("mode ") + a.text + ": needs " +
                     (*m == RenderMode::Proxy ? "--cache CACHE" : "--grid GRID or --resample N")};
      mode_ = *m;
      changed();
      return Ok{};
    }
    case ScriptVerb::Field:
      if (!setField(a.text)) return Error{error_};
      return Ok{};
    case ScriptVerb::Preset: {
      auto p = transferFunctionPreset(a.text);
      if (!p) return Error{p.error()};
      settings_.transferFunction = std::move(*p);
      changed();
      return Ok{};
    }
    case ScriptVerb::TransferFunctionFile: {
      auto tf = readTransferFunction(a.text);
      if (!tf) return Error{tf.error()};
      settings_.transferFunction = std::move(*tf);
      changed();
      return Ok{};
    }
    case ScriptVerb::Lookup:
      settings_.lookup = a.text == "blend" ? ProxyLookupMode::Blend : ProxyLookupMode::Nearest;
      changed();
      return Ok{};
    case ScriptVerb::Precision:
      if (a.text == "double" && !window_.context().hasShaderFloat64())
        return Error{"precision double: the device '" + window_.context().deviceName() +
                     "' has no shaderFloat64"};
      doublePrecision_ = a.text == "double";
      changed();
      return Ok{};
    case ScriptVerb::Step:
      settings_.step = n[0];
      changed();
      return Ok{};
    case ScriptVerb::SelectPoint: editor_.select(static_cast<int>(n[0])); return Ok{};
    case ScriptVerb::Screenshot: return writeScreenshot(a.text);
    case ScriptVerb::WindowShot:
      windowShotPath_ = a.text;
      windowShotDelay_ = 2;  // the panel sizes itself to new content one frame late
      return Ok{};
    case ScriptVerb::SaveCamera: return writeCamera(a.text, orbit_.camera());
    case ScriptVerb::LoadCamera: {
      auto c = readCamera(a.text);
      if (!c) return Error{c.error()};
      orbit_.setCamera(*c);
      changed();
      return Ok{};
    }
    case ScriptVerb::SaveTransferFunction:
      return writeTransferFunction(a.text, settings_.transferFunction);
    case ScriptVerb::Spin:
      spinLeft_ = spinFrames_ = static_cast<int>(n[0]);
      spinDegrees_ = n[1];
      spinFull_ = a.text == "full";
      spinFrameSeconds_ = spinRenderSeconds_ = 0.0;
      spinPasses_.clear();
      return Ok{};
    case ScriptVerb::Quit: quit_ = true; return Ok{};
  }
  return Ok{};
}

bool Viewer::runScript(double t) {
  while (nextAction_ < script_.size() && script_[nextAction_].time <= t && !quit_) {
    if (spinLeft_ > 0 || !windowShotPath_.empty()) return true;
    const ScriptAction& a = script_[nextAction_];
    const bool needsFrame = a.verb == ScriptVerb::Screenshot || a.verb == ScriptVerb::WindowShot ||
                            a.verb == ScriptVerb::Spin;
    if (needsFrame && !ready()) return true;
    if (needsFrame && !error_.empty()) {
      fail(request_.script + ":" + std::to_string(a.line) + ": " + error_);
      return false;
    }
    if (Status s = execute(a); !s) {
      fail(request_.script + ":" + std::to_string(a.line) + ": " + s.error());
      return false;
    }
    ++nextAction_;
  }
  return true;
}

int Viewer::run() {
  const Clock::time_point start = Clock::now();
  Clock::time_point frameStart = start;
  while (!quit_ && !window_.shouldClose()) {
    // Nothing to render now (a still, refined frame, or the reference rows running on the
    // worker threads): wait for events for up to 50 ms instead of spinning.
    const bool busy = shown_.version != version_ || !shown_.full || spinLeft_ > 0;
    if (!busy) glfwWaitEventsTimeout(0.05);
    window_.beginFrame();
    handleInput();
    if (!runScript(secondsBetween(start, Clock::now())) || quit_) {
      ImGui::EndFrame();
      break;
    }
    if (spinLeft_ > 0) {
      orbit_.orbit(spinDegrees_, 0.0);
      changed();
    }
    if (showPanel_) drawPanel();
    const ImGuiIO& io = ImGui::GetIO();
    const bool dragging = !io.WantCaptureMouse && (io.MouseDown[0] || io.MouseDown[2]);
    const bool interacting = (spinLeft_ > 0 && !spinFull_) || dragging ||
                             secondsBetween(lastInteraction_, Clock::now()) < 0.25;
    const long before = shown_.version;
    renderIfNeeded(interacting);
    Image capture;
    const bool capturing = !windowShotPath_.empty() && windowShotDelay_-- <= 0;
    if (Status s = window_.present(shown_.image.empty() ? nullptr : &shown_.image,
                                   capturing ? &capture : nullptr);
        !s) {
      fail(s.error());
      break;
    }
    if (capturing) {
      if (Status s = writePng(windowShotPath_, capture); !s) {
        fail(s.error());
        break;
      }
      windowShotPath_.clear();
    }
    const Clock::time_point now = Clock::now();
    const double ms = 1000.0 * secondsBetween(frameStart, now);
    frameStart = now;
    if (shown_.version != before) frameMs_ = frameMs_ > 0.0 ? 0.8 * frameMs_ + 0.2 * ms : ms;
    if (spinLeft_ > 0) {
      spinFrameSeconds_ += ms / 1000.0;
      spinRenderSeconds_ += shown_.renderMs / 1000.0;
      if (spinPasses_.empty())
        spinPasses_ = shown_.passes;
      else
        for (size_t i = 0; i < spinPasses_.size() && i < shown_.passes.size(); ++i)
          spinPasses_[i].milliseconds += shown_.passes[i].milliseconds;
      spinWidth_ = shown_.image.width();
      spinHeight_ = shown_.image.height();
      if (--spinLeft_ == 0) {
        std::string line;
        char text[160];
        std::snprintf(text, sizeof(text),
                      "spin: %d frames, %s %dx%d %s: %.1f ms/frame (%.2f fps), render %.1f ms",
                      spinFrames_, spinFull_ ? "full" : "interactive", spinWidth_, spinHeight_,
                      toString(shown_.mode), 1000.0 * spinFrameSeconds_ / spinFrames_,
                      spinFrames_ / spinFrameSeconds_, 1000.0 * spinRenderSeconds_ / spinFrames_);
        line = text;
        for (const PassTiming& p : spinPasses_) {
          std::snprintf(text, sizeof(text), ", GPU %s %.1f ms", p.name.c_str(),
                        p.milliseconds / spinFrames_);
          line += text;
        }
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      }
    }
  }
  return exitCode_;
}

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
  if (!r.orbit.empty()) {
    std::stringstream ss(r.orbit);
    std::string item;
    std::vector<double> v;
    while (std::getline(ss, item, ',')) {
      try {
        size_t used = 0;
        v.push_back(std::stod(item, &used));
        if (used != item.size()) v.clear();
      } catch (const std::exception&) {
        v.clear();
        break;
      }
    }
    if (v.size() != 3 || v[2] < 0.0) {
      std::fprintf(stderr, "xiray-view: --orbit: expected AZ,EL,DIST, found '%s'\n",
                   r.orbit.c_str());
      return kExitUsage;
    }
    orbit.azimuthDegrees = v[0];
    orbit.elevationDegrees = v[1];
    orbit.distance = v[2];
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
  app.add_option("--interaction-scale", r.interactionScale,
                 "render scale while the view moves, in (0, 1]")
      ->capture_default_str();
  auto* camera = app.add_option("--camera", r.cameraFile, "initial camera JSON file");
  app.add_option("--orbit", r.orbit,
                 "initial orbit AZ,EL,DIST (as xiray-render; default "
                 "30,20,0)")
      ->excludes(camera);
  app.add_option("--fov", r.fovDegrees, "vertical field of view (degrees)")->capture_default_str();
  app.add_option("--step", r.step, "world sampling step (0 = diagonal / 512)")
      ->capture_default_str();
  app.add_option("--device", r.device, "Vulkan device: a substring of its name");
  app.add_option("--threads", r.threads, "CPU threads for the reference mode (0 = all)")
      ->capture_default_str();
  if (auto code = parseCommandLine(app, argc, argv)) return *code;
  if (r.threads < 0 || r.step < 0.0) {
    std::fprintf(stderr, "xiray-view: --threads and --step must be >= 0\n");
    return kExitUsage;
  }
  return runViewer(r);
}
