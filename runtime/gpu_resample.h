#pragma once
/// The `resample` mode (docs/design.md §9): the world grid of formats/resample_grid_io.h (built
/// once by formats/resample_grid_build.h, Newton per voxel) ray cast as a 3-D texture with
/// hardware trilinear filtering. No peeling and no Newton at render time. Samples are the world
/// points s_k = k·Δ of core/integral.h inside the grid's box, composited with the same twins
/// (shaders/integral.glsl, transfer_function.glsl) as every mode; a sample counts as inside
/// where the filtered mask is >= 0.5 (shaders/shared/resample.h).
///
/// Texture format: RG32F (value, mask) where the device filters it linearly (lavapipe and
/// desktop GPUs do), else RG16F (always filterable; the value then has 11 significant bits).
/// Limitation: the element boundary is resolved to about one voxel, so silhouettes and thin
/// walls differ from the reference by up to a voxel (the error the resample mode exists to
/// show).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <vulkan/vulkan.h>

#include "core/camera.h"
#include "core/image.h"
#include "core/integral.h"
#include "core/result.h"
#include "core/transfer_function.h"
#include "formats/resample_grid_io.h"
#include "runtime/gpu_pipeline.h"
#include "runtime/gpu_timestamps.h"
#include "runtime/vulkan_context.h"

namespace xiray {

struct ResampleRenderOptions {
  IntegralOptions integral;
  /// Composited behind the volume (linear RGB in [0, 1]).
  Eigen::Vector3d background{0.0, 0.0, 0.0};
};

struct ResampleStatistics {
  int64_t samples = 0;   ///< samples composited (filtered mask >= 0.5)
  int64_t tested = 0;    ///< samples taken inside the grid's box
  int64_t raysHit = 0;   ///< rays with at least one composited sample
  std::vector<PassTiming> passes;  ///< GPU time of the ray-casting pass ("integrate")
};

class ResampleRenderer {
 public:
  /// Uploads `grid` as a 3-D texture. `modelBounds` (the model's bounding box) sets the default
  /// step Δ = diagonal / 512, as in every mode, so all modes sample the same points.
  static Result<std::unique_ptr<ResampleRenderer>> create(const VulkanContext& ctx,
                                                          const ResampleGrid& grid,
                                                          const Box3& modelBounds);
  ~ResampleRenderer();
  ResampleRenderer(const ResampleRenderer&) = delete;
  ResampleRenderer& operator=(const ResampleRenderer&) = delete;

  /// Renders width × height; a transfer function with rescale = true is stretched onto the
  /// grid's value range (the inside voxels' range).
  Result<Image> render(const Camera& camera, int width, int height,
                       const TransferFunction& transferFunction,
                       const ResampleRenderOptions& options,
                       ResampleStatistics* statistics = nullptr);

  /// VK_FORMAT_R32G32_SFLOAT or VK_FORMAT_R16G16_SFLOAT.
  VkFormat textureFormat() const { return format_; }

 private:
  explicit ResampleRenderer(const VulkanContext& ctx) : ctx_(ctx) {}
  const VulkanContext& ctx_;
  Box3 gridBox_, modelBounds_;
  double valueMin_ = 0.0, valueMax_ = 0.0;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
  /// The kernel of a classification (kSpecIntegration), created on first use (create()
  /// makes the default one, so that its compilation is part of the setup).
  Result<const ComputeKernel*> kernelFor(IntegrationMethod method);
  /// Per IntegrationMethod, once created.
  std::optional<ComputeKernel> kernels_[2];
  GpuTimestamps timestamps_;
};

}  // namespace xiray
