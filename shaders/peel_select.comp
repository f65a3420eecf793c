#version 450
// Depth peeling, one layer (shaders/shared/peel.h): per pixel, the fragment that follows the
// previous layer in the tolerant key order, from the pixel's gathered list, written in place
// of the previous layer (ids 0 where none is left: the pixel is exhausted from then on).
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform image2D layerXiS;
layout(std430, set = 0, binding = kBindingPeelHeads) readonly buffer Heads {
  uint heads[];
};
layout(std430, set = 0, binding = kBindingPeelFragmentXiS) readonly buffer FragmentXiS {
  vec4 fragmentXiS[];
};
layout(std430, set = 0, binding = kBindingPeelLinks) readonly buffer Links {
  uvec2 links[];
};
layout(std430, set = 0, binding = kBindingPeelCounters) buffer Counters {
  uint counters[];
};
layout(push_constant) uniform Push {
  PeelPush push;
};

uint rankOf(uint faceBits, uint elementPlusOne) {
  return ((faceBits & kPeelEntryBit) != 0u ? push.elementCount : 0u) + (elementPlusOne - 1u);
}

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.width || pixel.y >= push.height) return;
  bool first = push.layer == 0u;
  float prevS = 0.0;
  uint prevRank = 0u;
  if (!first) {
    uvec2 prev = imageLoad(layerIds, ivec2(pixel)).xy;
    if (prev.x == 0u) return;  // exhausted, or ended by the consumer (an opaque ray)
    prevS = imageLoad(layerXiS, ivec2(pixel)).w;
    prevRank = rankOf(prev.y, prev.x);
  }
  uint head = heads[pixel.y * push.width + pixel.x];
  // The smallest s after the previous layer, then the smallest rank within ε of it.
  float sMin = 3.0e38;
  for (uint i = head; i != kPeelEnd; i = links[i].y) {
    float s = fragmentXiS[i].w;
    uint rank = rankOf(links[i].x & kPeelFaceBitsMask, links[i].x >> kPeelIdsShift);
    bool after = first || s > prevS + push.epsilon ||
                 (abs(s - prevS) <= push.epsilon && rank > prevRank);
    if (after) sMin = min(sMin, s);
  }
  uint best = kPeelEnd, bestRank = 0xffffffffu;
  for (uint i = head; i != kPeelEnd; i = links[i].y) {
    float s = fragmentXiS[i].w;
    uint rank = rankOf(links[i].x & kPeelFaceBitsMask, links[i].x >> kPeelIdsShift);
    bool after = first || s > prevS + push.epsilon ||
                 (abs(s - prevS) <= push.epsilon && rank > prevRank);
    if (after && abs(s - sMin) <= push.epsilon && rank < bestRank) {
      best = i;
      bestRank = rank;
    }
  }
  if (best == kPeelEnd) {
    imageStore(layerIds, ivec2(pixel), uvec4(0u));
    return;
  }
  uint packed = links[best].x;
  imageStore(layerIds, ivec2(pixel), uvec4(packed >> kPeelIdsShift, packed & kPeelFaceBitsMask, 0u, 0u));
  imageStore(layerXiS, ivec2(pixel), fragmentXiS[best]);
  atomicAdd(counters[kPeelCounterLayerPixels], 1u);
}
