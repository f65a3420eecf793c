// The interactive viewer's state and event loop (docs/design.md §9): what the command line
// asks for (ViewRequest), the panel's field choice, and the Viewer class that owns the
// RenderSession, the orbit camera, the transfer-function editor and the script. xiray_view.cpp
// parses the command line and runs it.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/transfer_function.h"
#include "runtime/render_session.h"
#include "tools/cli_common.h"
#include "tools/xiray_view/viewer_orbit.h"
#include "tools/xiray_view/viewer_reference.h"
#include "core/edges.h"
#include "runtime/surface_renderer.h"
#include "tools/xiray_view/viewer_surface.h"
#include "tools/xiray_view/viewer_script.h"
#include "tools/xiray_view/viewer_tf_editor.h"
#include "tools/xiray_view/viewer_window.h"

namespace xiray {

using ViewerClock = std::chrono::steady_clock;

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
  /// While the view moves: the frame time (ms) the render scale adapts to; 0 = keep
  /// interactionScale fixed.
  double frameBudgetMs = 100.0;
  std::string cameraFile;
  std::string orbit;
  double fovDegrees = 30.0;
  double step = 0.0;
  IntegrationMethod integration = IntegrationMethod::Preintegrated;
  std::string device;
  int threads = 0;
  bool edges = false;  ///< draw the element boundaries from the start
};

/// The field choices of the panel: a field (or a derived quantity) and a component.
struct FieldChoice {
  int field = -1;       ///< index into Model::fields, -1 = derived
  std::string derived;  ///< "xi1", "xi2", "xi3", "detJ"
  int component = -1;   ///< vector fields: -1 = magnitude
};

/// The --field spec of a panel choice (resolveScalarField reads it back).
std::string fieldSpec(const Model& model, const FieldChoice& c);

/// Seconds from a to b.
inline double secondsBetween(ViewerClock::time_point a, ViewerClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// The viewer: one window, one RenderSession, the panel and the script; its methods are
/// spread over viewer_app.cpp (fields, input, rendering, the event loop), viewer_panel.cpp
/// (the Dear ImGui panel) and viewer_actions.cpp (script actions).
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
        interactionScale_(request.interactionScale),
        frameBudgetMs_(request.frameBudgetMs),
        surfaceJob_(model) {
    settings_.transferFunction = std::move(tf);
    settings_.step = request.step;
    settings_.integration = request.integration;
    edgesOn_ = request.edges;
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
           (mode_ != RenderMode::Reference || shown_.reference || !error_.empty()) &&
           (!surfaceOn_ || surfaceCurrent());
  }
  /// Runs the due script actions; false = stop with exit code exitCode_.
  bool runScript(double t);
  Status execute(const ScriptAction& a);
  Status writeScreenshot(const std::string& path);
  /// The frame as shown: the rendered image, with the surface map and the element boundaries
  /// over it when they are on (drawn again only when the frame or their settings change).
  const Image& displayed();
  void overlayChanged() { ++overlayVersion_; }
  /// The surface map's settings changed: its values are computed again (updateSurface).
  void surfaceChanged() {
    ++surfaceVersion_;
    overlayChanged();
  }
  /// Sets the surface map's field ("off" turns the map off); false with status_ set when the
  /// spec does not resolve.
  bool setSurfaceField(const std::string& spec);
  /// Starts or collects the surface values of the still frame shown.
  void updateSurface();
  /// Whether surfaceValues_ belong to the frame shown and the current settings.
  bool surfaceCurrent() const {
    return surfaceValuesVersion_ == surfaceVersion_ && surfaceCamera_ == shown_.camera &&
           surfaceWidth_ == shown_.image.width() && surfaceHeight_ == shown_.image.height();
  }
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
  double frameBudgetMs_;  ///< ViewRequest::frameBudgetMs
  /// After a frame rendered at interactionScale_ in `renderMs`: the scale whose frames fit the
  /// budget (render time ∝ pixels, so the scale moves by sqrt(budget / time), damped).
  void adaptInteractionScale(double renderMs);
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
    Camera camera;   ///< the camera of `image`
    long stamp = 0;  ///< counts the images shown
  } shown_;
  // Element boundaries (core/edges.h): on or off, their style, the model's edges (found on
  // first use) and the shown image with them drawn, for (shown_.stamp, overlayVersion_).
  bool edgesOn_ = false;
  EdgeStyle edgeStyle_;
  std::vector<ElementEdge> edges_;
  bool haveEdges_ = false;
  long overlayVersion_ = 0;
  Image overlaid_;
  long overlaidStamp_ = -1, overlaidVersion_ = -1;
  // The surface map (runtime/surface_renderer.h): on or off, its field and options, and the
  // values of the still frame shown, computed in the background (viewer_surface.h) for
  // (camera, size, surfaceVersion_): a new transfer function only paints them again.
  bool surfaceOn_ = false;
  std::string surfaceSpec_;
  ScalarFieldRef surfaceField_;
  std::string isolineText_;
  SurfaceOptions surfaceOptions_;
  long surfaceVersion_ = 0, surfaceValuesVersion_ = -1, surfaceJobs_ = 0;
  Camera surfaceCamera_;
  int surfaceWidth_ = 0, surfaceHeight_ = 0;
  std::vector<double> surfaceValues_;
  BackgroundSurface surfaceJob_;
  SurfaceJob pendingSurface_;  ///< the job running in surfaceJob_
  long pendingVersion_ = -1;
  std::string error_;
  std::string status_;
  bool showPanel_ = true;
  bool quit_ = false;
  int exitCode_ = kExitOk;
  ViewerClock::time_point lastInteraction_{};
  ViewerClock::time_point referenceStart_{};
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

}  // namespace xiray
