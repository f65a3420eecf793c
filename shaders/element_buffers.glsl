// Declarations of the element buffers of shaders/shared/element_layout.h (set 0), included by
// every shader that evaluates elements before element.glsl, newton.glsl and grid_field.glsl.
#ifndef XIRAY_ELEMENT_BUFFERS_GLSL
#define XIRAY_ELEMENT_BUFFERS_GLSL

#include "real.glsl"
#include "shared/element_layout.h"

layout(std430, set = 0, binding = kBindingElements) readonly buffer Elements {
  GpuElement elements[];
};
layout(std430, set = 0, binding = kBindingControlPoints) readonly buffer ControlPoints {
  VEC4 controlPoints[];
};
layout(std430, set = 0, binding = kBindingElementScalars) readonly buffer ElementScalars {
  VEC4 elementScalars[];
};
layout(std430, set = 0, binding = kBindingFieldValues) readonly buffer FieldValues {
  float fieldValues[];
};

#endif
