#include "runtime/render_session.h"

#include <chrono>

#include "core/model_hash.h"
#include "core/parallel.h"
#include "formats/proxy_cache.h"
#include "formats/resample_grid_build.h"
#include "formats/resample_grid_io.h"
#include "runtime/gpu_direct.h"
#include "runtime/gpu_proxy.h"
#include "runtime/gpu_resample.h"
#include "runtime/peeled_frame.h"
#include "runtime/reference_renderer.h"

namespace xiray {

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// Runs one GPU frame, `render()` returning Result<Image>, and fills the outcome's image, wall
/// time and device; the caller adds the mode's passes and counters.
template <typename Render>
Result<FrameOutcome> timedGpuFrame(const VulkanContext& ctx, Render&& render) {
  const auto start = std::chrono::steady_clock::now();
  Result<Image> image = render();
  if (!image) return Error{image.error()};
  FrameOutcome out;
  out.seconds = secondsSince(start);
  out.image = std::move(*image);
  out.device = ctx.describe();
  return out;
}

}  // namespace

const char* toString(RenderMode mode) {
  switch (mode) {
    case RenderMode::Reference: return "reference";
    case RenderMode::Direct: return "direct";
    case RenderMode::Proxy: return "proxy";
    case RenderMode::Resample: return "resample";
  }
  return "?";
}

const std::vector<RenderMode>& allRenderModes() {
  static const std::vector<RenderMode> modes = {RenderMode::Reference, RenderMode::Direct,
                                                RenderMode::Proxy, RenderMode::Resample};
  return modes;
}

Result<RenderMode> parseRenderMode(const std::string& name) {
  for (RenderMode m : allRenderModes())
    if (name == toString(m)) return m;
  return Error{"unknown mode '" + name + "'; expected one of: reference, direct, proxy, resample"};
}

struct RenderSession::Renderers {
  std::unique_ptr<ReferenceRenderer> reference;
  std::unique_ptr<DirectRenderer> direct;
  std::unique_ptr<ProxyRenderer> proxy;
  std::unique_ptr<ResampleRenderer> resample;
  std::string resampleField;  ///< field label of the grid behind `resample`
  std::string resampleGrid;   ///< "NxNxN"
  bool resampleHalf = false;  ///< RG16F texture
};

RenderSession::RenderSession(const Model& model, ScalarFieldRef field,
                             RenderSessionOptions options)
    : model_(model),
      field_(std::move(field)),
      options_(std::move(options)),
      renderers_(std::make_unique<Renderers>()) {}

RenderSession::~RenderSession() {
  // Renderers hold device objects: release them before a context the session owns.
  renderers_.reset();
  ownContext_.reset();
}

void RenderSession::setField(ScalarFieldRef field) {
  field_ = std::move(field);
  renderers_->direct.reset();
  renderers_->proxy.reset();
  // A grid file holds one field; a built grid is rebuilt for the new one.
  renderers_->resample.reset();
  for (RenderMode m : {RenderMode::Direct, RenderMode::Proxy, RenderMode::Resample}) {
    setupSeconds_.erase(m);
    warmupSeconds_.erase(m);
  }
  warmed_.clear();  // new pipelines compile again
}

Status RenderSession::ensureContext() {
  if (context_) return Ok{};
  if (options_.context) {
    context_ = options_.context;
    return Ok{};
  }
  VulkanContextBuilder builder;
  builder.setApplicationName(options_.applicationName).fromEnvironment();
  if (!options_.deviceName.empty()) builder.setDeviceName(options_.deviceName);
  auto ctx = builder.build();
  if (!ctx) return Error{ctx.error()};
  ownContext_ = std::move(*ctx);
  context_ = ownContext_.get();
  return Ok{};
}

double RenderSession::setupSeconds(RenderMode mode) const {
  auto it = setupSeconds_.find(mode);
  return it == setupSeconds_.end() ? 0.0 : it->second;
}

double RenderSession::warmupSeconds(RenderMode mode) const {
  auto it = warmupSeconds_.find(mode);
  return it == warmupSeconds_.end() ? 0.0 : it->second;
}

