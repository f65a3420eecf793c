// The viewer's Dear ImGui panel (Viewer::drawPanel, viewer_app.h): mode, field, transfer-function
// editor, step, proxy lookup, precision, camera, screenshots, frame and GPU pass times.
#include <cmath>
#include <cstdio>

#include <imgui.h>
#include <imgui_stdlib.h>

#include "formats/json_io.h"
#include "tools/xiray_view/viewer_app.h"

namespace xiray {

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
  bool preintegrated = settings_.integration == IntegrationMethod::Preintegrated;
  if (ImGui::Checkbox("pre-integrated", &preintegrated)) {
    settings_.integration =
        preintegrated ? IntegrationMethod::Preintegrated : IntegrationMethod::Sampled;
    changed();
  }
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("the transfer function integrated between samples (off: each sample "
                      "classified alone, as --integration sampled)");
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
  float budget = static_cast<float>(frameBudgetMs_);
  if (ImGui::SliderFloat("frame budget (ms)", &budget, 0.0f, 500.0f, "%.0f"))
    frameBudgetMs_ = budget;  // 0: the moving scale stays as set
  if (ImGui::Checkbox("element edges", &edgesOn_)) overlayChanged();
  if (edgesOn_) {
    float colour[3] = {static_cast<float>(edgeStyle_.colour.x()),
                       static_cast<float>(edgeStyle_.colour.y()),
                       static_cast<float>(edgeStyle_.colour.z())};
    if (ImGui::ColorEdit3("edge colour", colour)) {
      edgeStyle_.colour = Eigen::Vector3d(colour[0], colour[1], colour[2]);
      overlayChanged();
    }
    float opacity = static_cast<float>(edgeStyle_.opacity);
    if (ImGui::SliderFloat("edge opacity", &opacity, 0.0f, 1.0f, "%.2f")) {
      edgeStyle_.opacity = opacity;
      overlayChanged();
    }
  }

  if (ImGui::CollapsingHeader("Surface map")) {
    // A field colour-mapped on a face set with isolines (runtime/surface_renderer.h), for
    // still frames: computed on CPU threads in the background.
    bool on = surfaceOn_;
    if (ImGui::Checkbox("surface map", &on)) {
      if (!on)
        setSurfaceField("off");
      else
        setSurfaceField(surfaceSpec_.empty() ? session_->field().label : surfaceSpec_);
    }
    if (surfaceOn_) {
      std::string spec = surfaceSpec_;
      if (ImGui::InputText("surface field", &spec, ImGuiInputTextFlags_EnterReturnsTrue))
        setSurfaceField(spec);
      static const char* kFaceSets[] = {"exterior", "xi1=0", "xi1=1", "xi2=0",
                                        "xi2=1",    "xi3=0", "xi3=1"};
      int faces = surfaceOptions_.face + 1;
      if (ImGui::Combo("faces", &faces, kFaceSets, 7)) {
        surfaceOptions_.face = faces - 1;
        surfaceChanged();
      }
      if (ImGui::InputText("isolines", &isolineText_, ImGuiInputTextFlags_EnterReturnsTrue)) {
        auto values = parseIsolines(isolineText_);
        if (isolineText_.empty() || values) {
          surfaceOptions_.isolines = values ? *values : std::vector<double>{};
          overlayChanged();
        } else {
          status_ = "isolines: expected values v1,v2,...";
        }
      }
      float opacity = static_cast<float>(surfaceOptions_.opacity);
      if (ImGui::SliderFloat("surface opacity", &opacity, 0.0f, 1.0f, "%.2f")) {
        surfaceOptions_.opacity = opacity;
        overlayChanged();
      }
      if (surfaceJob_.running()) ImGui::TextUnformatted("computing the surface...");
    }
  }

  if (ImGui::CollapsingHeader("Transfer function", ImGuiTreeNodeFlags_DefaultOpen))
    if (editor_.draw(settings_.transferFunction)) {
      changed();
      // Dragging a control point is interaction: reduced frames until it stops.
      if (ImGui::IsMouseDown(ImGuiMouseButton_Left)) lastInteraction_ = ViewerClock::now();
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

}  // namespace xiray
