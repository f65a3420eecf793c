#version 450
// Depth peeling, the gather pass (shaders/shared/peel.h): every fragment of the tessellated
// faces is appended to its pixel's list with its key (s along the pixel ray, facing, element)
// and its interpolated ξ. No attachments: the lists are the output.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inXi;
layout(location = 2) flat in uvec2 inIds;

layout(push_constant) uniform Push {
  PeelPush push;
};

layout(std430, set = 0, binding = kBindingPeelHeads) buffer Heads {
  uint heads[];
};
layout(std430, set = 0, binding = kBindingPeelFragmentXiS) writeonly buffer FragmentXiS {
  vec4 fragmentXiS[];
};
layout(std430, set = 0, binding = kBindingPeelLinks) writeonly buffer Links {
  uvec2 links[];
};
layout(std430, set = 0, binding = kBindingPeelCounters) buffer Counters {
  uint counters[];
};

void main() {
  uvec2 pixel = uvec2(gl_FragCoord.xy);
  vec3 toPoint = inWorld - push.eye.xyz;
  float s = push.eye.w > 0.5 ? dot(toPoint, push.forward.xyz) : length(toPoint);
  uint index = atomicAdd(counters[kPeelCounterFragments], 1u);
  if (index >= push.capacity) return;  // counted: the host grows the arrays and gathers again
  uint next = atomicExchange(heads[pixel.y * push.width + pixel.x], index);
  fragmentXiS[index] = vec4(inXi, s);
  uint faceBits = inIds.y | (gl_FrontFacing ? kPeelEntryBit : 0u);
  links[index] = uvec2(((inIds.x + 1u) << kPeelIdsShift) | faceBits, next);
}
