#ifndef XIRAY_SHADERS_SHARED_SPECIALIZATION_H
#define XIRAY_SHADERS_SHARED_SPECIALIZATION_H
/// Specialisation constants of the peeled modes' kernels (shaders/direct.comp,
/// shaders/proxy.comp; docs/benchmarks.md "Specialised kernels"): properties that are the same
/// for a whole model or table are fixed when the pipeline is created
/// (VkSpecializationInfo, runtime/gpu_pipeline.h ComputeKernel::create), so that the driver
/// folds them and drops the code of the other cases (lavapipe runs an untaken branch as a
/// masked one, at the full cost). Every constant has a generic value, kSpecGeneric, under
/// which the shader reads the property at run time (per element from the buffers, or from the
/// push constants); kernels that are created without specialisations get it.
/// Chosen by runtime/gpu_model.cpp modelSpecialisations (coordinates, field kind and size,
/// degrees) and
/// runtime/gpu_proxy.cpp (lookup mode, baseline forms, station forms, ξ slack).

#include "common.h"

XIRAY_GPU_BEGIN

/// The value that keeps a constant's run-time path.
XIRAY_CONST(uint, kSpecGeneric, 0xffffffffu);

/// constant_id of the coordinate system every element has (kCoordinate*,
/// shaders/shared/element_layout.h), read from GpuElement::degrees.w when generic.
XIRAY_CONST(uint, kSpecCoordinates, 0u);
/// constant_id of the field kind every element with a field has (kField*), read from
/// GpuElement::offsets.z when generic. Elements without a field (kNoField) stay per element.
XIRAY_CONST(uint, kSpecFieldKind, 1u);
/// constant_id of the values per field point (GpuElement::offsets.w) that every element with a
/// grid or Bernstein field has: 1 keeps a scalar accumulator instead of a per-component array.
XIRAY_CONST(uint, kSpecFieldComponents, 4u);
/// constant_id of the degrees (p1, p2, p3) every element has, packed p1 | p2 << 4 | p3 << 8
/// (kSpecDegreeBits), read from GpuElement::degrees.xyz when generic. Specialised, the element
/// sums of shaders/element.glsl run constant loops over constant indices; with degrees read
/// per element lavapipe lowers their local basis arrays, indexed by the loop counters, to
/// scratch memory (the direct mode's heart frame took 2.5× as long).
XIRAY_CONST(uint, kSpecDegrees, 7u);
XIRAY_CONST(uint, kSpecDegreeBits, 4u);
/// constant_id of the field size (GpuElement::fieldSize.xyz: grid samples, or Bernstein degree
/// + 1, per axis) that every element with a grid or Bernstein field has, packed n1 | n2 << 8 |
/// n3 << 16 (kSpecFieldSizeBits; sizes above 255 stay generic), read per element when generic:
/// the Bernstein field's sums then run constant loops, as the geometry's do with kSpecDegrees.
XIRAY_CONST(uint, kSpecFieldSize, 8u);
XIRAY_CONST(uint, kSpecFieldSizeBits, 8u);
/// constant_id of the proxy lookup mode (kProxyLookup*, shaders/shared/proxy.h), the
/// caller's argument (ProxyPush::lookupMode, ProxyLookupItem) when generic.
XIRAY_CONST(uint, kSpecProxyLookup, 2u);
/// constant_id of the baseline forms a proxy table holds, a mask of the bits below (generic:
/// all), and whether any of its elements has proxy curves (kSpecFormCurves; without it every
/// element is affine and δ = 0 is compiled in).
XIRAY_CONST(uint, kSpecProxyBaselineForms, 3u);
XIRAY_CONST(uint, kSpecFormPolynomial, 1u);
XIRAY_CONST(uint, kSpecFormSpline, 2u);
XIRAY_CONST(uint, kSpecFormXiChord, 4u);
XIRAY_CONST(uint, kSpecFormCoordinates, 8u);
XIRAY_CONST(uint, kSpecFormCurves, 16u);
/// constant_id of how a proxy table's elements sample their curves, a mask of the two bits
/// below (generic: both): by stations (ProxyTable::stations 2..8) or exactly per sample (0).
XIRAY_CONST(uint, kSpecProxyStationForms, 5u);
XIRAY_CONST(uint, kSpecStationsSpline, 1u);
XIRAY_CONST(uint, kSpecStationsExact, 2u);
/// constant_id of the proxy table's ξ tolerance (ProxyTable::tolerance, the bits of a float; not
/// generic: the shader's default is the default tolerance, 1e-3): a sample whose curve ξ lies
/// beyond the unit cube by more than it is outside the element (shaders/proxy.comp).
XIRAY_CONST(uint, kSpecProxyXiSlack, 6u);
/// constant_id of the classification (kIntegration*, shaders/shared/integral.h; not generic:
/// the shader's default is kIntegrationPreintegrated), chosen per render
/// (IntegralOptions::method): the kernels of the method not used are not compiled.
XIRAY_CONST(uint, kSpecIntegration, 9u);

XIRAY_GPU_END

#endif
