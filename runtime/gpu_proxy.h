#pragma once
/// The `proxy` mode (DESIGN.md §7 "Runtime lookup", §9): depth peeling
/// (runtime/depth_peeling.h) + proxy-ray interpolation per segment, float. Each segment
/// (face_in, (u,v)_in) → (face_out, (u,v)_out) of a peeled entry/exit pair looks up its
/// deviation curve once (the 16-proxy 4-D multilinear blend, or the seed's nearest proxy;
/// shaders/proxy.glsl, the twin of core/proxy.cpp lookupProxyCurve), and every sample
/// s_k = k·Δ (core/integral.h, the same world points as every mode) takes
/// ξ(t) = ξ_in + t(ξ_out − ξ_in) + δ(t), t = (s − s_in)/(s_out − s_in). Affine elements use the
/// ξ-chord alone. A segment whose valid weight is below ½ (or whose nearest proxy is invalid)
/// falls back to the direct mode's float Newton per sample and is counted. Segments are
/// integrated over the segment work list (runtime/segment_list.h): per layer one dispatch over
/// the completed segments, then one over the fallbacks. Each sample takes ξ(t) from b + δ
/// directly, or from the element's stations (core/proxy.h ProxyStations) where the cache gives
/// it some.
///
/// Fields: as DirectRenderer (packModel).
/// Silhouettes: with DepthPeelingOptions::inflateBoundary (runtime/depth_peeling.h; off by
/// default here, on in the direct mode) a segment with an end on the inflated surface whose
/// exact crossing is not found goes to the Newton fallback, whose point location skips the
/// samples outside the element. On the 512² heart that cut the pixels off by more than 0.1
/// from 19 to 13 and the RMSE from 0.0032 to 0.0010, but the 64² tongue:2 got a pixel off by
/// 0.17 (RMSE 0.0021, was 0.00015): the direct mode's rule for entries at the rim of an
/// interior face is not ported yet, so the proxy mode keeps the flat peeling.
/// Limitations: an interior segment end whose refinement on the exact face fails keeps the
/// rasterised ξ.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/camera.h"
#include "core/field.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/model.h"
#include "core/proxy.h"
#include "core/transfer_function.h"
#include "runtime/depth_peeling.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/segment_list.h"
#include "shaders/shared/proxy.h"

namespace xiray {

/// A ProxyTable on a device in the layout of shaders/shared/proxy.h: per element the affine
/// flag, per proxy its centroid index (or invalid), the centroids [K][C−2][3] as float, and
/// the parameters k and C (for the push constants).
struct GpuProxyTable {
  GpuBuffer affine, clusters, centroids, baselines, polynomials;
  int facePoints = 0;
  int baselineDegree = 0;  ///< d of the polynomial baselines (push constant)
  int baselineSpline = 0;  ///< n of the spline baselines (push constant)
  int controlPoints = 0;
  int elementCount = 0;
  uint32_t clusterCount = 0;

  /// Uploads `table` as uniform texel buffers; fails when it is inconsistent, C exceeds
  /// gpu::kProxyMaxControlPoints (10, shaders/shared/proxy.h), a cluster index is neither < K
  /// nor kInvalidProxy, or a table has more texels than the device's maxTexelBufferElements
  /// (the message names which).
  static Result<GpuProxyTable> upload(const VulkanContext& ctx, const ProxyTable& table);
  /// Points the kBindingProxy{Affine,Clusters,Centroids,Baseline,Polynomial} bindings of
  /// `resources` here.
  void bindTo(const PipelineResources& resources) const;
};

/// The five proxy-table bindings (uniform texel buffers), for PipelineResources::create.
inline constexpr ResourceBinding kProxyTableBindings[] = {
    {gpu::kBindingProxyBaseline, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
    {gpu::kBindingProxyPolynomial, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
    {gpu::kBindingProxyAffine, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
    {gpu::kBindingProxyClusters, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
    {gpu::kBindingProxyCentroids, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER}};

struct ProxyOptions {
  IntegralOptions integral;
  /// Composited behind the volume (linear RGB in [0, 1]).
  Eigen::Vector3d background{0.0, 0.0, 0.0};
  /// Blend (DESIGN.md §7) or the seed's nearest proxy (for comparison; shows seams).
  ProxyLookupMode lookup = ProxyLookupMode::Blend;
  /// Integrate over the segment work list (runtime/segment_list.h; fallback segments in a
  /// second Newton pass), the default, or per pixel in every layer (the same image; kept for
  /// comparison).
  bool workList = true;
  /// Newton per sample of fallback segments, float (DESIGN.md §4 float defaults).
  int maxIterations = 8;
  double residualTolerance = 1e-5;
  double xiSlack = 1e-6;
};

struct ProxyStatistics {
  PeelStatistics peel;
  int64_t samples = 0;           ///< samples composited (proxy and fallback)
  int64_t segments = 0;          ///< entry/exit pairs integrated
  int64_t fallbackSegments = 0;  ///< segments integrated by Newton (valid weight < ½)
  int64_t newtonFailures = 0;    ///< fallback samples skipped: Newton not Inside after retry
  int64_t newtonIterations = 0;  ///< Newton iterations of the fallback samples
  /// GPU time of the peeling passes (nearest + select) and of the integration (the consumer),
  /// summed over the layers, milliseconds (timestamp queries).
  double peelMs = 0.0, integrateMs = 0.0;
  double fallbackFraction() const {
    return segments > 0 ? static_cast<double>(fallbackSegments) / segments : 0.0;
  }
};

class ProxyRenderer {
 public:
  /// Uploads the model with the field `field` and the proxy table, builds the peeling and the
  /// integrator. `model` must outlive the renderer; `proxyTable` is copied to the device (it
  /// must belong to `model`: same element count and, when set, the same model hash).
  static Result<std::unique_ptr<ProxyRenderer>> create(const VulkanContext& ctx,
                                                       const Model& model,
                                                       const ScalarFieldRef& field,
                                                       const ProxyTable& proxyTable,
                                                       const DepthPeelingOptions& peeling = {});

  /// Renders width × height; a transfer function with rescale = true is stretched onto the
  /// field's range first (as the reference renderer does).
  Result<Image> render(const Camera& camera, int width, int height,
                       const TransferFunction& transferFunction, const ProxyOptions& options,
                       ProxyStatistics* statistics = nullptr);

 private:
  ProxyRenderer(const VulkanContext& ctx, const Model& model) : ctx_(ctx), model_(model) {}
  /// The kernels specialised to lookup mode `lookup` (kProxyLookup*), created on first use.
  struct Kernels {
    ComputeKernel perPixel;  ///< shaders/proxy.comp
    ComputeKernel list;      ///< its XIRAY_SEGMENT_LIST variant
  };
  Result<const Kernels*> kernelsFor(uint32_t lookup);
  const VulkanContext& ctx_;
  const Model& model_;
  ScalarFieldRef field_;
  std::unique_ptr<DepthPeeler> peeler_;
  GpuProxyTable table_;
  /// The model's and the table's specialisations (shaders/shared/specialization.h).
  std::vector<Specialisation> specialisations_;
  /// Per lookup mode (kProxyLookupBlend, kProxyLookupNearest): its kernels, once created.
  Kernels kernels_[2];
  bool hasKernel_[2] = {false, false};
  /// The work list's Newton pass over the fallback segments (XIRAY_PROXY_FALLBACK).
  ComputeKernel fallbackKernel_;
  SegmentWorkList workList_;
};

}  // namespace xiray
