#pragma once
/// Depth peeling of the tessellated element faces (docs/design.md §5 GPU path; the seed's method,
/// with the layers taken from per-pixel fragment lists): one raster pass per frame gathers
/// every fragment into its pixel's list, then one layer per step is selected from the lists
/// and handed to a LayerConsumer (a rendering mode) before the next, so a consumer holds a few
/// full-screen images whatever the depth complexity. Ties between coincident faces of
/// neighbouring elements are ordered by (depth, exit-before-entry, element id) within a
/// tolerance ε, so they never z-fight (shaders/shared/peel.h documents the passes). Peeling
/// stops when a layer adds no pixel, when the consumer needs no more (every pixel opaque), or
/// at maxLayers.
///
/// Cost: the raster pass shades every fragment once, one compute pass chains each pixel's
/// fragments in layer order, and a layer costs a compute pass that takes the next of the chain
/// (the classic peel rasterised all faces twice per layer; on lavapipe the heart at 512² took
/// 0.9 s of peeling for 12 layers that way). Memory: 28 bytes per fragment (arrays grown on
/// demand, kept between frames) and 4 per pixel; a frame with
/// more fragments than the device's maxStorageBufferRange / 16 allows is an error that says so.
///
/// The raster pass sees flat triangles (tessellation n×n per face); consumers refine each hit
/// on the exact face (shaders/face_hit.glsl). Flat triangles lie inside a convex face by up to
/// their sagitta, and a ray that grazes the surface between the two crosses the element over
/// millimetres (chord 2√(2Rh)) without any fragment. With DepthPeelingOptions::inflateBoundary
/// (the direct and proxy modes) the faces on the model's exterior surface are inflated (core/faces.h
/// inflateBoundaryFaces) so that their triangles enclose the curved surface: every ray that
/// crosses an element through a boundary face gets its entry and exit fragments. Those
/// fragments carry kPeelBoundaryBit and their s is conservative (at or before the true entry,
/// at or after the true exit); a ray that grazes the inflated hull but misses the element still
/// gets an entry/exit pair of it. Their consumer refines them with refinePeeledHit, which
/// keeps the conservative s unless it finds the true crossing, and decides per sample by point
/// location (shaders/direct.comp: samples outside the element are skipped).
/// Limitations: without inflation silhouette pixels may gain or lose a layer against the exact
/// curved surface; ties (within ε) between an element's entry and its own exit are peeled exit
/// first, which a consumer must tolerate (a sliver of the inflated hull beside a ray that enters
/// the model at the rim of an interior face: an unconfirmed entry must not replace a confirmed
/// pending one, shaders/direct.comp, shaders/shared/segment_list.h kSegmentConflict); a ray that
/// dips out of an element through a concave part of the surface by less than the inflation gets
/// no fragments there (the consumer must locate the samples between confirmed ends too); a ray
/// inside an element at the eye gets no entry.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <vulkan/vulkan.h>

#include "core/camera.h"
#include "core/model.h"
#include "core/result.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_model.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/gpu_timestamps.h"
#include "runtime/vulkan_context.h"
#include "shaders/shared/peel.h"

