#version 450
// Depth peeling, the gather pass (shaders/shared/peel.h): world → clip with the camera of
// core/camera.h, ξ and ids passed on.
#extension GL_GOOGLE_include_directive : require
#include "shared/peel.h"

layout(location = 0) in vec3 inWorld;
layout(location = 1) in vec3 inXi;
layout(location = 2) in uvec2 inIds;  // element, face

layout(location = 0) out vec3 outWorld;
layout(location = 1) out vec3 outXi;
layout(location = 2) flat out uvec2 outIds;

layout(push_constant) uniform Push {
  PeelPush push;
};

void main() {
  mat4 clipFromWorld = mat4(push.clipFromWorld[0], push.clipFromWorld[1], push.clipFromWorld[2],
                            push.clipFromWorld[3]);
  gl_Position = clipFromWorld * vec4(inWorld, 1.0);
  outWorld = inWorld;
  outXi = inXi;
  outIds = inIds;
}
