#pragma once
/// The packer from xiray::Model to the GPU element layout of shaders/shared/element_layout.h,
/// and the buffers that hold it on a device.

#include <vector>

#include "core/field.h"
#include "core/model.h"
#include "core/result.h"
#include "runtime/gpu_buffers.h"
#include "runtime/gpu_pipeline.h"
#include "shaders/shared/element_layout.h"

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

/// The packed arrays on a device, in float or double (as the shader variant reads them).
struct GpuModelBuffers {
  GpuBuffer elements, controlPoints, elementScalars, fieldValues;

  static Result<GpuModelBuffers> upload(const VulkanContext& ctx, const GpuModelData& data,
                                        bool doublePrecision);
  /// Points the kBinding* element bindings of `resources` at these buffers.
  void bindTo(const PipelineResources& resources) const;
};

/// The four element bindings (storage buffers), for PipelineResources::create.
inline constexpr ResourceBinding kElementBindings[] = {
    {gpu::kBindingElements, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingControlPoints, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingElementScalars, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
    {gpu::kBindingFieldValues, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}};

}  // namespace xiray
