#pragma once
/// The `proxy` mode (docs/design.md §7 "Runtime lookup", §9): depth peeling
/// (runtime/depth_peeling.h) + proxy-ray interpolation per segment, float. Each segment
/// (face_in, (u,v)_in) → (face_out, (u,v)_out) of a peeled entry/exit pair looks up its
/// deviation curve once (the 16-proxy 4-D multilinear blend, or the seed's nearest proxy;
/// shaders/proxy.glsl, the twin of core/proxy.cpp lookupProxyCurve), and every sample
/// s_k = k·Δ (core/integral.h, the same world points as every mode) takes
/// ξ(t) = b(t) + δ(t), t = (s − s_in)/(s_out − s_in), with the element's baseline b (the
/// ξ-chord, the coordinates' linear map, or the fitted polynomial or spline G(q(x)), each exact
/// at both ends; core/proxy.h ProxySegmentBaseline). Affine elements use the baseline alone
/// (δ = 0). A segment whose valid weight is below ½ (or whose nearest proxy is invalid)
/// falls back to the direct mode's float Newton per sample and is counted. Segments are
/// integrated over the segment work list (runtime/segment_list.h): per layer one dispatch over
/// the completed segments, then one over the fallbacks. Each sample takes ξ(t) from b + δ
/// directly, or from the element's stations (core/proxy.h ProxyStations) where the cache gives
/// it some.
///
/// Fields: as DirectRenderer (packModel).
/// Silhouettes: the proxy mode peels the inflated exterior surface by default, as the direct
/// mode does (DepthPeelingOptions::inflateBoundary, runtime/depth_peeling.h), so that rays
/// grazing the curved surface keep their segments. An end is confirmed when its refinement
/// finds the crossing of the exact face itself (shaders/face_hit.glsl refinePeeledHit): not a
/// conservative hit of the inflated surface, nor a crossing of an interior face's extension
/// beyond its rim next to the surface. A segment with an unconfirmed end goes to the Newton
/// fallback, whose point location skips the samples outside the element; an unconfirmed entry
/// does not replace a confirmed pending one (the rim of an interior face, shaders/direct.comp;
/// on the work list shaders/shared/segment_list.h kSegmentConflict). Between confirmed ends a
/// ray may still leave the element and re-enter it where it dips out through a concave part
/// of the surface by less than the inflation (a chord across the edge of the heart's cavity),
/// with no fragment there: curve samples whose ξ lies beyond the unit cube by more than the
/// table's tolerance (ProxyTable::tolerance) are skipped. On the 512² heart (orbit 30,20,
/// radial_strain, three-band, the bench cache) pixels off by more than 0.1 against the
/// reference: 19 on the flat peeling (RMSE 0.0032), 13 on the inflated one before these rules
/// (RMSE 0.00097), 0 now (RMSE 0.00013); fallbacks 0 → 1.6 % of the segments. The flat
/// peeling (DepthPeelingOptions{}) stays available.
/// Limitations: a stretch outside the element whose curve ξ stays within the tolerance of the
/// unit cube (a curve less accurate than the table says, or the first and last samples of such
/// a dip) is sampled; the fallback's Newton runs in its own kernel, so a sample at an element's
/// surface may locate differently there than on the per-pixel path (ProxyOptions::workList).

#include <cstdint>
#include <memory>
#include <optional>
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
  /// Blend (docs/design.md §7) or the seed's nearest proxy (for comparison; shows seams).
  ProxyLookupMode lookup = ProxyLookupMode::Blend;
  /// Integrate over the segment work list (runtime/segment_list.h; fallback segments in a
  /// second Newton pass), the default, or per pixel in every layer (the same image; kept for
  /// comparison).
  bool workList = true;
  /// Newton per sample of fallback segments, float (docs/design.md §4 float defaults).
  int maxIterations = 8;
  double residualTolerance = 1e-6;
  double xiSlack = 1e-6;
};

struct ProxyStatistics {
  PeelStatistics peel;
  int64_t samples = 0;           ///< samples composited (proxy and fallback)
  int64_t segments = 0;          ///< entry/exit pairs integrated
  int64_t fallbackSegments = 0;  ///< segments integrated by Newton (valid weight < ½)
  int64_t newtonFailures = 0;    ///< fallback samples skipped: Newton not Inside after retry
  int64_t newtonIterations = 0;  ///< Newton iterations of the fallback samples
  /// GPU time of the peeling passes (gather, sort, select) and of the integration (the consumer),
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
                                                       const DepthPeelingOptions& peeling =
                                                           DepthPeelingOptions{
                                                               .inflateBoundary = true});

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
    /// The work list's Newton pass over the fallback segments (XIRAY_PROXY_FALLBACK): no
    /// lookup, so one per classification, shared by both lookups' Kernels.
    const ComputeKernel* fallback = nullptr;
  };
  /// The kernels of a lookup mode and a classification (kSpecIntegration), created on first
  /// use (create() makes the default ones, so that their compilation is part of the setup).
  Result<const Kernels*> kernelsFor(uint32_t lookup, IntegrationMethod method);
  const VulkanContext& ctx_;
  const Model& model_;
  ScalarFieldRef field_;
  std::unique_ptr<DepthPeeler> peeler_;
  GpuProxyTable table_;
  /// The model's and the table's specialisations (shaders/shared/specialization.h).
  std::vector<Specialisation> specialisations_;
  /// Per lookup mode (kProxyLookupBlend, kProxyLookupNearest) and IntegrationMethod: its
  /// kernels, once created.
  Kernels kernels_[2][2];
  bool hasKernel_[2][2] = {{false, false}, {false, false}};
  /// Per IntegrationMethod: the fallback pass (Kernels::fallback), once created.
  std::optional<ComputeKernel> fallbacks_[2];
  SegmentWorkList workList_;
  PeeledFrameBuffers frameBuffers_;  ///< kept between frames
};

}  // namespace xiray
