#include "runtime/gpu_direct.h"

#include <algorithm>

#include "runtime/reference_renderer.h"
#include "shaders/shared/direct.h"

namespace xiray {

PeeledLayerConsumer::PeeledLayerConsumer(const ComputeKernel& kernel, const void* push,
                                         int width, int height, GpuBuffer& counters,
                                         size_t counterCount)
    : kernel_(kernel),
      push_(push),
      width_(width),
      height_(height),
      counters_(counters),
      totals_(counterCount, 0) {}

void PeeledLayerConsumer::record(VkCommandBuffer cmd, const PeelLayerImages& images, int) {
  kernel_.resources().setStorageImage(gpu::kBindingLayerIds, images.ids);
  kernel_.resources().setStorageImage(gpu::kBindingLayerXiS, images.xiS);
  const uint32_t g = gpu::kPeelWorkgroupSize;
  kernel_.record(cmd, push_, (uint32_t(width_) + g - 1) / g, (uint32_t(height_) + g - 1) / g);
}

bool PeeledLayerConsumer::wantsMore() {
  auto* c = static_cast<uint32_t*>(counters_.mapped());
  for (size_t i = 0; i < totals_.size(); ++i) totals_[i] += c[i];
  const bool active = c[gpu::kCounterActive] > 0;
  std::fill(c, c + totals_.size(), 0u);  // the GPU is idle between layers
  return active;
}

Result<PeeledFrame> preparePeeledFrame(const VulkanContext& ctx, const Model& model,
                                       const ScalarFieldRef& field,
                                       const TransferFunction& transferFunction,
                                       const IntegralOptions& integral, int width, int height,
                                       size_t counterCount, const ComputeKernel& kernel,
                                       const std::string& mode) {
  if (Status v = transferFunction.validate(); !v) return Error{mode + ": " + v.error()};
  TransferFunction tf = transferFunction;
  if (tf.rescale) {
    Result<std::pair<double, double>> range = scalarFieldRange(model, field);
    if (!range) return Error{mode + ": " + range.error()};
    tf = tf.rescaledTo(range->first, range->second);
  }
  Result<ResolvedSteps> steps = resolveSteps(model.bounds(), integral, tf);
  if (!steps) return Error{mode + ": " + steps.error()};

  const size_t pixels = size_t(width) * height;
  Result<GpuBuffer> tfBuffer = uploadTransferFunction(ctx, tf);
  Result<GpuBuffer> state = GpuBuffer::create(ctx, pixels * sizeof(gpu::DirectPixelState),
                                              VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  Result<GpuBuffer> counters = GpuBuffer::create(ctx, counterCount * sizeof(uint32_t),
                                                 VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  for (const Result<GpuBuffer>* b : {&tfBuffer, &state, &counters})
    if (!*b) return Error{mode + ": " + b->error()};
  kernel.resources().setTexelBuffer(gpu::kBindingTransferFunction, *tfBuffer);
  kernel.resources().setBuffer(gpu::kBindingDirectState, *state);
  kernel.resources().setBuffer(gpu::kBindingDirectCounters, *counters);
  return PeeledFrame{std::move(tf), *steps, std::move(*tfBuffer), std::move(*state),
                     std::move(*counters)};
}

Image PeeledFrame::readImage(int width, int height, const Eigen::Vector3d& background) const {
  const auto* states = static_cast<const gpu::DirectPixelState*>(pixelState.mapped());
  Image image(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const gpu::vec4& a = states[size_t(y) * width + x].accumulated;
      const Eigen::Vector4d c = finishRay({a.x, a.y, a.z, a.w}, background);
      image.at(x, y) = {float(c[0]), float(c[1]), float(c[2]), float(c[3])};
    }
  return image;
}

Result<GpuBuffer> uploadTransferFunction(const VulkanContext& ctx, const TransferFunction& tf) {
  std::vector<gpu::GpuTransferPoint> points;
  points.reserve(tf.points.size());
  for (const TransferFunctionPoint& p : tf.points)
    points.push_back({{float(p.r), float(p.g), float(p.b), float(p.a)}, {float(p.x), 0, 0, 0}});
  return GpuBuffer::texelsFromSpan(ctx, std::span<const gpu::GpuTransferPoint>(points),
                                   VK_FORMAT_R32G32B32A32_SFLOAT);
}

Result<std::unique_ptr<DirectRenderer>> DirectRenderer::create(const VulkanContext& ctx,
                                                               const Model& model,
                                                               const ScalarFieldRef& field,
                                                               const DepthPeelingOptions& peeling) {
  std::unique_ptr<DirectRenderer> r(new DirectRenderer(ctx, model));
  r->field_ = field;
  Result<std::unique_ptr<DepthPeeler>> peeler = DepthPeeler::create(ctx, model, peeling, &field);
  if (!peeler) return Error{"direct mode: " + peeler.error()};
  r->peeler_ = std::move(*peeler);
  std::vector<ResourceBinding> bindings(std::begin(kElementBindings), std::end(kElementBindings));
  bindings.push_back({gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE});
  bindings.push_back({gpu::kBindingDirectState, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  bindings.push_back({gpu::kBindingTransferFunction, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER});
  bindings.push_back({gpu::kBindingDirectCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
  // Specialised to the model's coordinate system and field kind where all elements share them
  // (shaders/shared/specialization.h); the double variant's elements are the same.
  const std::vector<Specialisation>& specialisations = r->peeler_->modelBuffers().specialisations;
  Result<ComputeKernel> k = ComputeKernel::create(ctx, "direct", bindings,
                                                  sizeof(gpu::DirectPush), specialisations);
  if (!k) return Error{"direct mode: " + k.error()};
  r->kernel_ = std::move(*k);
  r->peeler_->modelBuffers().bindTo(r->kernel_.resources());
  if (ctx.hasShaderFloat64()) {
    // The double variant reads the element buffers in double (shaders/real.glsl).
    Result<GpuModelData> data = packModel(model, &field);
    if (!data) return Error{"direct mode: " + data.error()};
    Result<GpuModelBuffers> buffers = GpuModelBuffers::upload(ctx, *data, true);
    if (!buffers) return Error{"direct mode (double): " + buffers.error()};
    Result<ComputeKernel> kd =
        ComputeKernel::create(ctx, "direct_d", bindings, sizeof(gpu::DirectPush), specialisations);
    if (!kd) return Error{"direct mode (double): " + kd.error()};
    r->doubleBuffers_ = std::move(*buffers);
    r->kernelDouble_ = std::move(*kd);
    r->doubleBuffers_.bindTo(r->kernelDouble_.resources());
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
  const ComputeKernel& kernel = options.doublePrecision ? kernelDouble_ : kernel_;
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
  PeeledLayerConsumer consumer(kernel, &push, width, height, frame->counters,
                               gpu::kDirectCounterCount);
  Result<PeelStatistics> peel = peeler_->peel(camera, width, height, consumer);
  if (!peel) return Error{"direct mode: " + peel.error()};

  Image image = frame->readImage(width, height, options.background);
  if (statistics) {
    statistics->peel = *peel;
    statistics->samples = consumer.total(gpu::kCounterSamples);
    statistics->newtonFailures = consumer.total(gpu::kCounterFailures);
    statistics->newtonIterations = consumer.total(gpu::kCounterNewtonIterations);
    statistics->samplesOutside = consumer.total(gpu::kDirectCounterOutside);
  }
  return image;
}

}  // namespace xiray
