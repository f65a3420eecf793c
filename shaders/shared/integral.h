#ifndef XIRAY_SHADERS_SHARED_INTEGRAL_H
#define XIRAY_SHADERS_SHARED_INTEGRAL_H
/// Constants of the rendering integral (docs/design.md §6), shared by core/integral.h and
/// shaders/integral.glsl.

#include "common.h"

XIRAY_GPU_BEGIN

/// Opacity at which a ray stops.
XIRAY_CONST_REAL(kTerminationOpacity, 0.995);

XIRAY_GPU_END

#endif
