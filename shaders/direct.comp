#version 450
// The `direct` mode's layer consumer (shaders/shared/direct.h): entries wait in the pixel
// state; at the matching exit the segment is integrated with Newton per sample, as
// runtime/reference_renderer.cpp does in double: in float, or with XIRAY_DOUBLE in double
// (element buffers, face refinement, sample positions, Newton and the field; the entry waits
// in the pixel state in float and only seeds Newton).
// With XIRAY_SEGMENT_LIST this compiles instead the list kernel of the segment work list
// (shaders/shared/segment_list.h): one lane per segment of the layer's list, the same
// refinement; the walk stops at a sample whose first Newton fails and the segment goes to the
// retry list, which the same file compiled with XIRAY_SEGMENT_LIST and XIRAY_DIRECT_RETRY walks
// on with the retry from the best of the seed grid in a second dispatch, so the retry code is
// not carried by every lane.
#extension GL_GOOGLE_include_directive : require
#include "element_buffers.glsl"
#include "shared/direct.h"
#include "newton.glsl"
#include "grid_field.glsl"
#include "camera.glsl"
#include "face_hit.glsl"
#include "integral.glsl"

#ifdef XIRAY_SEGMENT_LIST
#include "shared/segment_list.h"
layout(local_size_x = kSegmentWorkgroupSize) in;
#else
layout(local_size_x = kPeelWorkgroupSize, local_size_y = kPeelWorkgroupSize) in;
#endif

layout(set = 0, binding = kBindingLayerIds, rg32ui) uniform uimage2D layerIds;
layout(set = 0, binding = kBindingLayerXiS, rgba32f) uniform readonly image2D layerXiS;
layout(std430, set = 0, binding = kBindingDirectState) buffer States {
  DirectPixelState states[];
};
layout(set = 0, binding = kBindingTransferFunction) uniform samplerBuffer transferTexels;
layout(std430, set = 0, binding = kBindingDirectCounters) buffer Counters {
  uint counters[];
};
layout(push_constant) uniform Push {
  DirectPush push;
};

#ifdef XIRAY_SEGMENT_LIST
#include "segment_list.glsl"
#endif

#include "transfer_function.glsl"
#include "preintegration.glsl"
#include "pending_entry.glsl"
#include "newton_segment.glsl"

// Walks element e's segment of the ray o + s·d from `walk` to sOut
// (shaders/newton_segment.glsl, shared with the proxy mode's fallback), with or without
// `retry`; returns whether it is done (walkSegmentNewton).
// Samples that Newton places outside the element count as kDirectCounterOutside, not as
// failures: with the inflated exterior surface (runtime/depth_peeling.h) a segment may begin
// before the element, end after it or run through a gap outside it.
bool walkSegment(uint e, VEC3 o, VEC3 d, inout NewtonWalk walk, REAL sOut, bool retry,
                 bool exitDefined, float vOut, inout vec4 accumulated) {
  uint samples = 0u, failures = 0u, outside = 0u, iterations = 0u;
  GpuNewtonOptions given =
      walkNewtonOptions(push.maxIterations, push.residualTolerance, push.xiSlack);
  bool done = walkSegmentNewton(e, o, d, walk, sOut, REAL(push.step), push.stepRatio,
                                push.transferPointCount, given, retry, exitDefined, vOut,
                                accumulated, samples, failures, outside, iterations);
  atomicAdd(counters[kCounterSamples], samples);
  atomicAdd(counters[kCounterFailures], failures);
  atomicAdd(counters[kDirectCounterOutside], outside);
  atomicAdd(counters[kCounterNewtonIterations], iterations);
  if (walk.cutShort) atomicAdd(counters[kCounterWalksCutShort], 1u);
  return done;
}

#ifdef XIRAY_SEGMENT_LIST


#ifdef XIRAY_DIRECT_RETRY

