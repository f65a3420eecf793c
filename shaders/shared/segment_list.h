#ifndef XIRAY_SHADERS_SHARED_SEGMENT_LIST_H
#define XIRAY_SHADERS_SHARED_SEGMENT_LIST_H
/// The segment work list of the peeled modes (docs/proxy-rays.md "Segment work list"; shared
/// by runtime/segment_list.cpp, shaders/segment_collect.comp and the list variants of
/// shaders/direct.comp and shaders/proxy.comp).
///
/// Per peeled layer, instead of one kernel over every pixel that integrates where a segment
/// ends (on lavapipe a kernel costs its full body on every 8-pixel row, active or not):
/// 1. segment_collect.comp, over the pixels: pairs entries and exits in the pixel state
///    (DirectPixelState) as the per-pixel consumers do, and appends each completed segment,
///    with the rasterised ends, to the list (SegmentItem) — a load and a store per pixel; an
///    entry while another is pending is listed as a conflict (kSegmentConflict) for step 2;
/// 2. the mode's list kernel, an indirect dispatch over the list only: refines both ends on
///    the exact faces, integrates the segment into the pixel's accumulated colour and marks the
///    pixel opaque as before. A pixel has at most one segment per layer, so the lanes never
///    share a pixel and the order of the samples along every ray is the per-pixel consumers';
///    the images are the same;
/// 3. a second list (indices into the first) that another kernel integrates in its own
///    indirect dispatch, so its code is not carried by every lane of the list kernel: in the
///    proxy mode the segments whose curve lookup falls back (ends refined), for Newton per
///    sample; in the direct mode the segments where a sample's Newton from the predicted guess
///    failed (the walk so far in the item), for the retry from the seed grid.
/// The lists restart per layer (vkCmdUpdateBuffer of SegmentLists), so their capacity is one
/// item per pixel.

#include "common.h"
#include "peel.h"

XIRAY_GPU_BEGIN

XIRAY_CONST(uint, kBindingSegmentLists, 21u);
XIRAY_CONST(uint, kBindingSegmentItems, 22u);
XIRAY_CONST(uint, kBindingSegmentFallbacks, 23u);

/// Lanes per workgroup of the list kernels (1-D).
XIRAY_CONST(uint, kSegmentWorkgroupSize, 64u);
/// Face codes in SegmentItem::ids.z: faceIn | faceOut << kSegmentFaceOutShift.
XIRAY_CONST(uint, kSegmentFaceOutShift, 4u);
/// Flags in SegmentItem::ids.w: the entry or the exit is a fragment of the inflated exterior
/// surface (shaders/shared/peel.h kPeelBoundaryBit; the list kernels refine it with
/// refineBoundaryHit, shaders/face_hit.glsl refinePeeledHit).
XIRAY_CONST(uint, kSegmentEntryBoundary, 1u);
XIRAY_CONST(uint, kSegmentExitBoundary, 2u);
/// An entry conflict, not a segment (SegmentItem). The per-pixel consumers keep a confirmed
/// pending entry against an unconfirmed new one (shaders/direct.comp: at the rim of an
/// interior face the inflated hull of the element beside the one a ray enters gives an
/// entry/exit sliver whose two fragments tie with the real crossing and are peeled exit first,
/// so the sliver's entry follows the real one). Which of the two is confirmed is known only
/// after refinement, so the collect pass, at an entry while one is pending, lists the two
/// instead of choosing; the list kernel refines both with the ends of the segments (the same
/// code, no extra pass) and leaves the one the rule keeps pending in the pixel state. Rare: a
/// pending entry at the next entry means a lost exit or such a sliver (6 entries on the 512²
/// heart at orbit 30,20, whose rays cover 57,000 pixels).
XIRAY_CONST(uint, kSegmentConflict, 4u);
/// Flags of an item on the retry or fallback list (its other flags are spent by then): the
/// entry's or walk's pre-integration chain is open (shaders/newton_segment.glsl NewtonWalk), and
/// the exit has a field value (the direct mode's retry list: in xiSOut.z).
XIRAY_CONST(uint, kSegmentChainOpen, 8u);
XIRAY_CONST(uint, kSegmentExitValue, 16u);
/// The item's pending entry is the pixel state's slot 1 (entry2; shaders/pending_entry.glsl),
/// not slot 0: where a conflict's kept entry goes.
XIRAY_CONST(uint, kSegmentSlot1, 32u);

/// One segment: element e's entry and exit at one pixel, as rasterised (the list kernel
/// refines them) or, in the fallback list, refined. A conflict (kSegmentConflict): "in" is
/// the pending entry (its element in the pixel state), "out" the new entry, of element e.
struct SegmentItem {
  vec4 xiSIn;   ///< ξ, s of the entry
  vec4 xiSOut;  ///< ξ, s of the exit
  uvec4 ids;    ///< x = pixel (y·width + x), y = element, z = faces, w = kSegment* flags
};

/// The list counts and the indirect dispatch commands (VkDispatchIndirectCommand at
/// segmentDispatch and fallbackDispatch: x = workgroups, y = z = 1), reset per layer.
struct SegmentLists {
  uint segmentCount;
  uint fallbackCount;
  uint pad0;
  uint pad1;
  uvec4 segmentDispatch;
  uvec4 fallbackDispatch;
};

XIRAY_GPU_END

#ifdef __cplusplus
static_assert(sizeof(xiray::gpu::SegmentItem) == 48);
static_assert(sizeof(xiray::gpu::SegmentLists) == 48);
static_assert(offsetof(xiray::gpu::SegmentLists, segmentDispatch) == 16);
static_assert(offsetof(xiray::gpu::SegmentLists, fallbackDispatch) == 32);
#endif

#endif