Status RenderSession::prepare(RenderMode mode) {
  const auto start = std::chrono::steady_clock::now();
  Renderers& r = *renderers_;
  switch (mode) {
    case RenderMode::Reference:
      if (!r.reference) r.reference = std::make_unique<ReferenceRenderer>(model_);
      break;
    case RenderMode::Direct:
      if (!r.direct) {
        if (auto s = ensureContext(); !s) return s;
        auto d = DirectRenderer::create(*context_, model_, field_);
        if (!d) return Error{d.error()};
        r.direct = std::move(*d);
      }
      break;
    case RenderMode::Proxy:
      if (!r.proxy) {
        if (options_.cachePath.empty())
          return Error{"proxy mode needs a proxy cache (xiray-precompute MODEL --out CACHE)"};
        if (!proxyTable_) {
          auto table = readProxyCache(options_.cachePath, modelGeometryHashString(model_));
          if (!table) return Error{table.error()};
          proxyTable_ = std::move(*table);
        }
        if (auto s = ensureContext(); !s) return s;
        auto p = ProxyRenderer::create(*context_, model_, field_, *proxyTable_);
        if (!p) return Error{p.error()};
        r.proxy = std::move(*p);
      }
      break;
    case RenderMode::Resample:
      if (!r.resample) {
        ResampleGrid grid;
        if (!options_.gridPath.empty()) {
          auto read = readResampleGrid(options_.gridPath, modelGeometryHashString(model_));
          if (!read) return Error{read.error()};
          grid = std::move(*read);
          if (grid.field != field_.label)
            return Error{"resample grid '" + options_.gridPath + "' holds field '" + grid.field +
                         "', but the session renders '" + field_.label + "'"};
          // The geometry hash does not see the field's values: a grid of older values (another
          // version of the model's data, or of a built-in model) would render them silently.
          const std::string values = fieldValuesHashString(model_, field_);
          if (grid.fieldHash.empty())
            return Error{"resample grid '" + options_.gridPath +
                         "' was written before grids recorded their field values "
                         "(attribute field_hash), so it cannot be checked against the model's '" +
                         field_.label + "': build it again (xiray-precompute --resample)"};
          if (grid.fieldHash != values)
            return Error{"resample grid '" + options_.gridPath + "' holds other values of '" +
                         field_.label + "' than the model's (field_hash " + grid.fieldHash +
                         ", the model's " + values +
                         "): build it again (xiray-precompute --resample)"};
        } else {
          ResampleOptions ro;
          ro.samples = options_.resampleSamples;
          ro.threads = options_.threads;
          ro.progress = options_.progress;
          ResampleReport report;
          auto built = buildResampleGrid(model_, field_, ro, &report);
          if (!built) return Error{built.error()};
          grid = std::move(*built);
          gridBuildSeconds_ = report.seconds;
        }
        if (auto s = ensureContext(); !s) return s;
        auto rr = ResampleRenderer::create(*context_, grid, model_.bounds());
        if (!rr) return Error{rr.error()};
        r.resample = std::move(*rr);
        r.resampleField = grid.field;
        r.resampleGrid = std::to_string(grid.size[0]) + "x" + std::to_string(grid.size[1]) + "x" +
                         std::to_string(grid.size[2]);
        r.resampleHalf = r.resample->textureFormat() != VK_FORMAT_R32G32_SFLOAT;
      }
      break;
  }
  setupSeconds_[mode] += secondsSince(start);
  return Ok{};
}

Result<FrameOutcome> RenderSession::render(RenderMode mode, const FrameSettings& settings) {
  if (settings.doublePrecision && mode != RenderMode::Direct && mode != RenderMode::Reference)
    return Error{std::string("double precision: the ") + toString(mode) +
                 " mode has float shaders only (double is offered by direct and reference)"};
  if (auto s = prepare(mode); !s) return Error{s.error()};
  const auto frame = [&](const FrameSettings& s) -> Result<FrameOutcome> {
    switch (mode) {
      case RenderMode::Reference: return renderReference(s);
      case RenderMode::Direct: return renderDirect(s);
      case RenderMode::Proxy: return renderProxy(s);
      case RenderMode::Resample: return renderResample(s);
    }
    return Error{"unreachable"};
  };
  const auto key =
      std::make_tuple(mode, settings.doublePrecision, settings.lookup, settings.integration);
  if (mode != RenderMode::Reference && !warmed_.count(key)) {
    FrameSettings small = settings;
    small.width = small.height = 16;
    const auto start = std::chrono::steady_clock::now();
    if (auto w = frame(small); !w) return Error{w.error()};
    const double seconds = secondsSince(start);
    warmupSeconds_[mode] += seconds;
    setupSeconds_[mode] += seconds;
    warmed_.insert(key);
  }
  Result<FrameOutcome> out = frame(settings);
  if (out) out->mode = mode;
  return out;
}

