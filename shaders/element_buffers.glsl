// Declarations of the element buffers of shaders/shared/element_layout.h (set 0), included by
// every shader that evaluates elements before element.glsl, newton.glsl and grid_field.glsl,
// and of the model-wide specialisation constants (shaders/shared/specialization.h; chosen by
// runtime/gpu_model.cpp modelSpecialisations, kSpecGeneric in kernels created without them).
#ifndef XIRAY_ELEMENT_BUFFERS_GLSL
#define XIRAY_ELEMENT_BUFFERS_GLSL

#include "real.glsl"
#include "shared/element_layout.h"
#include "shared/specialization.h"

// The coordinate system (kCoordinate*) and the field kind (kField*) of every element, or
// kSpecGeneric: read per element (elementCoordinateSystem, elementFieldKind in element.glsl).
layout(constant_id = kSpecCoordinates) const uint kModelCoordinates = kSpecGeneric;
layout(constant_id = kSpecFieldKind) const uint kModelFieldKind = kSpecGeneric;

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
