#version 450
// The `proxy` mode's layer consumer (shaders/shared/proxy.h; docs/design.md §7 "Runtime lookup"):
// entries wait in the pixel state; at the matching exit the segment (face_in, (u,v)_in) →
// (face_out, (u,v)_out) looks up its deviation curve once (shaders/proxy.glsl) and every
// sample takes ξ(t) = b(t) + δ(t) with the element's baseline b, t = (s − s_in)/(s_out − s_in); no Newton
// runs except on fallback segments, which take the direct mode's Newton per sample
// (shaders/newton_segment.glsl). The C++ side is runtime/gpu_proxy.cpp.
//
// With XIRAY_SEGMENT_LIST this compiles instead the list kernel of the segment work list
// (shaders/shared/segment_list.h): one lane per segment of the layer's list; fallback segments
// go to the fallback list, which the same file compiled with XIRAY_SEGMENT_LIST and
// XIRAY_PROXY_FALLBACK integrates by Newton in a second dispatch.
//
// With XIRAY_PROXY_LOOKUP_TEST this compiles instead the lookup kernel of
// tests/runtime/test_vulkan_proxy.cpp: one ProxyLookupItem in, one ProxyLookupResult out.
#extension GL_GOOGLE_include_directive : require

#ifdef XIRAY_PROXY_LOOKUP_TEST

#include "proxy.glsl"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = kBindingProxyLookupItems) readonly buffer Items {
  ProxyLookupItem items[];
};
layout(std430, set = 0, binding = kBindingProxyLookupResults) writeonly buffer Results {
  ProxyLookupResult results[];
};
layout(push_constant) uniform Push {
  ProxyPush push;
};

void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= uint(items.length())) return;
  ProxyLookupItem item = items[n];
  ProxyCurve curve = lookupProxyCurve(item.ids.x, int(item.ids.y), item.uv.xy, int(item.ids.z),
                                      item.uv.zw, int(push.facePoints),
                                      int(push.controlPoints), item.ids.w);
  ProxySegmentBaseline baseline =
      proxySegmentBaseline(item.ids.x, int(item.xOut.w), item.xIn.w, int(push.baselineDegree),
                           int(push.baselineSpline), item.xiIn.xyz, item.xiOut.xyz, item.xIn.xyz,
                           item.xOut.xyz);
  ProxyLookupResult result;
  result.info = vec4(float(curve.kind), curve.validWeight, 0.0, 0.0);
  ProxyStations stations =
      proxyStations(curve, baseline, int(item.xiIn.w), item.xIn.xyz, item.xOut.xyz);
  for (int i = 0; i < 4; ++i) {
    vec3 x = item.xIn.xyz + item.t[i] * (item.xOut.xyz - item.xIn.xyz);
    bool fallback = curve.kind == kProxyFallback;
    result.xi[i] = fallback ? vec4(0.0) : vec4(proxyXi(curve, baseline, item.t[i], x), 0.0);
    result.stationXi[i] = fallback ? vec4(0.0) : vec4(proxyStationXi(stations, item.t[i]), 0.0);
  }
  results[n] = result;
}

#else

#include "element_buffers.glsl"
#include "shared/proxy.h"
#include "newton.glsl"
#include "grid_field.glsl"
#include "camera.glsl"
#include "face_hit.glsl"
#include "integral.glsl"
#include "proxy.glsl"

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
  ProxyPush push;
};

#ifdef XIRAY_SEGMENT_LIST
#include "segment_list.glsl"
#endif

#include "transfer_function.glsl"
#include "preintegration.glsl"
#include "pending_entry.glsl"

#if !defined(XIRAY_SEGMENT_LIST) || defined(XIRAY_PROXY_FALLBACK)
#include "newton_segment.glsl"

