#version 450
// Segment work list, step 1 (shaders/shared/segment_list.h): over the pixels of a peeled
// layer, pairs entries and exits in the pixel state as the per-pixel consumers of
// shaders/direct.comp and shaders/proxy.comp do, and appends every completed segment, with the
// rasterised ends, to the list; the mode's list kernel refines and integrates it. An exit of
// another element than the pending entry leaves the entry waiting, as there. An entry while
// another is pending is appended as a conflict (kSegmentConflict) and leaves the pixel state
// as it is: the list kernel refines both and keeps the one the per-pixel consumers keep.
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

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.camera.size.x || pixel.y >= push.camera.size.y) return;
  uvec2 ids = imageLoad(layerIds, ivec2(pixel)).xy;
  if (ids.x == 0u) return;
  uint p = pixel.y * push.camera.size.x + pixel.x;
  uvec4 entry = states[p].entry;
  if (entry.y != 0u) return;  // opaque
  uint e = ids.x - 1u, face = ids.y & 7u;
  vec4 xiS = imageLoad(layerXiS, ivec2(pixel));
  uint boundary = ids.y & kPeelBoundaryBit;  // a fragment of the inflated exterior surface
  bool isEntry = (ids.y & kPeelEntryBit) != 0u;
  if (isEntry && entry.x == 0u) {
    states[p].entry = uvec4(e + 1u, 0u, face | boundary, 0u);
    states[p].entryXiS = xiS;
  } else if (isEntry || entry.x == e + 1u) {
    // A segment, or a conflict: the pending entry and this one (shaders/shared/segment_list.h).
    uint n = atomicAdd(lists.segmentCount, 1u);
    atomicMax(lists.segmentDispatch.x, n / kSegmentWorkgroupSize + 1u);
    SegmentItem item;
    item.xiSIn = states[p].entryXiS;
    item.xiSOut = xiS;
    item.ids = uvec4(p, e, (entry.z & 7u) | (face << kSegmentFaceOutShift),
                     ((entry.z & kPeelBoundaryBit) != 0u ? kSegmentEntryBoundary : 0u) |
                         (boundary != 0u ? kSegmentExitBoundary : 0u) |
                         (isEntry ? kSegmentConflict : 0u));
    items[n] = item;
    if (!isEntry) states[p].entry.x = 0u;
  }
  atomicAdd(counters[kCounterActive], 1u);
}