// The retry pass: one lane per item of the retry list (the list kernel's fallback list),
// walking on with the retry from where the list kernel stopped.
void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= lists.fallbackCount) return;
  SegmentItem item = items[fallbacks[n]];
  uint p = item.ids.x, e = item.ids.y;
  uvec2 pixel = segmentPixel(p, push.camera.size.x);
  vec3 of, df;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, of, df);
  NewtonWalk walk;
  walk.k = floatBitsToInt(item.xiSOut.x);
  walk.xi = VEC3(item.xiSIn.xyz);
  walk.sPrev = REAL(item.xiSIn.w);
  walk.chain = startChain(walk.sPrev, (item.ids.w & kSegmentChainOpen) != 0u, item.xiSOut.y);
  walk.cutShort = false;
  vec4 accumulated = states[p].accumulated;
  walkSegment(e, VEC3(of), VEC3(df), walk, REAL(item.xiSOut.w), true,
              (item.ids.w & kSegmentExitValue) != 0u, item.xiSOut.z, accumulated);
  finishSegment(p, pixel, accumulated);
}

#else

void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= lists.segmentCount) return;
  SegmentItem item = items[n];
  uint p = item.ids.x, e = item.ids.y;
  uvec2 pixel = segmentPixel(p, push.camera.size.x);
  vec3 of, df;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, of, df);
  VEC3 o = VEC3(of), d = VEC3(df);
  VEC3 xiIn = VEC3(item.xiSIn.xyz), xiOut = VEC3(item.xiSOut.xyz);
  REAL sIn = REAL(item.xiSIn.w), sOut = REAL(item.xiSOut.w);
  // As the per-pixel consumer below: a hit on the inflated exterior surface stays
  // conservative unless the exact crossing is found. A conflict (kSegmentConflict) holds the
  // pending entry, of the element in the pixel state, and a new entry of element e: both are
  // refined here to apply the per-pixel consumer's rule, and the one it keeps stays pending,
  // unrefined as the collect pass stored it.
  bool conflict = (item.ids.w & kSegmentConflict) != 0u;
  uint eIn = conflict ? conflictPending(p, item).x - 1u : e;
  uint faceIn = item.ids.z & 7u, faceOut = (item.ids.z >> kSegmentFaceOutShift) & 7u;
  bool confirmedIn = refinePeeledHit(eIn, faceIn, (item.ids.w & kSegmentEntryBoundary) != 0u,
                                     true, o, d, xiIn, sIn);
  bool confirmedOut = refinePeeledHit(e, faceOut, (item.ids.w & kSegmentExitBoundary) != 0u,
                                      conflict, o, d, xiOut, sOut);
  if (conflict) {
    if (conflictReplaces(confirmedIn, confirmedOut)) {
      keepConflictEntry(p, item);
    }
    return;
  }
  // The per-pixel consumer keeps the refined entry in float (DirectPixelState). Without the
  // retry: at a sample whose Newton from the predicted guess fails, the item takes the walk
  // (ξ, s of the last point placed; the sample's index; s_out) to the retry list, whose pass
  // (XIRAY_DIRECT_RETRY) goes on from there.
  // Pre-integrated, the walk's chain (its open flag and the value at sPrev) and the exit's value
  // go along in the item's free slots and flags.
  vec4 accumulated = states[p].accumulated;
  VEC3 xiEntry = VEC3(vec3(xiIn));
  float vIn, vOut;
  bool entryDefined = segmentEndValue(e, xiEntry, confirmedIn, vIn);
  bool exitDefined = segmentEndValue(e, xiOut, confirmedOut, vOut);
  NewtonWalk walk = startNewtonWalk(xiEntry, REAL(float(sIn)), REAL(push.step), entryDefined, vIn);
  bool done = walkSegment(e, o, d, walk, sOut, false, exitDefined, vOut, accumulated);
  if (!done) {
    items[n].xiSIn = vec4(vec3(walk.xi), float(walk.sPrev));
    items[n].xiSOut = vec4(intBitsToFloat(walk.k), walk.chain.value, vOut, float(sOut));
    items[n].ids.w =
        (walk.chain.open ? kSegmentChainOpen : 0u) | (exitDefined ? kSegmentExitValue : 0u);
    uint f = atomicAdd(lists.fallbackCount, 1u);
    atomicMax(lists.fallbackDispatch.x, f / kSegmentWorkgroupSize + 1u);
    fallbacks[f] = n;
    atomicAdd(counters[kDirectCounterRetrySegments], 1u);
  }
  finishSegment(p, pixel, accumulated);
}