// A fallback segment: the direct mode's float Newton per sample (shaders/newton_segment.glsl).
// Its ends' field values count where they are confirmed on the element (segmentEndValue).
void integrateFallback(uint e, vec3 o, vec3 d, vec3 xiIn, float sIn, bool confirmedIn,
                       vec3 xiOut, float sOut, bool confirmedOut, inout vec4 accumulated) {
  uint samples = 0u, failures = 0u, iterations = 0u;
  GpuNewtonOptions given =
      walkNewtonOptions(push.maxIterations, push.residualTolerance, push.xiSlack);
  bool cutShort = integrateSegmentNewton(e, o, d, xiIn, sIn, confirmedIn, xiOut, sOut,
                                         confirmedOut, push.step, push.stepRatio,
                                         push.transferPointCount, given, accumulated, samples,
                                         failures, iterations);
  atomicAdd(counters[kCounterFallbackSegments], 1u);
  atomicAdd(counters[kCounterNewtonIterations], iterations);
  atomicAdd(counters[kCounterSamples], samples);
  atomicAdd(counters[kCounterFailures], failures);
  if (cutShort) atomicAdd(counters[kCounterWalksCutShort], 1u);
}
#endif

#ifndef XIRAY_PROXY_FALLBACK
// The face parameters (u, v) of a point ξ on face `face` (docs/design.md §2).
vec2 faceUv(uint face, vec3 xi) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  return vec2(xi[ua], xi[va]);
}

// One sample at ξ of element e (header el): skipped outside the element (beyond the table's
// tolerance), as the direct mode's point location skips it, and where the element has no
// field. With the inflated peeling (runtime/depth_peeling.h) a segment's confirmed ends may
// enclose a stretch outside the element: a ray that dips out of it through a concave part of
// the surface by less than the inflation, as a chord across the edge of the heart's cavity,
// gets no fragments there. True when the ray is terminated.
// Pre-integrated (shaders/preintegration.glsl), the sample is a point of the segment's chain
// of intervals (IntervalChain; skipped outside the element or without a field).
bool integrateSample(uint e, GpuElement el, vec3 xi, float s, inout IntervalChain chain,
                     inout vec4 accumulated, inout uint samples) {
  bool inside = !(any(lessThan(xi, vec3(-kTableXiSlack))) ||
                  any(greaterThan(xi, vec3(1.0 + kTableXiSlack))));
  float value;
  bool defined = fieldValueOf(e, el, xi, value) && inside;
  if (kPreintegrated)
    chainPoint(accumulated, chain, s, defined, value, push.step, push.stepRatio / push.step,
               push.transferPointCount);
  else if (defined)
    compositeSample(accumulated, transferLookup(value, push.transferPointCount), push.stepRatio);
  if (!defined) return false;
  ++samples;
  return rayTerminated(accumulated);
}

// The samples of a segment from s_in to s_out on its stations' Hermite interpolant
// (proxyStationXi), interval by interval: each interval's two stations are selected once
// (constant indices, see shaders/proxy.glsl), so a sample costs a cubic in τ, not a select
// over every station. A sample takes the interval catmullRomSegment gives it, as
// proxyStationXi does, and the same weights (proxyHermiteWeights, as proxyHermiteStencil).
void integrateStations(ProxyStations st, uint e, GpuElement el, float sIn, float sOut,
                       inout IntervalChain chain, inout vec4 accumulated, inout uint samples) {
  float span = sOut - sIn, intervals = float(st.count - 1), h = 1.0 / intervals;
  int k = firstSampleIndex(sIn, push.step);
  bool done = false;
  for (int j = 0; j < kProxyMaxStations - 1; ++j) {
    if (done || j >= st.count - 1) break;
    vec3 p0 = st.xi[0], m0 = st.tangent[0], p1 = st.xi[1], m1 = st.tangent[1];
    for (int i = 1; i < kProxyMaxStations - 1; ++i)
      if (i == j) {
        p0 = st.xi[i];
        m0 = st.tangent[i];
        p1 = st.xi[i + 1];
        m1 = st.tangent[i + 1];
      }
    bool lastInterval = j == st.count - 2;
    for (;; ++k) {
      float s = float(k) * push.step;
      if (s >= sOut) {
        done = true;
        break;
      }
      float t = span > 0.0 ? (s - sIn) / span : 0.0;
      float g = clamp(t, 0.0, 1.0) * intervals;
      if (!lastInterval && g >= float(j + 1)) break;  // the next interval's
      float w0, w1, w2, w3;
      proxyHermiteWeights(g - float(j), h, w0, w1, w2, w3);
      vec3 xi = w0 * p0 + w1 * m0 + w2 * p1 + w3 * m1;
      if (integrateSample(e, el, xi, s, chain, accumulated, samples)) {
        done = true;
        break;
      }
    }
  }
}

