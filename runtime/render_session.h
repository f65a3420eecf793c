#pragma once
/// One model, one field, every rendering mode (docs/design.md §9): what xiray-render, xiray-bench
/// and xiray-view share. A session creates the Vulkan context (or uses the caller's), each
/// mode's renderer, the proxy table and the resample grid once, on first use, and then renders
/// frames with any camera, size and transfer function. The one-off costs (context, upload,
/// cache read, grid build) are kept apart from the frame times.
///
/// Not thread-safe: one session renders one frame at a time.

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/proxy.h"
#include "core/result.h"
#include "core/transfer_function.h"
#include "runtime/gpu_timestamps.h"
#include "runtime/vulkan_context.h"

namespace xiray {

enum class RenderMode { Reference, Direct, Proxy, Resample };

/// "reference", "direct", "proxy", "resample".
const char* toString(RenderMode mode);
/// The mode named `name`, or an error that lists the four names.
Result<RenderMode> parseRenderMode(const std::string& name);
/// The four modes, in the order of docs/design.md §9.
const std::vector<RenderMode>& allRenderModes();

struct RenderSessionOptions {
  std::string cachePath;       ///< proxy: the proxy cache (its model hash must match)
  std::string gridPath;        ///< resample: a grid file; empty = build one of resampleSamples
  int resampleSamples = 256;   ///< resample: samples on the longest axis when building
  std::string deviceName;      ///< Vulkan device (substring); empty = automatic choice
  std::string applicationName = "xiray";
  int threads = 0;             ///< CPU threads (reference, grid build); 0 = all cores
  bool progress = true;        ///< progress bars (reference, grid build) on stderr
  /// A context to render with (the viewer's, with presentation); null = the session builds
  /// its own headless one. It must outlive the session.
  const VulkanContext* context = nullptr;
};

/// Everything that may change from frame to frame.
struct FrameSettings {
  Camera camera;
  int width = 512, height = 512;
  TransferFunction transferFunction;
  double step = 0.0;  ///< world step Δ; 0 = bounding-box diagonal / 512
  /// Pre-integrated (the default) or sampled classification (core/integral.h), every mode.
  IntegrationMethod integration = IntegrationMethod::Preintegrated;
  /// Reference mode: refine the step from `step` by halving until the image changes by an
  /// RMSE below convergedTolerance (ReferenceRenderer::renderConverged).
  bool converged = false;
  double convergedTolerance = 1e-4;
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  ProxyLookupMode lookup = ProxyLookupMode::Blend;
  bool doublePrecision = false;  ///< direct: double shaders (needs shaderFloat64)
};

/// What one frame produced: the image (colour composited over the background, alpha = the
/// accumulated opacity), its wall time, GPU pass times and the mode's counters (in the order
/// they are printed).
struct FrameOutcome {
  RenderMode mode = RenderMode::Reference;
  Image image;
  double seconds = 0.0;
  std::string device;  ///< the Vulkan device (GPU modes)
  std::vector<PassTiming> passes;
  std::vector<std::pair<std::string, nlohmann::json>> counters;
};

class RenderSession {
 public:
  /// `model` must outlive the session. The field is resolved against it by the caller
  /// (resolveScalarField).
  RenderSession(const Model& model, ScalarFieldRef field, RenderSessionOptions options);
  ~RenderSession();
  RenderSession(const RenderSession&) = delete;
  RenderSession& operator=(const RenderSession&) = delete;

  /// Builds what `mode` needs without rendering (context, upload, cache, grid); called by
  /// render() on first use. Errors name the file or the missing feature.
  Status prepare(RenderMode mode);
  /// Renders one frame in `mode`.
  Result<FrameOutcome> render(RenderMode mode, const FrameSettings& settings);

  /// Seconds spent in prepare(mode) and in warm-up frames so far (0 before): the mode's
  /// one-off cost. For resample with a built grid, gridBuildSeconds() is the part spent
  /// building it; warmupSeconds(mode) is the part spent in warm-up frames.
  double setupSeconds(RenderMode mode) const;
  /// The first GPU frame of each (mode, precision, lookup) renders a 16×16 warm-up frame with
  /// the same settings before the real one: drivers that compile shaders on first use (Mesa
  /// lavapipe JITs them in the first dispatch) do it there, not inside the timed frame.
  double warmupSeconds(RenderMode mode) const;
  double gridBuildSeconds() const { return gridBuildSeconds_; }

  /// Switches the field; the renderers that depend on it are rebuilt on next use.
  void setField(ScalarFieldRef field);
  const ScalarFieldRef& field() const { return field_; }
  const Model& model() const { return model_; }
  /// The context in use (null before the first GPU mode is prepared).
  const VulkanContext* context() const { return context_; }
  /// The proxy table (after prepare(Proxy)).
  const ProxyTable* proxyTable() const { return proxyTable_ ? &*proxyTable_ : nullptr; }

 private:
  struct Renderers;
  Status ensureContext();
  Result<FrameOutcome> renderReference(const FrameSettings& s);
  Result<FrameOutcome> renderDirect(const FrameSettings& s);
  Result<FrameOutcome> renderProxy(const FrameSettings& s);
  Result<FrameOutcome> renderResample(const FrameSettings& s);

  const Model& model_;
  ScalarFieldRef field_;
  RenderSessionOptions options_;
  std::unique_ptr<VulkanContext> ownContext_;
  const VulkanContext* context_ = nullptr;
  std::optional<ProxyTable> proxyTable_;
  std::unique_ptr<Renderers> renderers_;
  std::map<RenderMode, double> setupSeconds_;
  std::map<RenderMode, double> warmupSeconds_;
  std::set<std::tuple<RenderMode, bool, ProxyLookupMode, IntegrationMethod>> warmed_;
  double gridBuildSeconds_ = 0.0;
};

}  // namespace xiray
