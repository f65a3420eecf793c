#version 450
// Depth peeling, one layer (shaders/shared/peel.h): per pixel, the next fragment of the chain
// that peel_sort.comp made, written in place of the previous layer (ids 0 where none is left:
// the pixel is exhausted from then on); the pixel's head moves on to the fragment after it.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform image2D layerXiS;
layout(std430, set = 0, binding = kBindingPeelHeads) buffer Heads {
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
layout(std430, set = 0, binding = kBindingPeelOrder) readonly buffer Order {
  uint order[];
};
layout(push_constant) uniform Push {
  PeelPush push;
};

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.width || pixel.y >= push.height) return;
  // Exhausted, or ended by the consumer (an opaque ray): ids stay 0.
  if (push.layer > 0u && imageLoad(layerIds, ivec2(pixel)).x == 0u) return;
  uint p = pixel.y * push.width + pixel.x;
  uint i = heads[p];
  if (i == kPeelEnd) {
    imageStore(layerIds, ivec2(pixel), uvec4(0u));
    return;
  }
  uint packed = links[i].x;
  imageStore(layerIds, ivec2(pixel), uvec4(packed >> kPeelIdsShift, packed & kPeelFaceBitsMask, 0u, 0u));
  imageStore(layerXiS, ivec2(pixel), fragmentXiS[i]);
  heads[p] = order[i];
  atomicAdd(counters[kPeelCounterLayerPixels], 1u);
}
