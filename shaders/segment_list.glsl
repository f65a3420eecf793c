// The buffers of the segment work list (shaders/shared/segment_list.h) for the list kernels
// of shaders/direct.comp and shaders/proxy.comp (compiled with XIRAY_SEGMENT_LIST), and the
// pixel of an item. Needs integral.glsl and the including shader's pixel states (`states`,
// shaders/shared/direct.h DirectPixelState) and layer ids (`layerIds`).
#ifndef XIRAY_SEGMENT_LIST_GLSL
#define XIRAY_SEGMENT_LIST_GLSL

#include "shared/segment_list.h"

layout(std430, set = 0, binding = kBindingSegmentLists) buffer Lists {
  SegmentLists lists;
};
layout(std430, set = 0, binding = kBindingSegmentItems) buffer Items {
  SegmentItem items[];
};
layout(std430, set = 0, binding = kBindingSegmentFallbacks) buffer Fallbacks {
  uint fallbacks[];
};

// The pixel of item p = y·width + x.
uvec2 segmentPixel(uint p, uint width) { return uvec2(p % width, p / width); }

// A conflict item's (kSegmentConflict) new entry as the pixel state's pending entry
// (DirectPixelState::entry as segment_collect.comp stores it).
uvec4 conflictEntry(SegmentItem item) {
  uint boundary = (item.ids.w & kSegmentExitBoundary) != 0u ? kPeelBoundaryBit : 0u;
  return uvec4(item.ids.y + 1u, 0u, ((item.ids.z >> kSegmentFaceOutShift) & 7u) | boundary, 0u);
}

// The pixel state's pending entry of a conflict item (kSegmentSlot1: slot 1, else slot 0).
uint conflictSlot(SegmentItem item) { return (item.ids.w & kSegmentSlot1) != 0u ? 1u : 0u; }
uvec4 conflictPending(uint p, SegmentItem item) {
  return conflictSlot(item) == 1u ? states[p].entry2 : states[p].entry;
}

// Keeps a conflict's new entry pending in its slot.
void keepConflictEntry(uint p, SegmentItem item) {
  if (conflictSlot(item) == 1u) {
    states[p].entry2 = conflictEntry(item);
    states[p].entry2XiS = item.xiSOut;
  } else {
    states[p].entry = conflictEntry(item);
    states[p].entryXiS = item.xiSOut;
  }
}

// Whether a conflict's new entry replaces the pending one (the per-pixel consumers' rule,
// shaders/direct.comp): unless it is unconfirmed and the pending one confirmed.
bool conflictReplaces(bool pendingConfirmed, bool newConfirmed) {
  return newConfirmed || !pendingConfirmed;
}

// Stores the accumulated colour of item p's pixel; once opaque, the pixel ends the peeling
// there.
void finishSegment(uint p, uvec2 pixel, vec4 accumulated) {
  states[p].accumulated = accumulated;
  if (rayTerminated(accumulated)) {
    states[p].entry.y = 1u;
    imageStore(layerIds, ivec2(pixel), uvec4(0u));  // opaque: end the peeling here
  }
}

#endif