Result<FrameOutcome> RenderSession::renderReference(const FrameSettings& s) {
  ReferenceOptions options;
  options.integral.step = s.step;
  options.integral.method = s.integration;
  options.background = s.background;
  options.threads = options_.threads;
  options.progress = options_.progress;
  RenderStatistics st;
  ReferenceRenderer::Convergence convergence;
  auto image = s.converged
                   ? renderers_->reference->renderConverged(s.camera, s.width, s.height, field_,
                                                            s.transferFunction, options,
                                                            s.convergedTolerance, 6,
                                                            &convergence, &st)
                   : renderers_->reference->render(s.camera, s.width, s.height, field_,
                                                   s.transferFunction, options, &st);
  if (!image) return Error{image.error()};
  FrameOutcome out;
  out.image = std::move(*image);
  out.seconds = s.converged ? convergence.seconds : st.seconds;
  out.counters = {{"integration", integrationMethodName(s.integration)},
                  {"rays", st.rays},
                  {"raysHit", st.raysHit},
                  {"segments", st.segments},
                  {"samples", st.samples},
                  {"newtonIterations", st.newtonIterations},
                  {"newtonIterationsPerSample", st.newtonIterationsPerSample()},
                  {"newtonRetries", st.newtonRetries},
                  {"newtonFailures", st.newtonFailures},
                  {"terminatedEarly", st.terminatedEarly},
                  {"step", st.step},
                  {"referenceStep", st.referenceStep},
                  {"threads", resolveThreadCount(options_.threads)}};
  if (s.converged) {
    out.counters.push_back({"convergedHalvings", convergence.halvings});
    out.counters.push_back({"convergedChange", convergence.change});
  }
  return out;
}

Result<FrameOutcome> RenderSession::renderDirect(const FrameSettings& s) {
  DirectOptions options;
  options.integral.step = s.step;
  options.integral.method = s.integration;
  options.background = s.background;
  options.doublePrecision = s.doublePrecision;
  DirectStatistics st;
  auto frame = timedGpuFrame(*context_, [&] {
    return renderers_->direct->render(s.camera, s.width, s.height, s.transferFunction, options,
                                      &st);
  });
  if (!frame) return frame;
  FrameOutcome& out = *frame;
  out.passes = {{"peel", st.peel.peelMs()}, {"integrate", st.peel.consumerMs()}};
  out.counters = {{"integration", integrationMethodName(s.integration)},
                  {"precision", s.doublePrecision ? "double" : "float"},
                  {"layers", st.peel.layers},
                  {"samples", st.samples},
                  {"newtonIterations", st.newtonIterations},
                  {"newtonIterationsPerSample",
                   st.samples > 0 ? double(st.newtonIterations) / double(st.samples) : 0.0},
                  {"newtonFailures", st.newtonFailures},
                  {"samplesOutside", st.samplesOutside},
                  {"retrySegments", st.retrySegments}};
  return frame;
}

Result<FrameOutcome> RenderSession::renderProxy(const FrameSettings& s) {
  ProxyOptions options;
  options.integral.step = s.step;
  options.integral.method = s.integration;
  options.background = s.background;
  options.lookup = s.lookup;
  ProxyStatistics st;
  auto frame = timedGpuFrame(*context_, [&] {
    return renderers_->proxy->render(s.camera, s.width, s.height, s.transferFunction, options,
                                     &st);
  });
  if (!frame) return frame;
  FrameOutcome& out = *frame;
  out.passes = {{"peel", st.peelMs}, {"integrate", st.integrateMs}};
  out.counters = {{"integration", integrationMethodName(s.integration)},
                  {"lookup", toString(options.lookup)},
                  {"layers", st.peel.layers},
                  {"segments", st.segments},
                  {"samples", st.samples},
                  {"fallbackSegments", st.fallbackSegments},
                  {"fallbackFraction", st.fallbackFraction()},
                  {"newtonIterations", st.newtonIterations},
                  {"newtonFailures", st.newtonFailures}};
  return frame;
}

Result<FrameOutcome> RenderSession::renderResample(const FrameSettings& s) {
  // Rescale onto the field's own range, as the other modes do (the grid's range is the
  // sampled one, slightly narrower).
  TransferFunction tf = s.transferFunction;
  if (tf.rescale) {
    auto range = scalarFieldRange(model_, field_);
    if (!range) return Error{range.error()};
    warnIfFinerThanFloat("resample mode", field_.label, range->first, range->second);
    tf = tf.rescaledTo(range->first, range->second);
  }
  ResampleRenderOptions options;
  options.integral.step = s.step;
  options.integral.method = s.integration;
  options.background = s.background;
  ResampleStatistics st;
  auto frame = timedGpuFrame(*context_, [&] {
    return renderers_->resample->render(s.camera, s.width, s.height, tf, options, &st);
  });
  if (!frame) return frame;
  FrameOutcome& out = *frame;
  out.passes = st.passes;
  out.counters = {{"integration", integrationMethodName(s.integration)},
                  {"grid", renderers_->resampleGrid},
                  {"texture", renderers_->resampleHalf ? "RG16F" : "RG32F"},
                  {"samples", st.samples},
                  {"tested", st.tested},
                  {"raysHit", st.raysHit}};
  if (options_.gridPath.empty()) out.counters.push_back({"gridBuildSeconds", gridBuildSeconds_});
  return frame;
}

}  // namespace xiray
