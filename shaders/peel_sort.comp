#version 450
// Depth peeling, once per frame after the gather (shaders/shared/peel.h): chains every pixel's
// fragments in layer order. Layer by layer, the next fragment is the one after the previous in
// the tolerant key order; `order` links them and the pixel's head becomes the first. One
// dispatch for all layers, so that the layer passes (peel_select.comp) only follow the chain.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(std430, set = 0, binding = kBindingPeelHeads) buffer Heads {
  uint heads[];
};
layout(std430, set = 0, binding = kBindingPeelFragmentXiS) readonly buffer FragmentXiS {
  vec4 fragmentXiS[];
};
layout(std430, set = 0, binding = kBindingPeelLinks) readonly buffer Links {
  uvec2 links[];
};
layout(std430, set = 0, binding = kBindingPeelOrder) writeonly buffer Order {
  uint order[];
};
layout(push_constant) uniform Push {
  PeelPush push;
};

uint rankOf(uint packed) {
  return ((packed & kPeelEntryBit) != 0u ? push.elementCount : 0u) + ((packed >> kPeelIdsShift) - 1u);
}

// Whether key (s, rank) comes after the previous layer's (any key does before the first layer).
bool afterPrevious(bool first, float s, uint rank, float prevS, uint prevRank) {
  return first || s > prevS + push.epsilon || (abs(s - prevS) <= push.epsilon && rank > prevRank);
}

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.width || pixel.y >= push.height) return;
  uint p = pixel.y * push.width + pixel.x;
  uint head = heads[p];
  if (head == kPeelEnd) return;
  uint first = kPeelEnd, last = kPeelEnd;
  float prevS = 0.0;
  uint prevRank = 0u;
  for (uint layer = 0u; layer < push.maxLayers; ++layer) {
    // The smallest s after the previous layer, then the smallest rank within ε of it.
    float sMin = 3.0e38;
    for (uint i = head; i != kPeelEnd; i = links[i].y) {
      float s = fragmentXiS[i].w;
      if (afterPrevious(layer == 0u, s, rankOf(links[i].x), prevS, prevRank)) sMin = min(sMin, s);
    }
    // Equal ranks (two fragments of one element and facing within ε, beside an edge of the
    // inflated surface) go by s, then ξ: the gather appends in no fixed order, the choice
    // must not depend on it.
    uint best = kPeelEnd, bestRank = 0xffffffffu;
    vec4 bestXiS = vec4(0.0);
    for (uint i = head; i != kPeelEnd; i = links[i].y) {
      vec4 xiS = fragmentXiS[i];
      float s = xiS.w;
      uint rank = rankOf(links[i].x);
      bool after = afterPrevious(layer == 0u, s, rank, prevS, prevRank);
      bool before = rank < bestRank ||
                    (rank == bestRank &&
                     (s < bestXiS.w ||
                      (s == bestXiS.w &&
                       (xiS.x < bestXiS.x ||
                        (xiS.x == bestXiS.x &&
                         (xiS.y < bestXiS.y || (xiS.y == bestXiS.y && xiS.z < bestXiS.z)))))));
      if (after && abs(s - sMin) <= push.epsilon && before) {
        best = i;
        bestRank = rank;
        bestXiS = xiS;
      }
    }
    if (best == kPeelEnd) break;
    if (last == kPeelEnd)
      first = best;
    else
      order[last] = best;
    last = best;
    prevS = fragmentXiS[best].w;
    prevRank = bestRank;
  }
  if (last != kPeelEnd) order[last] = kPeelEnd;
  heads[p] = first;
}
