#ifndef XIRAY_SHADERS_SHARED_RESAMPLE_H
#define XIRAY_SHADERS_SHARED_RESAMPLE_H
/// The `resample` mode (docs/design.md §9): ray casting of the world grid
/// (formats/resample_grid_io.h) stored as a 3-D texture, RG channels = (field value, inside
/// mask), with hardware trilinear filtering. Shared by runtime/gpu_resample.cpp and
/// shaders/resample.comp.
///
/// A sample s_k = k·Δ (core/integral.h) inside the grid's box is composited when the filtered
/// mask is >= kResampleMaskThreshold (0.5): the inside region is the mask's trilinear
/// 0.5-isosurface, within a voxel of the element boundary. The value is the filtered R channel
/// (outside voxels next to the boundary hold their inside neighbours' mean, so it is not
/// pulled toward a fill value).

#include "common.h"
#include "peel.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kBindingResampleVolume, 0u);
XIRAY_CONST(uint, kBindingResampleOutput, 1u);
XIRAY_CONST(uint, kBindingResampleTransfer, 2u);
XIRAY_CONST(uint, kBindingResampleCounters, 3u);

/// Counters (uint each): samples composited, samples taken inside the box (tested).
XIRAY_CONST(uint, kResampleCounterSamples, 0u);
XIRAY_CONST(uint, kResampleCounterTested, 1u);
XIRAY_CONST(uint, kResampleCounterRaysHit, 2u);
XIRAY_CONST(uint, kResampleCounterCount, 4u);

XIRAY_CONST(uint, kResampleWorkgroupSize, 8u);
XIRAY_CONST(float, kResampleMaskThreshold, 0.5f);

/// 128 bytes, the guaranteed push-constant size. The texture transform follows from the box
/// and the texture size n: sample i sits at lo + i·h with h = (hi − lo)/(n − 1), at texel
/// centre (i + ½)/n, so u = (x − lo)/(h·n) + ½/n.
struct ResamplePush {
  GpuCamera camera;
  vec4 boxLo;       ///< xyz: the grid box's low corner (world), the sample (0, 0, 0)
  vec4 boxHi;       ///< xyz: the grid box's high corner (world), the last sample
  float step;       ///< Δ, world units
  float stepRatio;  ///< Δ/Δref
  uint transferPointCount;
  uint pad0;
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::ResamplePush) == 128);
static_assert(offsetof(xiray::gpu::ResamplePush, boxLo) == 80);
static_assert(offsetof(xiray::gpu::ResamplePush, step) == 112);
#endif

#endif
