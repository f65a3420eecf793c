#include "tools/xiray_view/viewer_tf_editor.h"

#include <algorithm>
#include <cmath>

#include <imgui.h>
#include <imgui_stdlib.h>

#include "formats/json_io.h"

namespace xiray {

std::vector<double> fieldHistogram(const Model& model, const ScalarFieldRef& field, double lo,
                                   double hi, int bins, int samplesPerAxis) {
  std::vector<double> counts(static_cast<size_t>(std::max(bins, 1)), 0.0);
  const double width = hi > lo ? hi - lo : 1.0;
  const int n = std::max(samplesPerAxis, 1);
  for (int e = 0; e < static_cast<int>(model.elements.size()); ++e)
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const Eigen::Vector3d xi((i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n);
          double v = 0.0;
          if (!evaluateScalar(model, field, e, xi, v) || !std::isfinite(v)) continue;
          const int b = static_cast<int>(std::floor((v - lo) / width * counts.size()));
          counts[std::clamp<int>(b, 0, static_cast<int>(counts.size()) - 1)] += 1.0;
        }
  return counts;
}

void TransferFunctionEditor::setField(double lo, double hi, std::vector<double> histogram) {
  lo_ = lo;
  hi_ = hi > lo ? hi : lo + 1.0;
  histogram_ = std::move(histogram);
}

namespace {

// Fixed, so that the panel can size itself to its content.
constexpr float kCanvasWidth = 380.0f;

ImU32 colourOf(const TransferFunctionPoint& p, float alpha = 1.0f) {
  return ImGui::ColorConvertFloat4ToU32(
      ImVec4(static_cast<float>(p.r), static_cast<float>(p.g), static_cast<float>(p.b), alpha));
}

}  // namespace

bool TransferFunctionEditor::draw(TransferFunction& tf) {
  bool changed = false;
  // Presets, load and save.
  if (ImGui::BeginCombo("preset", tf.name.c_str())) {
    for (const std::string& name : transferFunctionPresetNames())
      if (ImGui::Selectable(name.c_str(), name == tf.name)) {
        auto preset = transferFunctionPreset(name);
        if (preset) {
          tf = std::move(*preset);
          selected_ = dragging_ = -1;
          changed = true;
        }
      }
    ImGui::EndCombo();
  }
  ImGui::InputText("file", &path_);
  if (ImGui::Button("Load")) {
    auto read = readTransferFunction(path_);
    if (read) {
      tf = std::move(*read);
      selected_ = dragging_ = -1;
      changed = true;
      message_ = "loaded " + path_;
    } else {
      message_ = read.error();
    }
  }
  ImGui::SameLine();
  if (ImGui::Button("Save")) {
    auto s = writeTransferFunction(path_, tf);
    message_ = s ? "saved " + path_ : s.error();
  }
  if (!message_.empty()) {
    ImGui::PushTextWrapPos(ImGui::GetCursorPosX() + kCanvasWidth);
    ImGui::TextUnformatted(message_.c_str());
    ImGui::PopTextWrapPos();
  }
  if (tf.points.empty()) return changed;

  // Display mapping: field value of each point (a rescaled function is stretched onto the
  // field's range, as the renderers do).
  const double dLo = tf.domainLo(), dHi = tf.domainHi();
  auto valueOf = [&](double x) {
    if (!tf.rescale) return x;
    return dHi > dLo ? lo_ + (x - dLo) / (dHi - dLo) * (hi_ - lo_) : lo_;
  };
  double viewLo = lo_, viewHi = hi_;
  if (!tf.rescale) {
    viewLo = std::min(viewLo, dLo);
    viewHi = std::max(viewHi, dHi);
  }
  if (!(viewHi > viewLo)) viewHi = viewLo + 1.0;

  const ImVec2 origin = ImGui::GetCursorScreenPos();
  const float width = kCanvasWidth;
  const float height = 130.0f, stripHeight = 12.0f;
  ImGui::InvisibleButton("tf-canvas", ImVec2(width, height + stripHeight),
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
  const bool hovered = ImGui::IsItemHovered();
  ImDrawList* draw = ImGui::GetWindowDrawList();
  auto toScreenX = [&](double v) {
    return origin.x + static_cast<float>((v - viewLo) / (viewHi - viewLo)) * width;
  };
  auto toScreenY = [&](double a) { return origin.y + height * (1.0f - static_cast<float>(a)); };
  draw->AddRectFilled(origin, ImVec2(origin.x + width, origin.y + height),
                      IM_COL32(25, 25, 30, 255));
  // Histogram (square-root counts: small bins stay visible) over the field range.
  double maxCount = 0.0;
  for (double c : histogram_) maxCount = std::max(maxCount, c);
  if (maxCount > 0.0) {
    const double binWidth = (hi_ - lo_) / histogram_.size();
    for (size_t b = 0; b < histogram_.size(); ++b) {
      const float h = static_cast<float>(std::sqrt(histogram_[b] / maxCount)) * height;
      draw->AddRectFilled(ImVec2(toScreenX(lo_ + b * binWidth), origin.y + height - h),
                          ImVec2(toScreenX(lo_ + (b + 1) * binWidth), origin.y + height),
                          IM_COL32(90, 90, 100, 255));
    }
  }
  // Colour strip: the function's colour and opacity across the view.
  for (int px = 0; px < static_cast<int>(width); ++px) {
    const double v = viewLo + (px + 0.5) / width * (viewHi - viewLo);
    double x = v;
    if (tf.rescale) x = hi_ > lo_ ? dLo + (v - lo_) / (hi_ - lo_) * (dHi - dLo) : dLo;
    const Eigen::Vector4d c = tf.lookup(x);
    draw->AddRectFilled(
        ImVec2(origin.x + px, origin.y + height),
        ImVec2(origin.x + px + 1, origin.y + height + stripHeight),
        ImGui::ColorConvertFloat4ToU32(ImVec4(static_cast<float>(c[0]), static_cast<float>(c[1]),
                                              static_cast<float>(c[2]), 1.0f)));
  }
  // Opacity polyline and control points.
  std::vector<ImVec2> screen;
  for (const auto& p : tf.points) screen.push_back({toScreenX(valueOf(p.x)), toScreenY(p.a)});
  draw->AddPolyline(screen.data(), static_cast<int>(screen.size()), IM_COL32(230, 230, 230, 255),
                    ImDrawFlags_None, 1.5f);
  for (size_t i = 0; i < screen.size(); ++i) {
    draw->AddCircleFilled(screen[i], 5.0f, colourOf(tf.points[i]));
    draw->AddCircle(screen[i], 6.0f,
                    static_cast<int>(i) == selected_ ? IM_COL32(255, 255, 0, 255)
                                                     : IM_COL32(255, 255, 255, 200),
                    0, static_cast<int>(i) == selected_ ? 2.5f : 1.0f);
  }

  const ImVec2 mouse = ImGui::GetIO().MousePos;
  auto nearest = [&]() {
    int best = -1;
    float bestD = 8.0f * 8.0f;
    for (size_t i = 0; i < screen.size(); ++i) {
      const float dx = screen[i].x - mouse.x, dy = screen[i].y - mouse.y;
      if (dx * dx + dy * dy < bestD) {
        bestD = dx * dx + dy * dy;
        best = static_cast<int>(i);
      }
    }
    return best;
  };
  // Edits work on field values: a rescaled function is converted on its first edit.
  auto toFieldValues = [&]() {
    if (tf.rescale) {
      TransferFunction converted = tf.rescaledTo(lo_, hi_);
      converted.name = tf.name;
      tf = std::move(converted);
    }
  };
  const double mouseValue = viewLo + (mouse.x - origin.x) / width * (viewHi - viewLo);
  const double mouseAlpha = std::clamp(1.0 - (mouse.y - origin.y) / height, 0.0, 1.0);
  if (hovered && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) && nearest() < 0) {
    toFieldValues();
    const Eigen::Vector4d c = tf.lookup(mouseValue);
    TransferFunctionPoint p{mouseValue, c[0], c[1], c[2], mouseAlpha};
    auto at = std::upper_bound(tf.points.begin(), tf.points.end(), mouseValue,
                               [](double v, const TransferFunctionPoint& q) { return v < q.x; });
    selected_ = static_cast<int>(tf.points.insert(at, p) - tf.points.begin());
    changed = true;
  } else if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) {
    dragging_ = nearest();
    if (dragging_ >= 0) selected_ = dragging_;
  }
  if (hovered && ImGui::IsMouseClicked(ImGuiMouseButton_Right)) {
    const int i = nearest();
    if (i >= 0 && tf.points.size() > 2) {
      toFieldValues();
      tf.points.erase(tf.points.begin() + i);
      selected_ = dragging_ = -1;
      changed = true;
    }
  }
  if (dragging_ >= 0 && ImGui::IsMouseDown(ImGuiMouseButton_Left) &&
      dragging_ < static_cast<int>(tf.points.size())) {
    const ImVec2 delta = ImGui::GetIO().MouseDelta;
    if (delta.x != 0.0f || delta.y != 0.0f) {
      toFieldValues();
      const double lower = dragging_ > 0 ? tf.points[dragging_ - 1].x : viewLo;
      const double upper =
          dragging_ + 1 < static_cast<int>(tf.points.size()) ? tf.points[dragging_ + 1].x : viewHi;
      tf.points[dragging_].x = std::clamp(mouseValue, lower, upper);
      tf.points[dragging_].a = mouseAlpha;
      changed = true;
    }
  } else {
    dragging_ = -1;
  }
  ImGui::TextDisabled("%.4g  ..  %.4g   (double click: add, right click: remove)", viewLo, viewHi);

