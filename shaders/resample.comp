#version 450
// The `resample` mode (shaders/shared/resample.h): one invocation per pixel ray, samples
// s_k = k·Δ inside the grid's box, hardware trilinear filtering of (value, mask), each sample
// classified (kIntegrationSampled) or each interval between two samples inside the model
// pre-integrated (kIntegrationPreintegrated).
#extension GL_GOOGLE_include_directive : require
#include "shared/direct.h"
#include "shared/resample.h"
#include "camera.glsl"
#include "integral.glsl"

layout(local_size_x = kResampleWorkgroupSize, local_size_y = kResampleWorkgroupSize) in;

layout(set = 0, binding = kBindingResampleVolume) uniform sampler3D volume;
layout(std430, set = 0, binding = kBindingResampleOutput) writeonly buffer Output {
  vec4 accumulatedOut[];
};
layout(set = 0, binding = kBindingResampleTransfer) uniform samplerBuffer transferTexels;
layout(std430, set = 0, binding = kBindingResampleCounters) buffer Counters {
  uint counters[];
};
layout(push_constant) uniform Push {
  ResamplePush push;
};

#include "transfer_function.glsl"
#include "preintegration.glsl"

// [sIn, sOut] of the ray o + s·d in the box (slab test; a zero direction component tests the
// origin), false when it misses or lies behind s = 0.
bool rayBox(vec3 o, vec3 d, vec3 lo, vec3 hi, out float sIn, out float sOut) {
  sIn = 0.0;
  sOut = 3.4e38;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    float t0 = (lo[a] - o[a]) / d[a], t1 = (hi[a] - o[a]) / d[a];
    sIn = max(sIn, min(t0, t1));
    sOut = min(sOut, max(t0, t1));
  }
  return sIn <= sOut;
}

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.camera.size.x || pixel.y >= push.camera.size.y) return;
  vec3 o, d;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, o, d);
  vec3 n = vec3(textureSize(volume, 0));
  vec3 texScale = (n - 1.0) / ((push.boxHi.xyz - push.boxLo.xyz) * n);
  vec3 texOffset = 0.5 / n - push.boxLo.xyz * texScale;
  vec4 accumulated = vec4(0.0);
  float sIn, sOut;
  uint samples = 0u, tested = 0u;
  // Pre-integrated (shaders/preintegration.glsl): the samples inside the model (the mask) are
  // the points of the chain of intervals, from the box's entry on.
  if (rayBox(o, d, push.boxLo.xyz, push.boxHi.xyz, sIn, sOut)) {
    IntervalChain chain = startChain(sIn, false, 0.0);
    float perReferenceStep = push.stepRatio / push.step;
    for (int k = firstSampleIndex(sIn, push.step);; ++k) {
      float s = float(k) * push.step;
      if (s > sOut) break;
      vec3 x = o + s * d;
      vec2 vm = texture(volume, x * texScale + texOffset).rg;
      ++tested;
      bool inside = vm.g >= kResampleMaskThreshold;
      if (kPreintegrated)
        chainPoint(accumulated, chain, s, inside, vm.r, push.step, perReferenceStep,
                   push.transferPointCount);
      if (!inside) continue;
      if (!kPreintegrated)
        compositeSample(accumulated, transferLookup(vm.r, push.transferPointCount),
                        push.stepRatio);
      ++samples;
      if (rayTerminated(accumulated)) break;
    }
    if (kPreintegrated && !rayTerminated(accumulated))
      chainExit(accumulated, chain, sOut, false, 0.0, push.step, perReferenceStep,
                push.transferPointCount);
  }
  accumulatedOut[pixel.y * push.camera.size.x + pixel.x] = accumulated;
  if (tested > 0u) {
    atomicAdd(counters[kResampleCounterSamples], samples);
    atomicAdd(counters[kResampleCounterTested], tested);
    if (samples > 0u) atomicAdd(counters[kResampleCounterRaysHit], 1u);
  }
}
