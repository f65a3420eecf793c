#version 450
// Depth-peeling layer consumer that records every pixel's layers (shaders/shared/peel.h
// LayerRecord), each refined on the exact face: the per-pixel layer lists that the tests
// compare with the CPU's exact segments (core/segments.h).
#extension GL_GOOGLE_include_directive : require
#include "element_buffers.glsl"
#include "shared/peel.h"
#include "newton.glsl"
#include "camera.glsl"
#include "face_hit.glsl"

layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform readonly uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform readonly image2D layerXiS;
layout(std430, set = 0, binding = kBindingLayerRecords) buffer Records {
  LayerRecord records[];
};
layout(std430, set = 0, binding = kBindingLayerCounts) buffer Counts {
  uint counts[];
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
  uint n = counts[p];
  if (n >= push.maxLayers) return;
  vec4 xiS = imageLoad(layerXiS, ivec2(pixel));
  uint e = ids.x - 1u, face = ids.y & 7u;
  vec3 o, d;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, o, d);
  vec3 xi = xiS.xyz;
  float s = xiS.w;
  bool entry = (ids.y & kPeelEntryBit) != 0u;
  // As the direct mode refines (shaders/direct.comp).
  bool refined = refinePeeledHit(e, face, (ids.y & kPeelBoundaryBit) != 0u, entry, o, d, xi, s);
  records[p * push.maxLayers + n].xiS = vec4(xi, s);
  records[p * push.maxLayers + n].ids = uvec4(e, face, entry ? 1u : 0u, refined ? 1u : 0u);
  counts[p] = n + 1u;
}
