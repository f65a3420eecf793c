#pragma once
/// The packer from xiray::Model to the GPU element layout of shaders/shared/element_layout.h,
/// and the buffers that hold it on a device.

#include <span>
#include <vector>

#include "core/field.h"
#include "core/model.h"
#include "core/result.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_pipeline.h"
#include "shaders/shared/element_layout.h"
#include "shaders/shared/specialization.h"

namespace xiray {

/// Host-side arrays in the GPU layout. controlPoints* hold 4 reals per control point and
/// elementScalars* 4 per element (shaders/shared/element_layout.h).
struct GpuModelData {
  std::vector<gpu::GpuElement> elements;
  std::vector<float> controlPointsFloat;
  std::vector<double> controlPointsDouble;
  std::vector<float> elementScalarsFloat;
  std::vector<double> elementScalarsDouble;
  /// The rendered field's values (may be empty: then every element has offsets.y = kNoField).
  std::vector<float> fieldValues;
};

/// Packs the geometry of `model` and, when `field` is given, the rendered scalar: a component or
/// the magnitude of a grid or Bernstein field, ξ1..3 or det J (layout and kinds in
/// shaders/shared/element_layout.h). The error names the field.
Result<GpuModelData> packModel(const Model& model, const ScalarFieldRef* field = nullptr);

/// The model-wide specialisation constants of the kernels that evaluate these elements
/// (shaders/shared/specialization.h): kSpecCoordinates = the coordinate system when every
/// element has the same, kSpecFieldKind = the field kind when every element with a field has
/// the same (generic when none has one), kSpecFieldComponents = the values per point when every
/// element with a grid or Bernstein field has the same, kSpecDegrees = the degrees (packed)
/// when every element has the same, kSpecFieldSize = the field size (packed) when every element
/// with a grid or Bernstein field has the same; kSpecGeneric (read per element) otherwise.
std::vector<Specialisation> modelSpecialisations(std::span<const gpu::GpuElement> elements);

/// The packed arrays on a device, in float or double (as the shader variant reads them).
struct GpuModelBuffers {
  GpuBuffer elements, controlPoints, elementScalars, fieldValues;
  /// The precision of controlPoints and elementScalars (elementBindings).
  bool doublePrecision = false;
  /// modelSpecialisations of the packed elements, for the kernels bound to these buffers.
  std::vector<Specialisation> specialisations;

  static Result<GpuModelBuffers> upload(const VulkanContext& ctx, const GpuModelData& data,
                                        bool doublePrecision);
  /// Points the kBinding* element bindings of `resources` at these buffers.
  void bindTo(const PipelineResources& resources) const;
};

/// The four element bindings, for PipelineResources::create: storage buffers, but the field
/// values and, in float, the control points are uniform texel buffers (read faster at a
/// per-lane index on lavapipe; shaders/element_buffers.glsl).
std::vector<ResourceBinding> elementBindings(bool doublePrecision);

}  // namespace xiray