  // The selected point.
  if (selected_ >= 0 && selected_ < static_cast<int>(tf.points.size())) {
    TransferFunctionPoint p = tf.points[selected_];
    float rgb[3] = {static_cast<float>(p.r), static_cast<float>(p.g), static_cast<float>(p.b)};
    float alpha = static_cast<float>(p.a);
    double value = valueOf(p.x);
    bool edited = ImGui::ColorEdit3("colour", rgb);
    edited |= ImGui::SliderFloat("opacity", &alpha, 0.0f, 1.0f);
    edited |=
        ImGui::InputDouble("value", &value, 0.0, 0.0, "%.5g", ImGuiInputTextFlags_EnterReturnsTrue);
    if (edited) {
      toFieldValues();
      TransferFunctionPoint& q = tf.points[selected_];
      const double lower = selected_ > 0 ? tf.points[selected_ - 1].x : -1e300;
      const double upper =
          selected_ + 1 < static_cast<int>(tf.points.size()) ? tf.points[selected_ + 1].x : 1e300;
      q.r = std::clamp<double>(rgb[0], 0.0, 1.0);
      q.g = std::clamp<double>(rgb[1], 0.0, 1.0);
      q.b = std::clamp<double>(rgb[2], 0.0, 1.0);
      q.a = std::clamp<double>(alpha, 0.0, 1.0);
      if (std::isfinite(value)) q.x = std::clamp(value, lower, upper);
      changed = true;
    }
  }
  return changed;
}

}  // namespace xiray
