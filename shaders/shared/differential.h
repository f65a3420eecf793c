#ifndef XIRAY_SHADERS_SHARED_DIFFERENTIAL_H
#define XIRAY_SHADERS_SHARED_DIFFERENTIAL_H
/// Inputs and outputs of shaders/differential.comp, which runs one GLSL twin of a core function
/// per invocation for tests/runtime/test_gpu_differential.cpp. Items are REAL arrays (float or
/// double, as the shader variant) with fixed strides, so both precisions share one layout.
///
/// Input item (kDiffInputStride reals): [0] = element index or Bernstein degree p,
/// [1..3] = a, [4..6] = b, [7..9] = c, [10..25] = sixteen more scalars. Output item (kDiffOutputStride reals), per function:
/// - kDiffBernstein:      a.x = t;              out[0..3] = B_i^p(t), out[4..7] = dB_i^p/dt
/// - kDiffComponents:     a = ξ;                out[0..2] = q(ξ), out[3 + 3c + a] = ∂q_c/∂ξ_a
/// - kDiffConversion:     a = q (system and focus of the element);
///                                               out[0..2] = x(q), out[3 + 3r + c] = ∂x_r/∂q_c
/// - kDiffWorldJacobian:  a = ξ;                out[0..2] = X(ξ), out[3 + 3r + a] = J_ra
/// - kDiffNewtonStep:     a = ξ, b = target x;  out[0..2] = ξ after one damped projected step,
///                                               out[3] = 1 if the step was taken
/// - kDiffInverseMap:     b = target, c = guess; out[0..2] = ξ, out[3] = status (kStatus*),
///                                               out[4] = iterations, out[5] = |X(ξ) − x|
/// - kDiffGridField:      a = ξ;                out[0] = value, out[1..3] = ∂v/∂ξ
/// - kDiffComposite:      a = accumulated rgb, b = sample rgb, c = (accumulated A, sample α,
///                        step ratio);          out[0..3] = accumulated after compositeSample,
///                                               out[4] = correctedOpacity(α, ratio),
///                                               out[5] = 1 if rayTerminated afterwards
/// - kDiffFirstSample:    a.x = s_in, a.y = Δ;  out[0] = firstSampleIndex(s_in, Δ)
/// - kDiffCameraRay:      a.xy = image position (pixels) of DiffPush::camera;
///                                               out[0..2] = origin, out[3..5] = direction
/// - kDiffTransferLookup: a.x = v, id = point count of the transfer function bound at
///                        kBindingDiffTransferFunction; out[0..3] = transferLookup(v)
/// - kDiffRefineHit:      a = ξ and [10] = s of a peeled hit of element id's face on the ray
///                        o = b, d = c, [11] = face | 8·boundary | 16·entry;
///                                               out[0..2] = ξ, out[3] = s after
///                                               refinePeeledHit, out[4] = 1 if confirmed
/// - kDiffNewtonWalk:     element id's segment of the ray o = a, d = b, walked on
///                        (walkSegmentNewton) from ξ = c at s = [10] (the walk's last point),
///                        sample index [14] (negative: a new walk, startNewtonWalk), to
///                        s_out = [11] with Δ = [12], step ratio = [13], retry if [15] != 0,
///                        compositing onto accumulated = [16..19]; the transfer function at
///                        kBindingDiffTransferFunction (DiffPush::transferPointCount points),
///                        Newton options DiffPush::newton (initialGuess ignored);
///                                               out[0..3] = accumulated, out[4] = samples,
///                                               out[5] = failures, out[6] = outside,
///                                               out[7] = iterations, out[8] = 1 if done,
///                                               out[9] = the walk's sample index,
///                                               out[10..12] = its ξ, out[13] = its s,
///                                               out[14] = 1 if it was cut short;
///                        pre-integrated (the variant created with kSpecIntegration =
///                        kIntegrationPreintegrated): ξ_out = [20..22], flags [23] = 1 entry
///                        confirmed (a new walk evaluates the field at ξ = c), 2 exit
///                        confirmed, 4 chain open (a walk going on, the value at its s
///                        [24]);                 out[15] = the walk's value, out[16] = 1 if
///                                               its chain is open
/// - kDiffCompositeInterval: a = (v_front, v_back, length / Δref), b = accumulated rgb,
///                        c.x = accumulated A; the table after the transfer function at
///                        kBindingDiffTransferFunction (DiffPush::transferPointCount points);
///                                               out[0..3] = accumulated after
///                                               compositeInterval, out[4..7] =
///                                               preintegrationMean(v_front, v_back)

#include "common.h"
#include "newton_options.h"
#include "peel.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kBindingDiffInputs, 4u);
XIRAY_CONST(uint, kBindingDiffOutputs, 5u);
XIRAY_CONST(uint, kBindingDiffTransferFunction, 6u);
XIRAY_CONST(uint, kDiffInputStride, 26u);
XIRAY_CONST(uint, kDiffOutputStride, 18u);
XIRAY_CONST(uint, kDiffWorkgroupSize, 64u);

XIRAY_CONST(uint, kDiffBernstein, 0u);
XIRAY_CONST(uint, kDiffComponents, 1u);
XIRAY_CONST(uint, kDiffConversion, 2u);
XIRAY_CONST(uint, kDiffWorldJacobian, 3u);
XIRAY_CONST(uint, kDiffNewtonStep, 4u);
XIRAY_CONST(uint, kDiffInverseMap, 5u);
XIRAY_CONST(uint, kDiffGridField, 6u);
XIRAY_CONST(uint, kDiffComposite, 7u);
XIRAY_CONST(uint, kDiffFirstSample, 8u);
XIRAY_CONST(uint, kDiffCameraRay, 9u);
XIRAY_CONST(uint, kDiffTransferLookup, 10u);
XIRAY_CONST(uint, kDiffRefineHit, 11u);
XIRAY_CONST(uint, kDiffNewtonWalk, 12u);
XIRAY_CONST(uint, kDiffCompositeInterval, 13u);

struct DiffPush {
  uint function;  ///< kDiff*
  uint count;     ///< number of items
  uint transferPointCount;  ///< kDiffNewtonWalk's and kDiffCompositeInterval's
  uint pad1;
  GpuNewtonOptions newton;
  GpuCamera camera;  ///< kDiffCameraRay's
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::DiffPush) == 128);  // the least maxPushConstantsSize
static_assert(offsetof(xiray::gpu::DiffPush, camera) == 48);
static_assert(offsetof(xiray::gpu::DiffPush, newton) == 16);
#endif

#endif
