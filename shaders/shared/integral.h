#ifndef XIRAY_SHADERS_SHARED_INTEGRAL_H
#define XIRAY_SHADERS_SHARED_INTEGRAL_H
/// Constants of the rendering integral (docs/design.md §6), shared by core/integral.h,
/// core/preintegration.h and shaders/integral.glsl, shaders/preintegration.glsl.

#include "common.h"

XIRAY_GPU_BEGIN

/// Opacity at which a ray stops.
XIRAY_CONST_REAL(kTerminationOpacity, 0.995);

/// How samples are classified (IntegrationMethod, core/preintegration.h); the value of the
/// specialisation constant kSpecIntegration (shaders/shared/specialization.h).
/// Pre-integrated: every interval between consecutive points of a segment (its ends and the
/// samples s_k between them) is integrated exactly for a field linear along it.
XIRAY_CONST(uint, kIntegrationPreintegrated, 0u);
/// Sampled: the transfer function at each sample s_k, opacity-corrected to the step.
XIRAY_CONST(uint, kIntegrationSampled, 1u);

/// Cells of the pre-integration table (core/preintegration.h PreintegrationTable), of which
/// kPreintegrationPadCells at each end lie beyond the transfer function's points, where its
/// end values hold, so that the table extends linearly past its ends.
XIRAY_CONST(uint, kPreintegrationCells, 1024u);
XIRAY_CONST(uint, kPreintegrationPadCells, 2u);
/// Opacity per reference step is clamped to 1 − kPreintegrationOpaqueGap before taking
/// −ln(1 − α): an opaque point has a finite (large) extinction.
XIRAY_CONST_REAL(kPreintegrationOpaqueGap, 1e-6);

XIRAY_GPU_END

#endif
