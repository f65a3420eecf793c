#version 450
// Segment work list, step 1 (shaders/shared/segment_list.h): over the pixels of a peeled
// layer, pairs entries and exits in the pixel state as the per-pixel consumers of
// shaders/direct.comp and shaders/proxy.comp do, and appends every completed segment, with the
// rasterised ends, to the list; the mode's list kernel refines and integrates it. Two entries
// may wait (shaders/pending_entry.glsl); an exit of an element with none waiting is dropped,
// as there. An entry into a taken slot is appended as a conflict (kSegmentConflict) and
// leaves the pixel state as it is: the list kernel refines both and keeps the one the
// per-pixel consumers keep.
#extension GL_GOOGLE_include_directive : require
#include "shared/direct.h"
#include "shared/segment_list.h"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform readonly uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform readonly image2D layerXiS;
layout(std430, set = 0, binding = kBindingDirectState) buffer States {
  DirectPixelState states[];
};
layout(std430, set = 0, binding = kBindingDirectCounters) buffer Counters {
  uint counters[];
};
layout(std430, set = 0, binding = kBindingSegmentLists) buffer Lists {
  SegmentLists lists;
};
layout(std430, set = 0, binding = kBindingSegmentItems) writeonly buffer Items {
  SegmentItem items[];
};
layout(push_constant) uniform Push {
  ConsumePush push;
};

#include "pending_entry.glsl"

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.camera.size.x || pixel.y >= push.camera.size.y) return;
  uvec2 ids = imageLoad(layerIds, ivec2(pixel)).xy;
  if (ids.x == 0u) return;
  uint p = pixel.y * push.camera.size.x + pixel.x;
  uvec4 entry0 = states[p].entry;
  if (entry0.y != 0u) return;  // opaque
  uvec4 entry1 = states[p].entry2;
  uint e = ids.x - 1u, face = ids.y & 7u;
  vec4 xiS = imageLoad(layerXiS, ivec2(pixel));
  uint boundary = ids.y & kPeelBoundaryBit;  // a fragment of the inflated exterior surface
  bool isEntry = (ids.y & kPeelEntryBit) != 0u;
  // The slot of this fragment's element (shaders/pending_entry.glsl): an entry into a free one
  // waits; an entry into a taken one is a conflict; an exit with a pending entry of its
  // element completes a segment. Only the entries are read, and a slot's ξ, s where an item
  // takes it.
  uint slot = 0u;
  bool item = false;
  if (isEntry) {
    slot = entrySlot(entry0, entry1, e);
    item = (slot == 0u ? entry0 : entry1).x != 0u;
    if (secondEntryWaits(entry0, entry1, e)) {
      // Both wait, the older in slot 0 (shaders/pending_entry.glsl addSecondEntry).
      item = false;
      if (entry0.x == 0u) {
        states[p].entry = uvec4(entry1.x, entry0.y, entry1.z, entry1.w);
        states[p].entryXiS = states[p].entry2XiS;
      }
      states[p].entry2 = uvec4(e + 1u, 0u, face | boundary, 0u);
      states[p].entry2XiS = xiS;
    } else if (!item) {
      uvec4 entry = uvec4(e + 1u, 0u, face | boundary, 0u);
      if (slot == 0u) {
        states[p].entry = entry;
        states[p].entryXiS = xiS;
      } else {
        states[p].entry2 = entry;
        states[p].entry2XiS = xiS;
      }
    }
  } else {
    int found = exitSlot(entry0, entry1, e);
    item = found >= 0;
    slot = uint(max(found, 0));
    if (item) {
      if (slot == 0u)
        states[p].entry.x = 0u;
      else
        states[p].entry2.x = 0u;
    }
  }
  if (item) {
    // A segment, or a conflict: the pending entry and this one (shaders/shared/segment_list.h).
    uvec4 pending = slot == 0u ? entry0 : entry1;
    uint n = atomicAdd(lists.segmentCount, 1u);
    atomicMax(lists.segmentDispatch.x, n / kSegmentWorkgroupSize + 1u);
    SegmentItem it;
    it.xiSIn = slot == 0u ? states[p].entryXiS : states[p].entry2XiS;
    it.xiSOut = xiS;
    it.ids = uvec4(p, e, (pending.z & 7u) | (face << kSegmentFaceOutShift),
                   ((pending.z & kPeelBoundaryBit) != 0u ? kSegmentEntryBoundary : 0u) |
                       (boundary != 0u ? kSegmentExitBoundary : 0u) |
                       (isEntry ? kSegmentConflict : 0u) | (slot == 1u ? kSegmentSlot1 : 0u));
    items[n] = it;
  }
  atomicAdd(counters[kCounterActive], 1u);
}