#endif

#else

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= push.camera.size.x || pixel.y >= push.camera.size.y) return;
  uvec2 ids = imageLoad(layerIds, ivec2(pixel)).xy;
  if (ids.x == 0u) return;
  uint p = pixel.y * push.camera.size.x + pixel.x;
  DirectPixelState state = states[p];
  if (state.entry.y != 0u) return;
  uint e = ids.x - 1u, face = ids.y & 7u;
  vec4 xiS = imageLoad(layerXiS, ivec2(pixel));
  vec3 of, df;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, of, df);
  VEC3 o = VEC3(of), d = VEC3(df);
  VEC3 xi = VEC3(xiS.xyz);
  REAL s = REAL(xiS.w);
  bool entry = (ids.y & kPeelEntryBit) != 0u;
  // On the inflated exterior surface (shaders/shared/peel.h kPeelBoundaryBit) the raster s is
  // conservative and stays so unless the exact crossing is found: the samples between it and
  // the true surface fail point location and are skipped, and a ray that only grazes the
  // inflated hull contributes nothing. A hit is confirmed when refined onto the exact face
  // itself (an interior face's too: next to the surface the ray may cross its extension).
  // An unconfirmed entry does not replace a confirmed pending one (entry.z = 1) of its slot:
  // where a ray meets the surface at the rim of an interior face, the hull of the element
  // beside the one it enters gives an entry/exit sliver whose two fragments tie (within ε)
  // with the crossing into the other element and so are peeled exit first.
  bool confirmed = refinePeeledHit(e, face, (ids.y & kPeelBoundaryBit) != 0u, entry, o, d, xi, s);
  // Two entries may wait (shaders/pending_entry.glsl); the rule applies within a slot.
  int exit = entry ? -1 : exitSlot(state.entry, state.entry2, e);
  if (entry) {
    uint slot = entrySlot(state.entry, state.entry2, e);
    uvec4 pending = slotEntry(state, slot);
    uvec4 fresh = uvec4(e + 1u, 0u, confirmed ? 1u : 0u, 0u);
    if (secondEntryWaits(state.entry, state.entry2, e))
      addSecondEntry(state, fresh, vec4(vec3(xi), float(s)));
    else if (confirmed || pending.x == 0u || pending.z == 0u)
      setSlot(state, slot, fresh, vec4(vec3(xi), float(s)));
  } else if (exit >= 0) {
    uvec4 pending = slotEntry(state, uint(exit));
    vec4 pendingXiS = slotXiS(state, uint(exit));
    VEC3 xiEntry = VEC3(pendingXiS.xyz);
    float vIn, vOut;
    bool entryDefined = segmentEndValue(e, xiEntry, pending.z != 0u, vIn);
    bool exitDefined = segmentEndValue(e, xi, confirmed, vOut);
    NewtonWalk walk = startNewtonWalk(xiEntry, REAL(pendingXiS.w), REAL(push.step),
                                      entryDefined, vIn);
    walkSegment(e, o, d, walk, s, true, exitDefined, vOut, state.accumulated);
    clearSlot(state, uint(exit));
    if (rayTerminated(state.accumulated)) {
      state.entry.y = 1u;
      imageStore(layerIds, ivec2(pixel), uvec4(0u));  // opaque: end the peeling here
    }
  }
  if (state.entry.y == 0u) atomicAdd(counters[kCounterActive], 1u);
  states[p] = state;
}

#endif
