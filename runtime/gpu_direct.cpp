#include "runtime/gpu_direct.h"

#include <algorithm>
#include <string>
#include <tuple>

#include "runtime/reference_renderer.h"
#include "shaders/shared/direct.h"

namespace xiray {

Result<std::unique_ptr<DirectRenderer>> DirectRenderer::create(const VulkanContext& ctx,
                                                               const Model& model,
                                                               const ScalarFieldRef& field,
                                                               const DepthPeelingOptions& peeling) {
  std::unique_ptr<DirectRenderer> r(new DirectRenderer(ctx, model));
  r->field_ = field;
  Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, model, peeling, &field);
  if (!peeler) return Error{"direct mode: " + peeler.error()};
  r->peeler_ = std::move(*peeler);
  Result<SegmentWorkList> list = SegmentWorkList::create(ctx);
  if (!list) return Error{"direct mode: " + list.error()};
  r->workList_ = std::move(*list);
  if (ctx.hasShaderFloat64()) {
    // The double variant reads the element buffers in double (shaders/real.glsl).
    Result<GpuModelData> data = packModel(model, &field);
    if (!data) return Error{"direct mode: " + data.error()};
    Result<GpuModelBuffers> buffers = GpuModelBuffers::upload(ctx, *data, true);
    if (!buffers) return Error{"direct mode (double): " + buffers.error()};
    r->doubleBuffers_ = std::move(*buffers);
    r->hasDouble_ = true;
  }
  const IntegrationMethod defaultMethod = IntegralOptions{}.method;
  for (bool doublePrecision : {false, true}) {
    if (doublePrecision && !r->hasDouble_) continue;
    Result<Kernels*> k = r->kernels(doublePrecision, defaultMethod);
    if (!k) return Error{k.error()};
  }
  return r;
}

Result<DirectRenderer::Kernels*> DirectRenderer::kernels(bool doublePrecision,
                                                         IntegrationMethod method) {
  std::optional<Kernels>& slot = kernels_[doublePrecision ? 1 : 0][static_cast<int>(method)];
  if (slot) return &*slot;
  const std::string mode = doublePrecision ? "direct mode (double): " : "direct mode: ";
  // The element buffers (float or double), the layer images, the pixel state, the transfer
  // function and the counters, + the lists for the work list's kernel (runtime/segment_list.h).
  const auto modeBindings = [doublePrecision](bool list) {
    std::vector<ResourceBinding> b = elementBindings(doublePrecision);
    b.push_back({gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
    b.push_back({gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
    b.push_back({gpu::kBindingDirectState, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
    b.push_back({gpu::kBindingTransferFunction, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER});
    b.push_back({gpu::kBindingDirectCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
    if (list) b.insert(b.end(), std::begin(kSegmentListBindings), std::end(kSegmentListBindings));
    return b;
  };
  // Specialised to the model's coordinate system and field kind where all elements share them
  // (shaders/shared/specialization.h), and to the classification; the double variant's
  // elements are the same.
  std::vector<Specialisation> specialisations = peeler_->modelBuffers().specialisations;
  specialisations.push_back({gpu::kSpecIntegration, static_cast<uint32_t>(method)});
  const GpuModelBuffers& buffers = doublePrecision ? doubleBuffers_ : peeler_->modelBuffers();
  const std::string suffix = doublePrecision ? "_d" : "";
  Kernels made;
  for (auto [name, kernel, list] : {std::tuple{"direct", &made.pixel, false},
                                    std::tuple{"direct_list", &made.list, true},
                                    std::tuple{"direct_retry", &made.retry, true}}) {
    Result<ComputeKernel> k = ComputeKernel::create(ctx_, name + suffix, modeBindings(list),
                                                    sizeof(gpu::DirectPush), specialisations);
    if (!k) return Error{mode + k.error()};
    *kernel = std::move(*k);
    buffers.bindTo(kernel->resources());
  }
  slot = std::move(made);
  return &*slot;
}

Result<Image> DirectRenderer::render(const Camera& camera, int width, int height,
                                     const TransferFunction& transferFunction,
                                     const DirectOptions& options, DirectStatistics* statistics) {
  if (options.doublePrecision && !hasDouble_)
    return Error{"direct mode: double precision needs shaderFloat64, which the device '" +
                 ctx_.deviceName() + "' does not have (use float, or --mode reference)"};
  Result<Kernels*> kernels = this->kernels(options.doublePrecision, options.integral.method);
  if (!kernels) return Error{kernels.error()};
  const ComputeKernel& kernel = options.workList ? (*kernels)->list : (*kernels)->pixel;
  Result<PeeledFrame> frame = preparePeeledFrame(ctx_, model_, field_, transferFunction,
                                                 options.integral, width, height,
                                                 gpu::kDirectCounterCount, kernel, frameBuffers_,
                                                 "direct mode");
  if (!frame) return Error{frame.error()};

  gpu::DirectPush push{};
  push.camera = toGpuCamera(camera, width, height);
  push.step = float(frame->steps.step);
  push.stepRatio = float(frame->steps.stepRatio);
  push.transferPointCount = gpu::uint(frame->transferFunction.points.size());
  push.maxIterations = gpu::uint(options.doublePrecision ? options.doubleMaxIterations
                                                         : options.maxIterations);
  push.residualTolerance = float(options.doublePrecision ? options.doubleResidualTolerance
                                                         : options.residualTolerance);
  push.xiSlack = float(options.xiSlack);
  std::unique_ptr<PeeledLayerConsumer> consumer;
  if (options.workList) {
    ComputeKernel& retry = (*kernels)->retry;
    frame->bindTo(retry);
    const std::vector<SegmentListPass> passes = {{&kernel, &push, SegmentListKind::Segments},
                                                 {&retry, &push, SegmentListKind::Fallbacks}};
    if (Status s = workList_.prepare(ctx_, width, height, *frame, passes); !s)
      return Error{"direct mode: " + s.error()};
    consumer = std::make_unique<SegmentListConsumer>(workList_, passes, push.camera,
                                                     frame->counters, gpu::kDirectCounterCount);
  } else {
    consumer = std::make_unique<PeeledLayerConsumer>(kernel, &push, width, height,
                                                     frame->counters, gpu::kDirectCounterCount);
  }
  Result<PeelStatistics> peel = peeler_->peel(camera, width, height, *consumer);
  if (!peel) return Error{"direct mode: " + peel.error()};

  if (const int64_t cut = consumer->total(gpu::kCounterWalksCutShort); cut > 0)
    return Error{walksCutShortMessage("direct", cut)};
  Image image = frame->readImage(width, height, options.background);
  if (statistics) {
    statistics->peel = *peel;
    statistics->samples = consumer->total(gpu::kCounterSamples);
    statistics->newtonFailures = consumer->total(gpu::kCounterFailures);
    statistics->newtonIterations = consumer->total(gpu::kCounterNewtonIterations);
    statistics->samplesOutside = consumer->total(gpu::kDirectCounterOutside);
    statistics->retrySegments = consumer->total(gpu::kDirectCounterRetrySegments);
  }
  return image;
}

}  // namespace xiray
