#version 450
// Runs one GLSL twin of a core function per invocation (shaders/shared/differential.h) for
// tests/runtime/test_gpu_differential.cpp. Compiled in float and double (-DXIRAY_DOUBLE).
// The Newton segment walk (kDiffNewtonWalk) is a variant of its own (-DXIRAY_DIFF_WALK): its
// code doubles the kernel's, and lavapipe compiles a kernel anew at every pipeline creation.
#extension GL_GOOGLE_include_directive : require

#include "element_buffers.glsl"
#include "shared/differential.h"
#include "newton.glsl"
#include "grid_field.glsl"
#include "integral.glsl"
#include "camera.glsl"
#include "face_hit.glsl"

layout(local_size_x = kDiffWorkgroupSize) in;

layout(std430, set = 0, binding = kBindingDiffInputs) readonly buffer Inputs {
  REAL inputs[];
};
layout(std430, set = 0, binding = kBindingDiffOutputs) writeonly buffer Outputs {
  REAL outputs[];
};
layout(push_constant) uniform Push {
  DiffPush push;
};
layout(set = 0, binding = kBindingDiffTransferFunction) uniform samplerBuffer transferTexels;
#include "transfer_function.glsl"
#include "preintegration.glsl"
#ifdef XIRAY_DIFF_WALK
#include "newton_segment.glsl"
#endif

VEC3 inputVec(uint base, uint at) {
  return VEC3(inputs[base + at], inputs[base + at + 1], inputs[base + at + 2]);
}

void writeVec(uint base, uint at, VEC3 v) {
  outputs[base + at] = v.x;
  outputs[base + at + 1] = v.y;
  outputs[base + at + 2] = v.z;
}

// Row-major m[r][c] into out[at + 3r + c].
void writeMatrix(uint base, uint at, MAT3 m) {
  for (uint r = 0; r < 3; ++r)
    for (uint c = 0; c < 3; ++c) outputs[base + at + 3 * r + c] = m[c][r];
}