// Element e's segment along `curve` (not a fallback) from (ξ_in, s_in) to (ξ_out, s_out) of the
// ray o + s·d. The baseline is set up from the ray's points o + s·d at s_in and s_out, so that
// x(t) = o + s·d at every sample.
void integrateCurve(ProxyCurve curve, uint e, vec3 o, vec3 d, vec3 xiIn, float sIn, vec3 xiOut,
                    float sOut, inout vec4 accumulated) {
  uint samples = 0u;
  float span = sOut - sIn;
  ProxySegmentBaseline baseline =
      proxySegmentBaseline(e, int(elementCoordinateSystem(e)), float(elementScalars[e].x),
                           int(push.baselineDegree), int(push.baselineSpline), xiIn, xiOut,
                           o + sIn * d, o + sOut * d);
  GpuElement el = elements[e];
  // Pre-integrated, the chain starts at the entry and ends at the exit (both confirmed).
  float vIn = 0.0;
  IntervalChain chain = startChain(sIn, kPreintegrated && fieldValueOf(e, el, xiIn, vIn), vIn);
  // The element's stations (ProxyTable::stations): 0 = ξ(t) = b(t) + δ(t) at every sample, else
  // once per station and the Hermite interpolant through them per sample (shaders/proxy.glsl
  // proxyStations). Only the forms the table holds are compiled (kTableStationForms).
  int stationCount = proxyStationCount(e);
  bool useStations = kTableHasStations && (!kTableHasExact || stationCount > 0);
  if (useStations) {
    ProxyStations stations =
        proxyStations(curve, baseline, stationCount, o + sIn * d, o + sOut * d);
    integrateStations(stations, e, el, sIn, sOut, chain, accumulated, samples);
  } else if (kTableHasExact) {
    for (int k = firstSampleIndex(sIn, push.step);; ++k) {
      float s = float(k) * push.step;
      if (s >= sOut) break;
      float t = span > 0.0 ? (s - sIn) / span : 0.0;
      if (integrateSample(e, el, proxyXi(curve, baseline, t, o + s * d), s, chain, accumulated,
                          samples))
        break;
    }
  }
  float vOut = 0.0;
  if (kPreintegrated && !rayTerminated(accumulated)) {
    bool exitKnown = fieldValueOf(e, el, xiOut, vOut);
    chainExit(accumulated, chain, sOut, exitKnown, vOut, push.step, push.stepRatio / push.step,
              push.transferPointCount);
  }
  atomicAdd(counters[kCounterSamples], samples);
}

// The segment's curve (shaders/proxy.glsl lookupProxyCurve).
ProxyCurve segmentCurve(uint e, uint faceIn, vec3 xiIn, uint faceOut, vec3 xiOut) {
  return lookupProxyCurve(e, int(faceIn), faceUv(faceIn, xiIn), int(faceOut),
                          faceUv(faceOut, xiOut), int(push.facePoints), int(push.controlPoints),
                          push.lookupMode);
}
#endif

#ifdef XIRAY_SEGMENT_LIST


#ifdef XIRAY_PROXY_FALLBACK

void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= lists.fallbackCount) return;
  SegmentItem item = items[fallbacks[n]];  // ends refined by the list kernel
  uint p = item.ids.x, e = item.ids.y;
  uvec2 pixel = segmentPixel(p, push.camera.size.x);
  vec3 o, d;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, o, d);
  vec4 accumulated = states[p].accumulated;
  integrateFallback(e, o, d, item.xiSIn.xyz, item.xiSIn.w, (item.ids.w & kSegmentChainOpen) != 0u,
                    item.xiSOut.xyz, item.xiSOut.w, (item.ids.w & kSegmentExitValue) != 0u,
                    accumulated);
  finishSegment(p, pixel, accumulated);
}

#else