namespace xiray {

struct DepthPeelingOptions {
  /// Vertices per face direction of the tessellation (core/faces.h tessellateFaces), >= 2, or
  /// 0: automaticTessellation. Finer triangles seed the consumers' refinement of each hit
  /// closer to the exact face (shaders/face_hit.glsl), so fewer rows of lanes need a further
  /// Newton iteration and fewer hits on the inflated surface stay unconfirmed: on the 512²
  /// heart 33 instead of 17 took 12 % off the proxy mode's integration (0.47 → 0.41 s;
  /// fallback segments 1,985 → 507) at the same peeling time, and matched the reference as
  /// well or better (RMSE 0.00023 → 0.00015).
  int tessellation = 0;
  /// Most layers peeled (safety bound; a heart seen from outside needs at most ~8).
  int maxLayers = 64;
  /// Tie tolerance ε on the ray distance s, relative to the model's bounding-box diagonal.
  double relativeEpsilon = 1e-5;
  /// Inflate the exterior surface so that its flat triangles enclose the curved faces
  /// (core/faces.h inflateBoundaryFaces); its fragments carry kPeelBoundaryBit. For consumers
  /// that handle conservative hits (the direct and proxy modes turn it on).
  bool inflateBoundary = false;
};

/// The current layer, VK_IMAGE_LAYOUT_GENERAL: ids (RG32UI: element + 1, face | facing·8 |
/// boundary·16; 0 = none) and xiS (RGBA32F: interpolated ξ, s). A consumer may store 0 into a pixel's ids
/// to end the peeling there (an opaque ray): the pixel is then exhausted for later layers.
struct PeelLayerImages {
  const GpuImage& ids;
  const GpuImage& xiS;
};

/// What a mode does with each layer.
class LayerConsumer {
 public:
  virtual ~LayerConsumer() = default;
  /// Records the consumption of layer `layer` into `cmd` (after the layer's select pass; the images
  /// are in GENERAL layout and may be read as storage images).
  virtual void record(VkCommandBuffer cmd, const PeelLayerImages& images, int layer) = 0;
  /// After the layer's commands completed: false stops the peeling.
  virtual bool wantsMore() { return true; }
};

/// Per-peel statistics: layer count, per-layer pixels, fragments and pass timings.
struct PeelStatistics {
  int layers = 0;
  std::vector<uint64_t> pixelsPerLayer;
  uint64_t fragments = 0;  ///< fragments gathered
  int gathers = 1;         ///< gather passes (2 when the fragment arrays had to grow)
  /// The gather pass (the last one), the sort pass, and per layer the select pass and the
  /// consumer (milliseconds, from timestamp queries).
  double gatherMs = 0.0, sortMs = 0.0;
  std::vector<double> selectMs, consumeMs;
  /// The peeling itself: gather + sort + select passes.
  double peelMs() const;
  /// The consumer, summed over the layers.
  double consumerMs() const;
  double totalMs() const { return peelMs() + consumerMs(); }
};

/// The bindings of the select kernel (shaders/peel_select.comp).
inline constexpr ResourceBinding kPeelSelectBindings[] = {
    {gpu::kBindingLayerIds, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE},
    {gpu::kBindingLayerXiS, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE},
    {gpu::kBindingPeelHeads, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingPeelFragmentXiS, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingPeelLinks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingPeelCounters, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingPeelOrder, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};

/// The tessellation DepthPeelingOptions::tessellation = 0 takes for a model of `faces`
/// faces: 33 vertices per direction, fewer where that would pass kTessellationTriangleBudget
/// triangles in all, but never fewer than 17.
inline constexpr int kTessellationTriangleBudget = 1'000'000;
int automaticTessellation(int faces);

/// The camera of core/camera.h for shaders (shaders/shared/peel.h GpuCamera).
gpu::GpuCamera toGpuCamera(const Camera& camera, int width, int height);

class DepthPeeler {
 public:
  /// Tessellates the model, uploads it (float; with one grid-field component when `field` is
  /// given, for consumers that sample it, see packModel) and builds the pipelines.
  static Result<std::unique_ptr<DepthPeeler>> create(const VulkanContext& ctx, const Model& model,
                                                     const DepthPeelingOptions& options = {},
                                                     const ScalarFieldRef* field = nullptr);
  ~DepthPeeler();
  DepthPeeler(const DepthPeeler&) = delete;
  DepthPeeler& operator=(const DepthPeeler&) = delete;

  /// Peels the model as seen by `camera` into a width × height image, layer by layer.
  Result<PeelStatistics> peel(const Camera& camera, int width, int height,
                              LayerConsumer& consumer);

  /// The model's element buffers (float), for consumers that evaluate elements.
  const GpuModelBuffers& modelBuffers() const { return model_; }
  int vertexCount() const { return vertexCount_; }
  int triangleCount() const { return indexCount_ / 3; }
  /// Vertices per face direction (DepthPeelingOptions::tessellation, or the automatic one).
  int tessellation() const { return options_.tessellation; }
  /// The largest outward offset of the inflated exterior surface (world units; 0 when not
  /// inflated).
  double inflation() const { return inflation_; }

 private:
  struct Targets;
  explicit DepthPeeler(const VulkanContext& ctx);
  Status createPipelines();
  Status ensureTargets(int width, int height);
  /// Fragment arrays for at least `fragments` fragments (grown, never shrunk).
  Status ensureCapacity(uint64_t fragments);
  void destroyTargets();
  /// The resources of the gather pass and of the sort and select kernels (they share the
  /// buffers; the gather pass binds no order, the sort kernel no counters).
  std::array<const PipelineResources*, 3> peelPasses() const;

  const VulkanContext& ctx_;
  DepthPeelingOptions options_;
  double epsilon_ = 0.0;
  double inflation_ = 0.0;
  Box3 bounds_;
  int elementCount_ = 0;
  GpuModelBuffers model_;
  GpuBuffer vertices_, indices_;
  int vertexCount_ = 0, indexCount_ = 0;
  PipelineResources resources_;  ///< the gather pass's
  VkRenderPass gatherPass_ = VK_NULL_HANDLE;
  VkPipeline gatherPipeline_ = VK_NULL_HANDLE;
  ComputeKernel sort_, select_;
  GpuTimestamps timestamps_;
  std::unique_ptr<Targets> targets_;
  /// The fragment arrays (kept across sizes and frames) and the count they hold.
  GpuBuffer fragmentXiS_, links_, order_;
  uint64_t capacity_ = 0;
  uint64_t lastFragments_ = 0;
};

/// A consumer that records every pixel's layer list (element, face, entry/exit, ξ and s
/// refined on the exact face) — the check of the peeling against exact segments.
class LayerRecorder : public LayerConsumer {
 public:
  static Result<std::unique_ptr<LayerRecorder>> create(const VulkanContext& ctx,
                                                       const DepthPeeler& peeler,
                                                       const Camera& camera, int width,
                                                       int height, int maxLayersPerPixel);
  void record(VkCommandBuffer cmd, const PeelLayerImages& images, int layer) override;
  /// Per pixel (row-major, top row first), its layers front to back.
  std::vector<std::vector<gpu::LayerRecord>> lists() const;

 private:
  LayerRecorder() = default;
  ComputeKernel kernel_;
  GpuBuffer records_, counts_;
  gpu::ConsumePush push_{};
  int width_ = 0, height_ = 0, maxLayers_ = 0;
};

}  // namespace xiray
