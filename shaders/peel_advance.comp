#version 450
// Depth peeling, end of a layer (shaders/shared/peel.h): the layer just peeled becomes the
// previous layer where it has a fragment; where it has none the pixel is exhausted
// (kPeelExhausted), so later passes discard all its fragments.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform readonly uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform readonly image2D layerXiS;
layout(set = 0, binding = kBindingPeelPrevIds, rg32ui) uniform uimage2D prevIds;
layout(set = 0, binding = kBindingPeelPrevXiS, rgba32f) uniform writeonly image2D prevXiS;

void main() {
  ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(pixel, imageSize(layerIds)))) return;
  uvec2 ids = imageLoad(layerIds, pixel).xy;
  if (ids.x != 0u) {
    imageStore(prevIds, pixel, uvec4(ids, 0u, 0u));
    imageStore(prevXiS, pixel, imageLoad(layerXiS, pixel));
  } else {
    imageStore(prevIds, pixel, uvec4(kPeelExhausted, 0u, 0u, 0u));
  }
}
