// The viewer's script actions (Viewer::execute and Viewer::runScript, viewer_app.h): the verbs
// that tools/xiray_view/viewer_script.h parses, applied to the running viewer.
#include <cstdio>

#include "formats/json_io.h"
#include "tools/xiray_view/viewer_app.h"

namespace xiray {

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
    case ScriptVerb::Edges:
      edgesOn_ = a.text == "on";
      overlayChanged();
      return Ok{};
    case ScriptVerb::Surface:
      if (!setSurfaceField(a.text)) return Error{status_};
      return Ok{};
    case ScriptVerb::SurfaceFaces:
      surfaceOptions_.face = parseSurfaceFaces(a.text).value();  // checked by parseScript
      surfaceChanged();
      return Ok{};
    case ScriptVerb::Isolines:
      // The isolines are painted over the values: no new values needed.
      surfaceOptions_.isolines =
          a.text == "none" ? std::vector<double>{} : parseIsolines(a.text).value();
      isolineText_ = a.text == "none" ? "" : a.text;
      overlayChanged();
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

}  // namespace xiray
