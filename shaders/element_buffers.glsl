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
// The values per field point (GpuElement::offsets.w) of every element with a stored field, or
// kSpecGeneric.
layout(constant_id = kSpecFieldComponents) const uint kModelFieldComponents = kSpecGeneric;
// The degrees of every element (kSpecDegrees, packed), or kSpecGeneric: read per element
// (elementDegrees in element.glsl).
layout(constant_id = kSpecDegrees) const uint kModelDegrees = kSpecGeneric;
// The field size of every element with a grid or Bernstein field (kSpecFieldSize, packed), or
// kSpecGeneric: read per element (fieldSizeOf in grid_field.glsl).
layout(constant_id = kSpecFieldSize) const uint kModelFieldSize = kSpecGeneric;

layout(std430, set = 0, binding = kBindingElements) readonly buffer Elements {
  GpuElement elements[];
};
// Control point i (xyz; element.glsl): in float a uniform texel buffer (RGBA32F), read faster
// at a per-lane index on lavapipe; in double a storage buffer (no double texel format).
#ifdef XIRAY_DOUBLE
layout(std430, set = 0, binding = kBindingControlPoints) readonly buffer ControlPoints {
  VEC4 controlPoints[];
};
VEC3 controlPointAt(uint i) { return controlPoints[i].xyz; }
#else
layout(set = 0, binding = kBindingControlPoints) uniform samplerBuffer controlTexels;
vec3 controlPointAt(uint i) { return texelFetch(controlTexels, int(i)).xyz; }
#endif
layout(std430, set = 0, binding = kBindingElementScalars) readonly buffer ElementScalars {
  VEC4 elementScalars[];
};
// The field values as a uniform texel buffer (R32_SFLOAT; lavapipe reads a table at a per-lane
// index faster this way than from a storage buffer), in float for both precisions.
layout(set = 0, binding = kBindingFieldValues) uniform samplerBuffer fieldTexels;
float fieldValueAt(uint i) { return texelFetch(fieldTexels, int(i)).x; }

#endif
