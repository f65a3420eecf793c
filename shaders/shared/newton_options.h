#ifndef XIRAY_SHADERS_SHARED_NEWTON_OPTIONS_H
#define XIRAY_SHADERS_SHARED_NEWTON_OPTIONS_H
/// Newton inverse-map options, statuses and cut-offs: the GPU twin of core/newton.h
/// (NewtonOptions, InitialGuess, InverseStatus), read by shaders/newton.glsl; the cut-offs and
/// the step control below are also core/newton.cpp's.

#include "common.h"

XIRAY_GPU_BEGIN

/// InitialGuess::Given / ElementCentre / BestOfGrid.
XIRAY_CONST(uint, kGuessGiven, 0u);
XIRAY_CONST(uint, kGuessElementCentre, 1u);
XIRAY_CONST(uint, kGuessBestOfGrid, 2u);

/// InverseStatus::Inside / Outside / NotConverged / Singular.
XIRAY_CONST(uint, kStatusInside, 0u);
XIRAY_CONST(uint, kStatusOutside, 1u);
XIRAY_CONST(uint, kStatusNotConverged, 2u);
XIRAY_CONST(uint, kStatusSingular, 3u);

/// docs/design.md §4 float defaults: 8 iterations, |F| <= 1e-6·diameter. (1e-5 left ξ up to
/// ~5e-5 off across a thin wall: rays that pass that close outside a face were placed inside.)
XIRAY_CONST(uint, kFloatMaxIterations, 8u);
XIRAY_CONST(float, kFloatResidualTolerance, 1e-6f);

/// The residual tolerance is never below kResidualRoundingUlps × the precision's epsilon ×
/// max |x_i| of the target: what the precision resolves there (a model far from its origin
/// relative to its elements' size would otherwise never converge in float).
XIRAY_CONST(float, kResidualRoundingUlps, 8.0f);

/// solveJacobian: J is inverted in closed form where |det J| > k·(max |J_ij|)³, otherwise the
/// truncated pseudo-inverse drops singular values below k'·s_max. The double values are
/// core/newton.cpp's and the XIRAY_DOUBLE kernels'; float needs larger ones (rounding of float
/// J is ~1e-7 relative).
XIRAY_CONST(float, kFloatDetRelative, 1e-5f);
XIRAY_CONST(float, kFloatSingularRelative, 1e-3f);
#ifdef __cplusplus
inline constexpr double kDoubleDetRelative = 1e-8;
inline constexpr double kDoubleSingularRelative = 1e-12;
#elif defined(XIRAY_DOUBLE)
const double kDoubleDetRelative = 1e-8lf;  // the lf suffix keeps the literal double
const double kDoubleSingularRelative = 1e-12lf;
#endif

struct GpuNewtonOptions {
  uint initialGuess;      ///< kGuess*
  uint maxIterations;     ///< NewtonOptions::maxIterations
  uint polishIterations;  ///< NewtonOptions::polishIterations
  uint pad0;
  float residualTolerance;  ///< relative to the element diameter
  float xiSlack;            ///< ξ units
  float pad1;
  float pad2;
};

/// inverseMap's damped step tries λ = 1, ½, … (kNewtonHalvings values) until |F| does not grow;
/// Newton has stalled when none does or the accepted step moves no component of ξ by
/// kNewtonStallStep or more (a float on the GPU, in either precision).
XIRAY_CONST(int, kNewtonHalvings, 10);
XIRAY_CONST_REAL(kNewtonStallStep, 1e-15);

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::GpuNewtonOptions) == 32);
static_assert(offsetof(xiray::gpu::GpuNewtonOptions, residualTolerance) == 16);
#endif

#endif
