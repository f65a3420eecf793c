#version 450
// Depth peeling raster passes (shaders/shared/peel.h): compiled plain for the "nearest" pass
// and with -DPEEL_SELECT for the "select" pass.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inXi;
layout(location = 2) flat in uvec2 inIds;

layout(push_constant) uniform Push {
  PeelPush push;
};

layout(set = 0, binding = kBindingPeelPrevIds, rg32ui) uniform readonly uimage2D prevIds;
layout(set = 0, binding = kBindingPeelPrevXiS, rgba32f) uniform readonly image2D prevXiS;

#ifdef PEEL_SELECT
layout(set = 0, binding = kBindingPeelSMin, r32f) uniform readonly image2D sMinImage;
layout(location = 0) out vec4 outXiS;
layout(location = 1) out uvec2 outIds;
#else
layout(location = 0) out float outS;
#endif

void main() {
  ivec2 pixel = ivec2(gl_FragCoord.xy);
  vec3 toPoint = inWorld - push.eye.xyz;
  float s = push.eye.w > 0.5 ? dot(toPoint, push.forward.xyz) : length(toPoint);
  bool entry = gl_FrontFacing;
  uint rank = (entry ? push.elementCount : 0u) + inIds.x;

  // After the previous layer (tolerant key order)?
  uvec2 prev = imageLoad(prevIds, pixel).xy;
  if (prev.x == kPeelExhausted) discard;
  if (prev.x != 0u) {
    float prevS = imageLoad(prevXiS, pixel).w;
    uint prevRank = ((prev.y & kPeelEntryBit) != 0u ? push.elementCount : 0u) + (prev.x - 1u);
    bool after = s > prevS + push.epsilon || (abs(s - prevS) <= push.epsilon && rank > prevRank);
    if (!after) discard;
  }

#ifdef PEEL_SELECT
  float sMin = imageLoad(sMinImage, pixel).x;
  if (abs(s - sMin) > push.epsilon) discard;
  gl_FragDepth = (float(rank) + 0.5) / float(2u * push.elementCount + 1u);
  outXiS = vec4(inXi, s);
  outIds = uvec2(inIds.x + 1u, inIds.y | (entry ? kPeelEntryBit : 0u));
#else
  gl_FragDepth = clamp(s * push.forward.w, 0.0, 1.0);
  outS = s;
#endif
}
