#ifndef XIRAY_SHADERS_SHARED_DIRECT_H
#define XIRAY_SHADERS_SHARED_DIRECT_H
/// The `direct` mode (docs/design.md §9): depth peeling + Newton per sample in a shader (float).
/// Shared by runtime/gpu_direct.cpp and shaders/direct.comp. Each layer is consumed as it is
/// peeled: an entry stores (element, ξ, s) in the pixel's state; the matching exit integrates
/// the segment's samples s_k = k·Δ in [s_in, s_out) (core/integral.h) into the accumulated
/// colour.

#include "common.h"
#include "peel.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kBindingDirectState, 11u);
XIRAY_CONST(uint, kBindingTransferFunction, 12u);
XIRAY_CONST(uint, kBindingDirectCounters, 13u);

/// Counters (uint each): pixels that took a layer and are not opaque, samples composited,
/// samples whose Newton failed after the retry (in the direct mode: without those it placed
/// outside the element, kDirectCounterOutside), Newton iterations (all attempts).
XIRAY_CONST(uint, kCounterActive, 0u);
XIRAY_CONST(uint, kCounterSamples, 1u);
XIRAY_CONST(uint, kCounterFailures, 2u);
XIRAY_CONST(uint, kCounterNewtonIterations, 3u);
XIRAY_CONST(uint, kCounterCount, 4u);
/// The direct mode's fifth counter (its buffer holds kDirectCounterCount): skipped samples that
/// Newton placed outside the element (kStatusOutside after the retry), e.g. between the
/// inflated exterior surface (runtime/depth_peeling.h) and the element; kCounterFailures then
/// counts the others (Newton did not converge, or J singular).
XIRAY_CONST(uint, kDirectCounterOutside, 4u);
/// The sixth: segments the work list's kernel sent to the retry pass (shaders/direct.comp
/// XIRAY_DIRECT_RETRY) at a sample whose Newton from the predicted guess failed.
XIRAY_CONST(uint, kDirectCounterRetrySegments, 5u);
/// The seventh, shared with the proxy mode (its fallback segments): Newton walks that left
/// their loop by none of its exits, cut short by the driver's loop limit (docs/design.md
/// "Limits of the GPU runtime"; shaders/newton_segment.glsl NewtonWalk::cutShort). The
/// renderers fail such a frame rather than return an incomplete picture.
XIRAY_CONST(uint, kCounterWalksCutShort, 6u);
XIRAY_CONST(uint, kDirectCounterCount, 7u);

/// One pixel's ray state. Two entries may wait for their exits (shaders/pending_entry.glsl):
/// where neighbouring elements overlap, or the flat peeling triangles of two nearby faces
/// cross, a ray enters the next element before it leaves the last (the prolate heart in
/// tests/data: 81 pixels at 256² lost a whole segment while one entry could wait).
struct DirectPixelState {
  vec4 accumulated;  ///< premultiplied (C, A) so far (core/integral.h compositeSample)
  vec4 entryXiS;     ///< pending entry 0: ξ, s
  uvec4 entry;       ///< x = pending element + 1 (0 = none), y = 1 once terminated; z: the
                     ///< direct mode's 1 = the entry is confirmed (not an unrefined hit of
                     ///< the inflated surface, shaders/direct.comp), the proxy mode's face
                     ///< (w: 1 = unconfirmed), the work list's face | boundary bit
  vec4 entry2XiS;    ///< pending entry 1: ξ, s
  uvec4 entry2;      ///< as `entry` (y unused)
};

/// One transfer-function control point (core/transfer_function.h), sorted by x: two RGBA32F
/// texels of the transfer function's uniform texel buffer (shaders/transfer_function.glsl).
struct GpuTransferPoint {
  vec4 rgba;
  vec4 x;  ///< x in .x
};

struct DirectPush {
  GpuCamera camera;
  float step;       ///< Δ, world units
  float stepRatio;  ///< Δ/Δref
  uint transferPointCount;
  uint maxIterations;
  float residualTolerance;  ///< relative to the element diameter
  float xiSlack;
  uint pad0;
  uint pad1;
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::DirectPixelState) == 80);
static_assert(sizeof(xiray::gpu::GpuTransferPoint) == 32);
static_assert(sizeof(xiray::gpu::DirectPush) == 112);
static_assert(offsetof(xiray::gpu::DirectPush, step) == 80);
#endif

#endif
