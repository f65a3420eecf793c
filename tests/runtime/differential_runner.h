#pragma once
// Runs shaders/differential.comp (shaders/shared/differential.h) on a packed model for the
// [gpu] tests: items in, items out, in float or double.
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include <catch2/catch.hpp>

#include "core/camera.h"
#include "core/model.h"
#include "core/segments.h"
#include "core/transfer_function.h"
#include "runtime/gpu_model.h"
#include "runtime/peeled_frame.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/gpu_timestamps.h"
#include "shaders/shared/differential.h"
#include "shaders/shared/integral.h"
#include "tests/runtime/gpu_test_context.h"

namespace xiray::test {

// Tolerances per precision. Relative ones multiply the item's own scale (stated per test).
struct Precision {
  bool isDouble;
  double basis;     // absolute, Bernstein values and derivatives (|B| <= 1, |dB| <= 3)
  double relative;  // evaluation, conversion, Jacobian: × scale of the quantity
  double xi;        // Newton ξ agreement on well-conditioned points
  double residual;  // Newton |X(ξ_gpu) − x| / diameter on near-singular points
};
// Measured on lavapipe: float 3.1e-7, 1.4e-6, 3.4e-6, 1.8e-5; double 0, 7.8e-16, 7.5e-15,
// 5.2e-16.
inline constexpr Precision kFloat{false, 2e-6, 4e-6, 1e-5, 1e-4};
inline constexpr Precision kDouble{true, 1e-14, 1e-14, 1e-12, 1e-13};

/// Float and double. The double half belongs to every test: on a device without shaderFloat64
/// the test fails (after its float half) rather than passing on the float half alone.
inline std::vector<Precision> precisions(const VulkanContext& ctx) {
  std::vector<Precision> p{kFloat};
  if (ctx.hasShaderFloat64())
    p.push_back(kDouble);
  else
    FAIL_CHECK("the test device " << ctx.deviceName()
                                  << " has no shaderFloat64: the double half cannot run "
                                     "(lavapipe has it)");
  return p;
}


/// Three reals of an output item as a vector, nine (row-major) as a matrix.
inline Eigen::Vector3d vec(const double* p) { return {p[0], p[1], p[2]}; }
inline Eigen::Matrix3d rowMajor(const double* p) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p);
}

/// Calls f(ray, segment) for every exact segment (core/segments.h) of the n × n pixel rays of
/// `camera`, pixel by pixel, front to back.
template <typename F>
void forEachPixelSegment(const RaySegmenter& segmenter, const Camera& camera, int n, F&& f) {
  SegmentWorkspace ws;
  std::vector<RaySegment> segments;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const Ray ray = camera.rayAt(x + 0.5, y + 0.5, n, n);
      segmenter.trace(ray.origin, ray.direction, ws, segments);
      for (const RaySegment& seg : segments) f(ray, seg);
    }
}

/// One input item of the differential kernel, in double on the host.
struct DiffItem {
  double id = 0;  ///< element index or Bernstein degree
  Eigen::Vector3d a{0, 0, 0}, b{0, 0, 0}, c{0, 0, 0};
  std::array<double, 16> r{};  ///< input reals [10] to [25]
};

