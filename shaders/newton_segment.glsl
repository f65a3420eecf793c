// Newton per sample along one ray segment (REAL: float, or double with XIRAY_DOUBLE): the
// integration of the `direct` mode
// (shaders/direct.comp) and of the `proxy` mode's fallback segments (shaders/proxy.comp). The
// float twin of integrateSegmentReference (runtime/reference_renderer.h), compared with it in
// tests/runtime/test_gpu_differential_segment.cpp; lavapipe's loop limit bounds its walks
// (docs/design.md "Limits of the GPU runtime"). Needs newton.glsl, grid_field.glsl,
// integral.glsl, transfer_function.glsl and preintegration.glsl (with the including shader's
// `transferTexels`).
#ifndef XIRAY_NEWTON_SEGMENT_GLSL
#define XIRAY_NEWTON_SEGMENT_GLSL

// Where a segment's walk stands: the next sample s_k = k·Δ, and ξ at the last point placed,
// at s = sPrev (the entry, then the last sample Newton placed inside the element). Newton at
// the next sample starts from ξ plus the predictor for the step from o + sPrev·d.
// Pre-integrated (kPreintegrated, shaders/preintegration.glsl): `chain`, the chain of
// intervals from point to point (IntervalChain, as integrateSegmentReference's). Where the walk
// stops for the retry pass nothing was skipped since the last point placed, so that chain.s =
// sPrev, and the pass takes the chain from (open, value) alone.
// cutShort: the walk's loop was left by none of its exits (lavapipe's loop limit,
// docs/design.md "Limits of the GPU runtime"): its later samples are missing.
struct NewtonWalk {
  int k;
  VEC3 xi;
  REAL sPrev;
  IntervalChain chain;
  bool cutShort;
};

// The options `given` of a walk (kGuessGiven, no polishing): the direct mode's and the proxy
// mode's fallback, from their push constants.
GpuNewtonOptions walkNewtonOptions(uint maxIterations, float residualTolerance, float xiSlack) {
  GpuNewtonOptions given;
  given.initialGuess = kGuessGiven;
  given.maxIterations = maxIterations;
  given.polishIterations = 0u;
  given.residualTolerance = residualTolerance;
  given.xiSlack = xiSlack;
  return given;
}

// The field at a segment's end ξ of element e for pre-integration: false where the end is not
// `confirmed` on the element (refinePeeledHit), the field is undefined there, or the kernel
// samples (kIntegrationSampled, where nothing is evaluated).
bool segmentEndValue(uint e, VEC3 xi, bool confirmed, out float value) {
  value = 0.0;
  if (!kPreintegrated || !confirmed) return false;
  REAL v;
  GpuElement el = elements[e];
  bool defined = fieldValueOf(e, el, xi, v);
  value = float(v);
  return defined;
}

// The walk of a segment entered at (ξ_in, s_in), the field there vIn where `entryDefined`
// (segmentEndValue).
NewtonWalk startNewtonWalk(VEC3 xiIn, REAL sIn, REAL step, bool entryDefined, float vIn) {
  NewtonWalk walk;
  walk.k = firstSampleIndex(sIn, step);
  walk.xi = xiIn;
  walk.sPrev = sIn;
  walk.chain = startChain(sIn, entryDefined, vIn);
  walk.cutShort = false;
  return walk;
}

// Integrates the samples s_k = k·Δ in [s_walk, sOut) of element e's segment of the ray o + s·d
// into `accumulated`: Newton from the previous ξ plus the predictor (options `given`,
// kGuessGiven). With `retry` a sample where that fails is retried from the best of the seed
// grid; a sample that still fails is skipped and counted in `outside` when the retry ended
// outside the element (kStatusOutside: the sample lies beyond the element's faces, as between
// an inflated raster hull and the element, runtime/depth_peeling.h), else in `failures`.
// Without `retry` (a literal: the retry code is not compiled into such a caller) the walk stops
// at that sample and returns false, `walk` standing at it, for a second pass to go on with
// `retry` (shaders/direct.comp XIRAY_DIRECT_RETRY); true once sOut or opacity is reached.
// Composited samples count in `samples`, Newton iterations in `iterations`.
// Pre-integrated, the walk composites the chain's intervals (chainPoint) and, at sOut, the last
// one to the exit, of value vOut where `exitDefined` (segmentEndValue), else half a step.
bool walkSegmentNewton(uint e, VEC3 o, VEC3 d, inout NewtonWalk walk, REAL sOut, REAL step,
                       float stepRatio, uint transferPointCount, GpuNewtonOptions given,
                       bool retry, bool exitDefined, float vOut, inout vec4 accumulated,
                       inout uint samples, inout uint failures, inout uint outside,
                       inout uint iterations) {
  GpuNewtonOptions seeded = given;
  seeded.initialGuess = kGuessBestOfGrid;
  GpuElement el = elements[e];
  float perReferenceStep = stepRatio / float(step);
  bool exited = false, atExit = false;
  for (;; ++walk.k) {
    REAL s = REAL(walk.k) * step;
    atExit = s >= sOut;
    exited = atExit;
    if (exited) break;
    VEC3 x = o + s * d;
    InverseResult r = inverseMap(e, x, given, predictXi(e, walk.xi, x - (o + walk.sPrev * d)));
    iterations += uint(r.iterations);
    if (r.status != kStatusInside) {
      if (!retry) return false;
      r = inverseMap(e, x, seeded, walk.xi);
      iterations += uint(r.iterations);
    }
    bool inside = r.status == kStatusInside;
    if (!inside) {
      if (r.status == kStatusOutside)
        ++outside;
      else
        ++failures;
    } else {
      walk.xi = r.xi;
      walk.sPrev = s;
    }
    REAL value;
    bool defined = fieldValueOf(e, el, walk.xi, value) && inside;
    if (kPreintegrated)
      chainPoint(accumulated, walk.chain, s, defined, float(value), step, perReferenceStep,
                 transferPointCount);
    else if (defined)
      compositeSample(accumulated, transferLookup(float(value), transferPointCount), stepRatio);
    if (defined) ++samples;
    exited = rayTerminated(accumulated);
    if (exited) break;
  }
  if (kPreintegrated && atExit)
    chainExit(accumulated, walk.chain, sOut, exitDefined, vOut, step, perReferenceStep,
              transferPointCount);
  walk.cutShort = walk.cutShort || !exited;
  return true;
}

// The whole segment [sIn, sOut) entered at ξ_in and left at ξ_out, with retries
// (walkSegmentNewton), its ends' field values where they are confirmed on the element
// (segmentEndValue), counting every skipped sample in `failures`; returns whether the walk was
// cut short (NewtonWalk::cutShort).
bool integrateSegmentNewton(uint e, VEC3 o, VEC3 d, VEC3 xiIn, REAL sIn, bool confirmedIn,
                            VEC3 xiOut, REAL sOut, bool confirmedOut, REAL step,
                            float stepRatio, uint transferPointCount, GpuNewtonOptions given,
                            inout vec4 accumulated, inout uint samples, inout uint failures,
                            inout uint iterations) {
  uint outside = 0u;
  float vIn, vOut;
  bool entryDefined = segmentEndValue(e, xiIn, confirmedIn, vIn);
  bool exitDefined = segmentEndValue(e, xiOut, confirmedOut, vOut);
  NewtonWalk walk = startNewtonWalk(xiIn, sIn, step, entryDefined, vIn);
  walkSegmentNewton(e, o, d, walk, sOut, step, stepRatio, transferPointCount, given, true,
                    exitDefined, vOut, accumulated, samples, failures, outside, iterations);
  failures += outside;
  return walk.cutShort;
}

#endif
