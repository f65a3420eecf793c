#include "runtime/gpu_model.h"

#include <string>
#include <vector>

#include "core/faces.h"

namespace xiray {

namespace {

gpu::uint coordinateCode(CoordinateSystemType type) {
  switch (type) {
    case CoordinateSystemType::RectangularCartesian: return gpu::kCoordinateRectangular;
    case CoordinateSystemType::CylindricalPolar: return gpu::kCoordinateCylindrical;
    case CoordinateSystemType::ProlateSpheroidal: return gpu::kCoordinateProlate;
  }
  return gpu::kCoordinateRectangular;
}

gpu::vec4 toVec4(const Eigen::Vector3d& v) {
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]), 0.0f};
}

/// Appends element e's values of the rendered field (layout in shaders/shared/element_layout.h)
/// and sets the field words of its GpuElement.
void packElementField(const ScalarFieldRef& ref, const Field* stored, int e,
                      gpu::GpuElement& g, std::vector<float>& values) {
  switch (ref.kind) {
    case ScalarFieldRef::Kind::Xi:
      g.offsets.y = 0;
      g.offsets.z = gpu::kFieldXi;
      g.offsets.w = static_cast<gpu::uint>(ref.component);
      return;
    case ScalarFieldRef::Kind::JacobianDeterminant:
      g.offsets.y = 0;
      g.offsets.z = gpu::kFieldDetJ;
      g.offsets.w = 0;
      return;
    case ScalarFieldRef::Kind::FieldComponent:
    case ScalarFieldRef::Kind::FieldMagnitude:
      break;
  }
  if (!stored->definedOn(e)) return;
  const bool magnitude = ref.kind == ScalarFieldRef::Kind::FieldMagnitude;
  const int perPoint = magnitude ? stored->components : 1;
  std::span<const double> source;
  if (stored->representation == FieldRepresentation::Grid) {
    const GridSamples& samples = stored->grid[e];
    g.offsets.z = gpu::kFieldGrid;
    g.fieldSize = {gpu::uint(samples.n[0]), gpu::uint(samples.n[1]), gpu::uint(samples.n[2]), 1};
    source = samples.values;
  } else {
    const BernsteinVolume& volume = stored->bernstein[e];
    g.offsets.z = gpu::kFieldBernstein;
    g.fieldSize = {gpu::uint(volume.degrees()[0] + 1), gpu::uint(volume.degrees()[1] + 1),
                   gpu::uint(volume.degrees()[2] + 1), 1};
    source = volume.coeffs();
  }
  g.offsets.y = static_cast<gpu::uint>(values.size());
  g.offsets.w = static_cast<gpu::uint>(perPoint);
  for (size_t n = 0; n < source.size(); n += stored->components)
    for (int c = 0; c < perPoint; ++c)
      values.push_back(static_cast<float>(source[n + (magnitude ? c : ref.component)]));
}

}  // namespace

Result<GpuModelData> packModel(const Model& model, const ScalarFieldRef* field) {
  const Field* stored = nullptr;
  if (field && (field->kind == ScalarFieldRef::Kind::FieldComponent ||
                field->kind == ScalarFieldRef::Kind::FieldMagnitude)) {
    if (field->field < 0 || field->field >= static_cast<int>(model.fields.size()))
      return Error{"GPU packer, model '" + model.name + "', field '" + field->label +
                   "': expected a field index below " + std::to_string(model.fields.size()) +
                   ", found " + std::to_string(field->field)};
    stored = &model.fields[field->field];
    if (field->kind == ScalarFieldRef::Kind::FieldComponent &&
        (field->component < 0 || field->component >= stored->components))
      return Error{"GPU packer, field '" + stored->name + "': expected a component below " +
                   std::to_string(stored->components) + ", found " +
                   std::to_string(field->component)};
  }
  GpuModelData out;
  // The exterior faces per element, as the peeler's boundary surface (core/faces.h).
  std::vector<unsigned> exteriorMask(model.elements.size(), 0u);
  for (const FaceRef& f : computeFaceAdjacency(model).boundaryFaces)
    exteriorMask[static_cast<size_t>(f.element)] |= 1u << f.face;
  for (size_t e = 0; e < model.elements.size(); ++e) {
    const Element& element = model.elements[e];
    const Degrees& p = element.degrees();
    if (p[0] > int(gpu::kMaxGpuDegree) || p[1] > int(gpu::kMaxGpuDegree) ||
        p[2] > int(gpu::kMaxGpuDegree))
      return Error{"GPU packer, model '" + model.name + "', element " + std::to_string(e + 1) +
                   ": expected degrees <= 3, found " + std::to_string(p[0]) + "," +
                   std::to_string(p[1]) + "," + std::to_string(p[2])};
    gpu::GpuElement g;
    g.degrees = {gpu::uint(p[0]), gpu::uint(p[1]), gpu::uint(p[2]),
                 coordinateCode(element.coordinates().type)};
    g.offsets.x = static_cast<gpu::uint>(out.controlPointsFloat.size() / 4);
    g.offsets.y = gpu::kNoField;
    g.boundsLo = toVec4(element.bounds().lo);
    g.boundsHi = toVec4(element.bounds().hi);
    const std::span<const double> c = element.geometry().coeffs();
    for (size_t n = 0; n < c.size(); n += 3) {
      for (int a = 0; a < 3; ++a) {
        out.controlPointsFloat.push_back(static_cast<float>(c[n + a]));
        out.controlPointsDouble.push_back(c[n + a]);
      }
      out.controlPointsFloat.push_back(0.0f);
      out.controlPointsDouble.push_back(0.0);
    }
    const double scalars[4] = {element.coordinates().focus, element.diameter(),
                               static_cast<double>(exteriorMask[e]), 0.0};
    for (double s : scalars) {
      out.elementScalarsFloat.push_back(static_cast<float>(s));
      out.elementScalarsDouble.push_back(s);
    }
    if (field) packElementField(*field, stored, static_cast<int>(e), g, out.fieldValues);
    out.elements.push_back(g);
  }
  return out;
}

