// The buffers of the segment work list (shaders/shared/segment_list.h) for the list kernels
// of shaders/direct.comp and shaders/proxy.comp (compiled with XIRAY_SEGMENT_LIST), and the
// pixel of an item.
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

#endif