class DiffRunner {
 public:
  /// With `specialised`, the kernel gets the model's specialisation constants
  /// (GpuModelBuffers::specialisations), as the rendering modes' kernels do, and runs their
  /// code path for this model; without, the generic path (every element kind at run time).
  /// With `walk`, the kernel variant that runs kDiffNewtonWalk (and only that), pre-integrated
  /// with `preintegrated`, else sampled (kSpecIntegration).
  DiffRunner(VulkanContext& ctx, const Model& model, bool doublePrecision,
             const ScalarFieldRef* field = nullptr, bool specialised = false, bool walk = false,
             bool preintegrated = false)
      : ctx_(ctx), double_(doublePrecision) {
    Result<GpuModelData> data = packModel(model, field);
    if (!data) FAIL(data.error());
    Result<GpuModelBuffers> buffers = GpuModelBuffers::upload(ctx, *data, doublePrecision);
    if (!buffers) FAIL(buffers.error());
    model_ = std::move(*buffers);
    std::vector<ResourceBinding> bindings = elementBindings(doublePrecision);
    bindings.push_back({gpu::kBindingDiffInputs, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
    bindings.push_back({gpu::kBindingDiffOutputs, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER});
    bindings.push_back(
        {gpu::kBindingDiffTransferFunction, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER});
    std::vector<Specialisation> specialisations;
    if (specialised) specialisations = model_.specialisations;
    specialisations.push_back({gpu::kSpecIntegration, preintegrated
                                                          ? gpu::kIntegrationPreintegrated
                                                          : gpu::kIntegrationSampled});
    Result<ComputeKernel> k = ComputeKernel::create(
        ctx,
        walk ? (doublePrecision ? "differential_walk_d" : "differential_walk_f")
             : (doublePrecision ? "differential_d" : "differential_f"),
        bindings, sizeof(gpu::DiffPush), specialisations);
    if (!k) FAIL(k.error());
    kernel_ = std::move(*k);
    model_.bindTo(kernel_.resources());
    setTransferFunction(coolWarmPreset());
  }

  /// The transfer function kDiffTransferLookup and kDiffNewtonSegment read (uploaded as the
  /// renderers upload it; ready to use: not rescaled here).
  void setTransferFunction(const TransferFunction& tf) {
    Result<GpuBuffer> buffer = uploadTransferFunction(ctx_, tf);
    if (!buffer) FAIL(buffer.error());
    transfer_ = std::move(*buffer);
    transferPoints_ = static_cast<gpu::uint>(tf.points.size());
    kernel_.resources().setTexelBuffer(gpu::kBindingDiffTransferFunction, transfer_);
  }

  /// The camera kDiffCameraRay reads.
  void setCamera(const gpu::GpuCamera& camera) { camera_ = camera; }

  /// Runs `function` on the items; returns kDiffOutputStride doubles per item. With `timer`,
  /// the dispatch is timed as one pass called `passName`.
  std::vector<double> run(gpu::uint function, const std::vector<DiffItem>& items,
                          const gpu::GpuNewtonOptions& newton = {},
                          GpuTimestamps* timer = nullptr, const char* passName = "") {
    const size_t n = items.size();
    std::vector<double> in(n * gpu::kDiffInputStride, 0.0);
    for (size_t i = 0; i < n; ++i) {
      double* p = &in[i * gpu::kDiffInputStride];
      p[0] = items[i].id;
      for (int k = 0; k < 3; ++k) {
        p[1 + k] = items[i].a[k];
        p[4 + k] = items[i].b[k];
        p[7 + k] = items[i].c[k];
      }
      for (size_t k = 0; k < items[i].r.size(); ++k) p[10 + k] = items[i].r[k];
    }
    const size_t realBytes = double_ ? 8 : 4;
    Result<GpuBuffer> inBuffer =
        GpuBuffer::create(ctx_, in.size() * realBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    Result<GpuBuffer> outBuffer = GpuBuffer::create(
        ctx_, n * gpu::kDiffOutputStride * realBytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    REQUIRE(inBuffer.ok());
    REQUIRE(outBuffer.ok());
    if (double_) {
      std::memcpy(inBuffer->mapped(), in.data(), in.size() * 8);
    } else {
      float* f = static_cast<float*>(inBuffer->mapped());
      for (size_t i = 0; i < in.size(); ++i) f[i] = static_cast<float>(in[i]);
    }
    kernel_.resources().setBuffer(gpu::kBindingDiffInputs, *inBuffer);
    kernel_.resources().setBuffer(gpu::kBindingDiffOutputs, *outBuffer);
    gpu::DiffPush push{};
    push.function = function;
    push.count = static_cast<gpu::uint>(n);
    push.newton = newton;
    push.camera = camera_;
    push.transferPointCount = transferPoints_;
    const uint32_t groups =
        static_cast<uint32_t>((n + gpu::kDiffWorkgroupSize - 1) / gpu::kDiffWorkgroupSize);
    Status s = ctx_.submitAndWait([&](VkCommandBuffer cmd) {
      if (timer) {
        timer->reset(cmd);
        timer->begin(cmd, passName);
      }
      kernel_.record(cmd, &push, groups);
      if (timer) timer->end(cmd);
    });
    if (!s) FAIL(s.error());
    std::vector<double> out(n * gpu::kDiffOutputStride);
    if (double_) {
      std::memcpy(out.data(), outBuffer->mapped(), out.size() * 8);
    } else {
      const float* f = static_cast<const float*>(outBuffer->mapped());
      for (size_t i = 0; i < out.size(); ++i) out[i] = f[i];
    }
    return out;
  }

 private:
  VulkanContext& ctx_;
  bool double_;
  GpuModelBuffers model_;
  ComputeKernel kernel_;
  GpuBuffer transfer_;
  gpu::GpuCamera camera_{};
  gpu::uint transferPoints_ = 0;
};

}  // namespace xiray::test
