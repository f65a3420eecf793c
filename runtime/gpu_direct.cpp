#include "runtime/gpu_direct.h"

#include <algorithm>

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
  // The element buffers (float or double), the layer images, the pixel state, the transfer
  // function and the counters, + the lists for the work list's kernel (runtime/segment_list.h).
  const auto modeBindings = [](bool doublePrecision, bool list) {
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
  // (shaders/shared/specialization.h); the double variant's elements are the same.
  const std::vector<Specialisation>& specialisations = r->peeler_->modelBuffers().specialisations;
  Result<ComputeKernel> k = ComputeKernel::create(ctx, "direct", modeBindings(false, false),
                                                  sizeof(gpu::DirectPush), specialisations);
  if (!k) return Error{"direct mode: " + k.error()};
  r->kernel_ = std::move(*k);
  r->peeler_->modelBuffers().bindTo(r->kernel_.resources());
  for (auto [name, kernel] : {std::pair{"direct_list", &r->listKernel_},
                              std::pair{"direct_retry", &r->retryKernel_}}) {
    Result<ComputeKernel> kl = ComputeKernel::create(ctx, name, modeBindings(false, true),
                                                     sizeof(gpu::DirectPush), specialisations);
    if (!kl) return Error{"direct mode: " + kl.error()};
    *kernel = std::move(*kl);
    r->peeler_->modelBuffers().bindTo(kernel->resources());
  }
  Result<SegmentWorkList> list = SegmentWorkList::create(ctx);
  if (!list) return Error{"direct mode: " + list.error()};
  r->workList_ = std::move(*list);
  if (ctx.hasShaderFloat64()) {
    // The double variant reads the element buffers in double (shaders/real.glsl).
    Result<GpuModelData> data = packModel(model, &field);
    if (!data) return Error{"direct mode: " + data.error()};
    Result<GpuModelBuffers> buffers = GpuModelBuffers::upload(ctx, *data, true);
    if (!buffers) return Error{"direct mode (double): " + buffers.error()};
    Result<ComputeKernel> kd =
        ComputeKernel::create(ctx, "direct_d", modeBindings(true, false), sizeof(gpu::DirectPush),
                              specialisations);
    if (!kd) return Error{"direct mode (double): " + kd.error()};
    r->doubleBuffers_ = std::move(*buffers);
    r->kernelDouble_ = std::move(*kd);
    r->doubleBuffers_.bindTo(r->kernelDouble_.resources());
    for (auto [name, kernel] : {std::pair{"direct_list_d", &r->listKernelDouble_},
                                std::pair{"direct_retry_d", &r->retryKernelDouble_}}) {
      Result<ComputeKernel> kld = ComputeKernel::create(ctx, name, modeBindings(true, true),
                                                        sizeof(gpu::DirectPush), specialisations);
      if (!kld) return Error{"direct mode (double): " + kld.error()};
      *kernel = std::move(*kld);
      r->doubleBuffers_.bindTo(kernel->resources());
    }
    r->hasDouble_ = true;
  }
  return r;
}

Result<Image> DirectRenderer::render(const Camera& camera, int width, int height,
                                     const TransferFunction& transferFunction,
                                     const DirectOptions& options, DirectStatistics* statistics) {
  if (options.doublePrecision && !hasDouble_)
    return Error{"direct mode: double precision needs shaderFloat64, which the device '" +
                 ctx_.deviceName() + "' does not have (use float, or --mode reference)"};
  const ComputeKernel& kernel = options.workList
                                    ? (options.doublePrecision ? listKernelDouble_ : listKernel_)
                                    : (options.doublePrecision ? kernelDouble_ : kernel_);
  Result<PeeledFrame> frame = preparePeeledFrame(ctx_, model_, field_, transferFunction,
                                                 options.integral, width, height,
                                                 gpu::kDirectCounterCount, kernel, "direct mode");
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
    ComputeKernel& retry = options.doublePrecision ? retryKernelDouble_ : retryKernel_;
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
