#ifndef XIRAY_SHADERS_SHARED_PEEL_H
#define XIRAY_SHADERS_SHARED_PEEL_H
/// Depth peeling (docs/design.md §5 GPU path), shared by runtime/depth_peeling.cpp and
/// shaders/peel.vert, peel.frag, peel_select.comp, peel_record.comp.
///
/// One raster pass per frame ("gather", peel.frag) appends every fragment of the tessellated
/// faces to its pixel's list (an A-buffer: fragment xiS and link arrays, heads per pixel,
/// kPeelCounterFragments counts them); one compute pass ("sort", peel_sort.comp) chains each
/// pixel's fragments in layer order (kBindingPeelOrder); then each layer costs one light
/// compute pass over the pixels ("select", peel_select.comp) that takes the next fragment of
/// the chain. A fragment's key is
/// (s, rank) with s its distance along the pixel ray (world units, core/camera.h) and
/// rank = order·E + element, order 0 for an exit (back-facing) and 1 for an entry: ties between
/// coincident faces of neighbouring elements go exit-before-entry, then by element id, so the
/// exit of one element always precedes the entry of the next and they never z-fight. Keys
/// compare with a tolerance: a fragment comes after the previous layer (s_p, rank_p) when
/// s > s_p + ε, or |s − s_p| <= ε and rank > rank_p. The next layer is, among the fragments
/// after the previous layer, the smallest rank of those within ε of the smallest s (fragments
/// that are not after the previous layer are left out: the duplicates of a tie). The select
/// pass writes it in place of the previous layer: ξ and s (RGBA32F) and ids (RG32UI:
/// element + 1, face | facing·8 | boundary·16; 0 = no layer at this pixel, which stays so for
/// every later layer: the pixel is exhausted) and counts the pixels that got a layer
/// (kPeelCounterLayerPixels); peeling stops at 0.

#include "common.h"

XIRAY_GPU_BEGIN

/// Buffers of the gather and select passes (set 0).
XIRAY_CONST(uint, kBindingPeelHeads, 4u);      ///< per pixel the newest fragment, or kPeelEnd
XIRAY_CONST(uint, kBindingPeelFragmentXiS, 5u);  ///< per fragment vec4(ξ, s)
XIRAY_CONST(uint, kBindingPeelLinks, 6u);      ///< per fragment uvec2(packed ids, next)
XIRAY_CONST(uint, kBindingPeelCounters, 11u);  ///< kPeelCounter*
XIRAY_CONST(uint, kBindingPeelOrder, 12u);     ///< per fragment the next in layer order
/// Storage images and buffers of the layer consumers (set 0, beside the element buffers).
XIRAY_CONST(uint, kBindingLayerIds, 7u);
XIRAY_CONST(uint, kBindingLayerXiS, 8u);
XIRAY_CONST(uint, kBindingLayerRecords, 9u);
XIRAY_CONST(uint, kBindingLayerCounts, 10u);

/// The end of a pixel's fragment list (heads and links).
XIRAY_CONST(uint, kPeelEnd, 0xffffffffu);
/// Counters: fragments gathered (also those beyond the capacity: the host grows the arrays
/// and gathers again), pixels that got the current layer.
XIRAY_CONST(uint, kPeelCounterFragments, 0u);
XIRAY_CONST(uint, kPeelCounterLayerPixels, 1u);
XIRAY_CONST(uint, kPeelCounterCount, 2u);
/// A fragment's link .x: (element + 1) << kPeelIdsShift | face bits (face | entry | boundary).
XIRAY_CONST(uint, kPeelIdsShift, 5u);
XIRAY_CONST(uint, kPeelFaceBitsMask, 31u);
/// Facing bit in the ids image (.y = face | facing·kPeelEntryBit | boundary·kPeelBoundaryBit).
XIRAY_CONST(uint, kPeelEntryBit, 8u);
/// Set in PeelVertex::face and the ids image for a face on the model's exterior surface, whose
/// triangles are inflated (DepthPeelingOptions::inflateBoundary): the fragment's s is then
/// conservative (before the element's true entry, after its true exit), see
/// shaders/face_hit.glsl refineBoundaryHit.
XIRAY_CONST(uint, kPeelBoundaryBit, 16u);
XIRAY_CONST(uint, kPeelWorkgroupSize, 8u);

/// One vertex of the face tessellation (core/faces.h FaceMesh).
struct PeelVertex {
  float x, y, z;      ///< world position
  float xi0, xi1, xi2;  ///< element ξ
  uint element;
  uint face;  ///< face | kPeelBoundaryBit on an inflated boundary face
};

/// The camera as core/camera.h defines its rays, for shaders that make pixel rays.
struct GpuCamera {
  vec4 eye;      ///< xyz eye, w = 1 for orthographic
  vec4 forward;  ///< xyz unit view direction, w = tan(fovY/2) (perspective)
  vec4 right;    ///< xyz unit right, w = width/height
  vec4 up;       ///< xyz unit true up, w = view height (orthographic)
  uvec4 size;    ///< x = width, y = height (pixels)
};

/// Push constants of the gather, sort and select passes.
struct PeelPush {
  vec4 clipFromWorld[4];  ///< columns of the 4×4 projection·view matrix
  vec4 eye;               ///< xyz eye, w = 1 for orthographic
  vec4 forward;           ///< xyz view direction, w = 1 / far s
  float epsilon;          ///< tie tolerance on s, world units
  uint elementCount;
  uint capacity;          ///< fragments the arrays hold
  uint width;             ///< image width (pixel index y·width + x)
  uint height;
  uint layer;             ///< select: the layer to peel (0 = nearest)
  uint maxLayers;         ///< sort: layers chained per pixel at most
  uint pad1;
};

/// One recorded layer at one pixel (peel_record.comp), s and ξ refined on the exact face.
struct LayerRecord {
  vec4 xiS;    ///< xyz = ξ, w = s
  uvec4 ids;   ///< x = element, y = face, z = 1 for entry / 0 for exit, w = 1 if refined onto
               ///< the face itself (as the direct mode confirms a hit, shaders/direct.comp)
};

/// Push constants of the layer consumers.
struct ConsumePush {
  GpuCamera camera;
  uint layer;      ///< index of this layer (0 = nearest)
  uint maxLayers;  ///< records per pixel
  uint pad0;
  uint pad1;
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::PeelVertex) == 32);
static_assert(offsetof(xiray::gpu::PeelVertex, element) == 24);
static_assert(sizeof(xiray::gpu::GpuCamera) == 80);
static_assert(sizeof(xiray::gpu::PeelPush) == 128);
static_assert(offsetof(xiray::gpu::PeelPush, epsilon) == 96);
static_assert(sizeof(xiray::gpu::LayerRecord) == 32);
static_assert(sizeof(xiray::gpu::ConsumePush) == 96);
static_assert(offsetof(xiray::gpu::ConsumePush, layer) == 80);
#endif

#endif
