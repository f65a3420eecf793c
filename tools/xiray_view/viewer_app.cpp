// The viewer's fields, input, rendering and event loop (the Viewer class of viewer_app.h; the
// panel is in viewer_panel.cpp, the script actions in viewer_actions.cpp).
#include "tools/xiray_view/viewer_app.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <imgui.h>

#include "formats/image_io.h"

namespace xiray {

std::string fieldSpec(const Model& model, const FieldChoice& c) {
  if (c.field < 0) return c.derived;
  const Field& f = model.fields[c.field];
  if (f.components == 1) return f.name;
  if (c.component < 0) return f.name + ":magnitude";
  return f.name + "[" + std::to_string(c.component) + "]";
}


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
    lastInteraction_ = ViewerClock::now();
    changed();
  }
}

void Viewer::adaptInteractionScale(double renderMs) {
  if (!(frameBudgetMs_ > 0.0) || !(renderMs > 0.0)) return;
  // The render is most of a frame; the rest (the upscaled present, the panel: about 10 ms of
  // a 100 ms frame on lavapipe) is left a fifth.
  const double factor = std::clamp(std::sqrt(0.8 * frameBudgetMs_ / renderMs), 0.7, 1.3);
  interactionScale_ = std::clamp(interactionScale_ * factor, 0.1, 1.0);
}

const Image& Viewer::displayed() {
  const bool surface = surfaceOn_ && surfaceCurrent();
  if ((!edgesOn_ && !surface) || shown_.image.empty()) return shown_.image;
  if (overlaidStamp_ != shown_.stamp || overlaidVersion_ != overlayVersion_) {
    overlaid_ = shown_.image;
    if (surface) {
      // The map's colours are the transfer function's, on the surface field's values.
      TransferFunction tf = settings_.transferFunction;
      if (tf.rescale)
        if (auto range = scalarFieldRange(model_, surfaceField_))
          tf = tf.rescaledTo(range->first, range->second);
      paintSurface(overlaid_, surfaceValues_, tf, surfaceOptions_);
    }
    if (edgesOn_) {
      if (!haveEdges_) {
        edges_ = modelEdges(model_);
        haveEdges_ = true;
      }
      drawEdges(overlaid_, model_, edges_, shown_.camera, edgeStyle_);
    }
    overlaidStamp_ = shown_.stamp;
    overlaidVersion_ = overlayVersion_;
  }
  return overlaid_;
}

bool Viewer::setSurfaceField(const std::string& spec) {
  if (spec == "off") {
    surfaceOn_ = false;
    surfaceChanged();
    return true;
  }
  auto field = resolveScalarField(model_, spec);
  if (!field) {
    status_ = "surface: " + field.error();
    return false;
  }
  surfaceField_ = *field;
  surfaceSpec_ = spec;
  surfaceOn_ = true;
  surfaceChanged();
  return true;
}

void Viewer::updateSurface() {
  if (!surfaceOn_ || !shown_.full || shown_.image.empty() || surfaceCurrent()) return;
  const bool pendingCurrent = pendingVersion_ == surfaceVersion_ &&
                              pendingSurface_.camera == shown_.camera &&
                              pendingSurface_.width == shown_.image.width() &&
                              pendingSurface_.height == shown_.image.height();
  if (pendingCurrent && surfaceJob_.jobId() == surfaceJobs_) {
    if (auto values = surfaceJob_.take()) {
      surfaceValues_ = std::move(*values);
      surfaceCamera_ = pendingSurface_.camera;
      surfaceWidth_ = pendingSurface_.width;
      surfaceHeight_ = pendingSurface_.height;
      surfaceValuesVersion_ = pendingVersion_;
      overlayChanged();
    }
    return;
  }
  pendingSurface_.camera = shown_.camera;
  pendingSurface_.width = shown_.image.width();
  pendingSurface_.height = shown_.image.height();
  pendingSurface_.field = surfaceField_;
  surfaceOptions_.threads = request_.threads;
  pendingSurface_.options = surfaceOptions_;
  pendingVersion_ = surfaceVersion_;
  surfaceJob_.start(pendingSurface_, ++surfaceJobs_);
}

Status Viewer::writeScreenshot(const std::string& path) {
  if (shown_.image.empty()) return Error{"screenshot '" + path + "': nothing rendered yet"};
  // As xiray-render writes it: the colour over the background, opaque.
  Image png = displayed();
  for (auto& p : png.pixels()) p.a = 1.0f;
  return writePng(path, png);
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
    shown_.camera = fs.camera;
    ++shown_.stamp;
    shown_.mode = gpuMode;
    shown_.renderMs = 1000.0 * out->seconds;
    shown_.passes = out->passes;
    if (!full) adaptInteractionScale(shown_.renderMs);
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
      job.integration = settings_.integration;
      job.background = settings_.background;
      job.threads = request_.threads;
      reference_.start(job, version_);
      referenceStart_ = ViewerClock::now();
    } else if (auto done = reference_.take()) {
      if (!*done) {
        error_ = done->error();
      } else {
        shown_.image = std::move(**done);
        shown_.camera = orbit_.camera();  // the job's: the version has not changed since
        ++shown_.stamp;
        shown_.reference = true;
        shown_.mode = RenderMode::Reference;
        shown_.renderMs = 1000.0 * secondsBetween(referenceStart_, ViewerClock::now());
        shown_.passes.clear();
      }
    }
  }
}

int Viewer::run() {
  const ViewerClock::time_point start = ViewerClock::now();
  ViewerClock::time_point frameStart = start;
  while (!quit_ && !window_.shouldClose()) {
    // Nothing to render now (a still, refined frame, or the reference rows running on the
    // worker threads): wait for events for up to 50 ms instead of spinning.
    const bool busy = shown_.version != version_ || !shown_.full || spinLeft_ > 0;
    if (!busy) glfwWaitEventsTimeout(0.05);
    window_.beginFrame();
    handleInput();
    if (!runScript(secondsBetween(start, ViewerClock::now())) || quit_) {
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
                             secondsBetween(lastInteraction_, ViewerClock::now()) < 0.25;
    const long before = shown_.version;
    renderIfNeeded(interacting);
    updateSurface();
    Image capture;
    const bool capturing = !windowShotPath_.empty() && windowShotDelay_-- <= 0;
    if (Status s = window_.present(shown_.image.empty() ? nullptr : &displayed(),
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
    const ViewerClock::time_point now = ViewerClock::now();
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

}  // namespace xiray