std::vector<Specialisation> modelSpecialisations(std::span<const gpu::GpuElement> elements) {
  gpu::uint coordinates = gpu::kSpecGeneric, fieldKind = gpu::kSpecGeneric,
            components = gpu::kSpecGeneric, degrees = gpu::kSpecGeneric,
            fieldSize = gpu::kSpecGeneric;
  bool mixedCoordinates = false, mixedFields = false, mixedComponents = false,
       mixedDegrees = false, mixedFieldSizes = false;
  for (size_t e = 0; e < elements.size(); ++e) {
    const gpu::GpuElement& g = elements[e];
    const gpu::uint packed = g.degrees.x | g.degrees.y << gpu::kSpecDegreeBits |
                             g.degrees.z << (2 * gpu::kSpecDegreeBits);
    if (e == 0) coordinates = g.degrees.w;
    if (e == 0) degrees = packed;
    mixedCoordinates = mixedCoordinates || g.degrees.w != coordinates;
    mixedDegrees = mixedDegrees || packed != degrees;
    if (g.offsets.y == gpu::kNoField) continue;
    if (fieldKind == gpu::kSpecGeneric) fieldKind = g.offsets.z;
    mixedFields = mixedFields || g.offsets.z != fieldKind;
    if (g.offsets.z != gpu::kFieldGrid && g.offsets.z != gpu::kFieldBernstein) continue;
    if (components == gpu::kSpecGeneric) components = g.offsets.w;
    mixedComponents = mixedComponents || g.offsets.w != components;
    const bool packable = g.fieldSize.x < 256 && g.fieldSize.y < 256 && g.fieldSize.z < 256;
    const gpu::uint size = g.fieldSize.x | g.fieldSize.y << gpu::kSpecFieldSizeBits |
                           g.fieldSize.z << (2 * gpu::kSpecFieldSizeBits);
    if (fieldSize == gpu::kSpecGeneric) fieldSize = size;
    mixedFieldSizes = mixedFieldSizes || !packable || size != fieldSize;
  }
  return {{gpu::kSpecCoordinates, mixedCoordinates ? gpu::kSpecGeneric : coordinates},
          {gpu::kSpecFieldKind, mixedFields ? gpu::kSpecGeneric : fieldKind},
          {gpu::kSpecFieldComponents, mixedComponents ? gpu::kSpecGeneric : components},
          {gpu::kSpecDegrees, mixedDegrees ? gpu::kSpecGeneric : degrees},
          {gpu::kSpecFieldSize, mixedFieldSizes ? gpu::kSpecGeneric : fieldSize}};
}

std::vector<ResourceBinding> elementBindings(bool doublePrecision) {
  return {{gpu::kBindingElements, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
          {gpu::kBindingControlPoints, doublePrecision ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
                                                       : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER},
          {gpu::kBindingElementScalars, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER},
          {gpu::kBindingFieldValues, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER}};
}

Result<GpuModelBuffers> GpuModelBuffers::upload(const VulkanContext& ctx, const GpuModelData& data,
                                                bool doublePrecision) {
  auto storage = [&](auto span) { return GpuBuffer::fromSpan(ctx, span); };
  Result<GpuBuffer> elements = storage(std::span<const gpu::GpuElement>(data.elements));
  Result<GpuBuffer> control =
      doublePrecision ? storage(std::span<const double>(data.controlPointsDouble))
                      : GpuBuffer::texelsFromSpan(ctx, std::span<const float>(data.controlPointsFloat),
                                                  VK_FORMAT_R32G32B32A32_SFLOAT);
  Result<GpuBuffer> scalars = doublePrecision
                                  ? storage(std::span<const double>(data.elementScalarsDouble))
                                  : storage(std::span<const float>(data.elementScalarsFloat));
  // A texel buffer (shaders/element_buffers.glsl fieldValueAt); one texel where there is no
  // field, as a buffer view cannot be empty.
  const std::vector<float> noField(1, 0.0f);
  Result<GpuBuffer> field = GpuBuffer::texelsFromSpan(
      ctx, std::span<const float>(data.fieldValues.empty() ? noField : data.fieldValues),
      VK_FORMAT_R32_SFLOAT);
  for (const Result<GpuBuffer>* r : {&elements, &control, &scalars, &field})
    if (!*r) return Error{"GPU model buffers: " + r->error()};
  return GpuModelBuffers{std::move(*elements), std::move(*control),  std::move(*scalars),
                         std::move(*field), doublePrecision, modelSpecialisations(data.elements)};
}

void GpuModelBuffers::bindTo(const PipelineResources& resources) const {
  resources.setBuffer(gpu::kBindingElements, elements);
  if (doublePrecision)
    resources.setBuffer(gpu::kBindingControlPoints, controlPoints);
  else
    resources.setTexelBuffer(gpu::kBindingControlPoints, controlPoints);
  resources.setBuffer(gpu::kBindingElementScalars, elementScalars);
  resources.setTexelBuffer(gpu::kBindingFieldValues, fieldValues);
}

}  // namespace xiray