void main() {
  uint n = gl_GlobalInvocationID.x;
  if (n >= lists.segmentCount) return;
  SegmentItem item = items[n];
  uint p = item.ids.x, e = item.ids.y;
  uint faceIn = item.ids.z & 7u, faceOut = (item.ids.z >> kSegmentFaceOutShift) & 7u;
  uvec2 pixel = segmentPixel(p, push.camera.size.x);
  vec3 o, d;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, o, d);
  vec3 xiIn = item.xiSIn.xyz, xiOut = item.xiSOut.xyz;
  float sIn = item.xiSIn.w, sOut = item.xiSOut.w;
  // A conflict (kSegmentConflict): the pending entry, of the element in the pixel state, and
  // a new entry of element e, refined as the ends to keep the one the per-pixel consumer keeps
  // (shaders/direct.comp), unrefined.
  bool conflict = (item.ids.w & kSegmentConflict) != 0u;
  uint eIn = conflict ? conflictPending(p, item).x - 1u : e;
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
  atomicAdd(counters[kCounterSegments], 1u);
  // An unconfirmed end (shaders/face_hit.glsl refinePeeledHit: on the inflated exterior
  // surface, or an interior face's extension next to it) is not on the element, and the
  // curve of such a segment would be wrong there: the Newton fallback, whose point location
  // skips the samples outside the element, takes it.
  ProxyCurve curve = segmentCurve(e, faceIn, xiIn, faceOut, xiOut);
  if (curve.kind == kProxyFallback || !confirmedIn || !confirmedOut) {
    items[n].xiSIn = vec4(xiIn, sIn);
    items[n].xiSOut = vec4(xiOut, sOut);
    // The fallback pass evaluates the confirmed ends (kSegmentChainOpen: the entry,
    // kSegmentExitValue: the exit).
    items[n].ids.w = (confirmedIn ? kSegmentChainOpen : 0u) | (confirmedOut ? kSegmentExitValue : 0u);
    uint f = atomicAdd(lists.fallbackCount, 1u);
    atomicMax(lists.fallbackDispatch.x, f / kSegmentWorkgroupSize + 1u);
    fallbacks[f] = n;
    return;
  }
  vec4 accumulated = states[p].accumulated;
  integrateCurve(curve, e, o, d, xiIn, sIn, xiOut, sOut, accumulated);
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
  vec3 o, d;
  cameraRayAt(push.camera, float(pixel.x) + 0.5, float(pixel.y) + 0.5, o, d);
  vec3 xi = xiS.xyz;
  float s = xiS.w;
  bool entry = (ids.y & kPeelEntryBit) != 0u;
  // Unconfirmed ends (refinePeeledHit) send the segment to the Newton fallback; an unconfirmed
  // entry does not replace a confirmed pending one (entry.w = 0), as in shaders/direct.comp.
  bool confirmed =
      refinePeeledHit(e, face, (ids.y & kPeelBoundaryBit) != 0u, entry, o, d, xi, s);
  // Two entries may wait (shaders/pending_entry.glsl); the rule applies within a slot.
  int exit = entry ? -1 : exitSlot(state.entry, state.entry2, e);
  if (entry) {
    uint slot = entrySlot(state.entry, state.entry2, e);
    uvec4 pending = slotEntry(state, slot);
    uvec4 fresh = uvec4(e + 1u, 0u, face, confirmed ? 0u : 1u);
    if (secondEntryWaits(state.entry, state.entry2, e))
      addSecondEntry(state, fresh, vec4(xi, s));
    else if (confirmed || pending.x == 0u || pending.w != 0u)
      setSlot(state, slot, fresh, vec4(xi, s));
  } else if (exit >= 0) {
    uvec4 pending = slotEntry(state, uint(exit));
    vec4 pendingXiS = slotXiS(state, uint(exit));
    vec3 xiIn = pendingXiS.xyz;
    float sIn = pendingXiS.w;
    ProxyCurve curve = segmentCurve(e, pending.z, xiIn, face, xi);
    if (curve.kind == kProxyFallback || pending.w != 0u || !confirmed)
      integrateFallback(e, o, d, xiIn, sIn, pending.w == 0u, xi, s, confirmed,
                        state.accumulated);
    else
      integrateCurve(curve, e, o, d, xiIn, sIn, xi, s, state.accumulated);
    atomicAdd(counters[kCounterSegments], 1u);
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

#endif