void main() {
  uint item = gl_GlobalInvocationID.x;
  if (item >= push.count) return;
  uint in0 = item * kDiffInputStride, out0 = item * kDiffOutputStride;
  for (uint n = 0; n < kDiffOutputStride; ++n) outputs[out0 + n] = REAL(0);
  uint e = uint(inputs[in0]);
  VEC3 a = inputVec(in0, 1), b = inputVec(in0, 4), c = inputVec(in0, 7);

#ifndef XIRAY_DIFF_WALK
  if (push.function == kDiffBernstein) {
    REAL v[4], d[4];
    bernsteinWithDerivative(int(inputs[in0]), a.x, v, d);
    for (uint i = 0; i < 4; ++i) {
      outputs[out0 + i] = v[i];
      outputs[out0 + 4 + i] = d[i];
    }
  } else if (push.function == kDiffComponents) {
    VEC3 q;
    MAT3 dq;
    elementComponentsWithGradient(e, a, q, dq);
    writeVec(out0, 0, q);
    writeMatrix(out0, 3, dq);
  } else if (push.function == kDiffConversion) {
    VEC3 x;
    MAT3 dxdq;
    toCartesianWithJacobian(elementCoordinateSystem(e), elementScalars[e].x, a, x, dxdq);
    writeVec(out0, 0, x);
    writeMatrix(out0, 3, dxdq);
  } else if (push.function == kDiffWorldJacobian) {
    VEC3 x;
    MAT3 j;
    worldAndJacobian(e, a, x, j);
    writeVec(out0, 0, x);
    writeMatrix(out0, 3, j);
  } else if (push.function == kDiffNewtonStep) {
    VEC3 xi = a, x, delta;
    MAT3 j;
    worldAndJacobian(e, xi, x, j);
    REAL r = length(x - b);
    REAL slack = REAL(push.newton.xiSlack);
    int step = newtonStep(e, b, -slack, REAL(1) + slack, false, xi, x, j, r, delta);
    writeVec(out0, 0, xi);
    outputs[out0 + 3] = step == kStepMoved ? REAL(1) : REAL(0);
  } else if (push.function == kDiffInverseMap) {
    InverseResult result = inverseMap(e, b, push.newton, c);
    writeVec(out0, 0, result.xi);
    outputs[out0 + 3] = REAL(result.status);
    outputs[out0 + 4] = REAL(result.iterations);
    outputs[out0 + 5] = result.residual;
  } else if (push.function == kDiffGridField) {
    REAL value;
    VEC3 gradient;
    gridFieldWithGradient(e, a, value, gradient);
    outputs[out0] = value;
    writeVec(out0, 1, gradient);
  } else if (push.function == kDiffComposite) {
    vec4 accumulated = vec4(vec3(a), float(c.x));
    float stepRatio = float(c.z);
    compositeSample(accumulated, vec4(vec3(b), float(c.y)), stepRatio);
    for (uint i = 0; i < 4; ++i) outputs[out0 + i] = REAL(accumulated[i]);
    outputs[out0 + 4] = REAL(correctedOpacity(float(c.y), stepRatio));
    outputs[out0 + 5] = rayTerminated(accumulated) ? REAL(1) : REAL(0);
  } else if (push.function == kDiffFirstSample) {
    outputs[out0] = REAL(firstSampleIndex(a.x, a.y));
  } else if (push.function == kDiffCameraRay) {
    vec3 origin, direction;
    cameraRayAt(push.camera, float(a.x), float(a.y), origin, direction);
    writeVec(out0, 0, VEC3(origin));
    writeVec(out0, 3, VEC3(direction));
  } else if (push.function == kDiffTransferLookup) {
    vec4 rgba = transferLookup(float(a.x), uint(inputs[in0]));
    for (uint i = 0; i < 4; ++i) outputs[out0 + i] = REAL(rgba[i]);
  } else if (push.function == kDiffCompositeInterval) {
    vec4 accumulated = vec4(vec3(b), float(c.x));
    compositeInterval(accumulated, float(a.x), float(a.y), float(a.z), push.transferPointCount);
    vec4 m = preintegrationMean(float(a.x), float(a.y), push.transferPointCount);
    for (uint i = 0; i < 4; ++i) {
      outputs[out0 + i] = REAL(accumulated[i]);
      outputs[out0 + 4 + i] = REAL(m[i]);
    }
  } else if (push.function == kDiffRefineHit) {
    uint flags = uint(inputs[in0 + 11]);
    VEC3 xi = a;
    REAL s = inputs[in0 + 10];
    bool confirmed =
        refinePeeledHit(e, flags & 7u, (flags & 8u) != 0u, (flags & 16u) != 0u, b, c, xi, s);
    writeVec(out0, 0, xi);
    outputs[out0 + 3] = s;
    outputs[out0 + 4] = confirmed ? REAL(1) : REAL(0);
  }
#else
  if (push.function == kDiffNewtonWalk) {
    REAL sOut = inputs[in0 + 11], step = inputs[in0 + 12];
    float stepRatio = float(inputs[in0 + 13]);
    int k = int(inputs[in0 + 14]);
    uint flags = uint(inputs[in0 + 23]);
    float vIn, vOut;
    bool entryDefined = segmentEndValue(e, c, (flags & 1u) != 0u, vIn);
    bool exitDefined = segmentEndValue(e, inputVec(in0, 20), (flags & 2u) != 0u, vOut);
    NewtonWalk walk = startNewtonWalk(c, inputs[in0 + 10], step, entryDefined, vIn);
    if (k >= 0) {
      walk.k = k;
      walk.chain = startChain(walk.sPrev, (flags & 4u) != 0u, float(inputs[in0 + 24]));
    }
    GpuNewtonOptions given = push.newton;
    given.initialGuess = kGuessGiven;
    vec4 accumulated = vec4(inputs[in0 + 16], inputs[in0 + 17], inputs[in0 + 18],
                            inputs[in0 + 19]);
    uint samples = 0u, failures = 0u, outside = 0u, iterations = 0u;
    bool done = walkSegmentNewton(e, a, b, walk, sOut, step, stepRatio,
                                  push.transferPointCount, given, inputs[in0 + 15] != REAL(0),
                                  exitDefined, vOut, accumulated, samples, failures, outside,
                                  iterations);
    for (uint i = 0; i < 4; ++i) outputs[out0 + i] = REAL(accumulated[i]);
    outputs[out0 + 4] = REAL(samples);
    outputs[out0 + 5] = REAL(failures);
    outputs[out0 + 6] = REAL(outside);
    outputs[out0 + 7] = REAL(iterations);
    outputs[out0 + 8] = done ? REAL(1) : REAL(0);
    outputs[out0 + 9] = REAL(walk.k);
    writeVec(out0, 10, walk.xi);
    outputs[out0 + 13] = walk.sPrev;
    outputs[out0 + 14] = walk.cutShort ? REAL(1) : REAL(0);
    outputs[out0 + 15] = REAL(walk.chain.value);
    outputs[out0 + 16] = walk.chain.open ? REAL(1) : REAL(0);
  }
#endif
}
