// Newton per sample along one ray segment (REAL: float, or double with XIRAY_DOUBLE): the
// integration of the `direct` mode
// (shaders/direct.comp) and of the `proxy` mode's fallback segments (shaders/proxy.comp). The
// float twin of the per-segment loop of ReferenceRenderer::renderRay
// (runtime/reference_renderer.cpp). Needs newton.glsl, grid_field.glsl, integral.glsl and
// transfer_function.glsl (with the including shader's `transferTexels`).
#ifndef XIRAY_NEWTON_SEGMENT_GLSL
#define XIRAY_NEWTON_SEGMENT_GLSL

// Integrates the samples s_k = k·Δ in [sIn, sOut) of element e's segment of the ray o + s·d
// into `accumulated`: Newton from the previous ξ plus the predictor (options `given`,
// kGuessGiven), retried from the best of the seed grid; a sample that still fails is skipped
// and counted in `outside` when the retry ended outside the element (kStatusOutside: the
// sample lies beyond the element's faces, as between an inflated raster hull and the element,
// runtime/depth_peeling.h), else in `failures`; composited ones in `samples`, Newton iterations
// in `iterations`.
void integrateSegmentNewtonSplit(uint e, VEC3 o, VEC3 d, VEC3 xiIn, REAL sIn, REAL sOut,
                                 REAL step, float stepRatio, uint transferPointCount,
                                 GpuNewtonOptions given, inout vec4 accumulated,
                                 inout uint samples, inout uint failures, inout uint outside,
                                 inout uint iterations) {
  GpuNewtonOptions seeded = given;
  seeded.initialGuess = kGuessBestOfGrid;
  VEC3 xi = xiIn;
  VEC3 xPrev = o + sIn * d;
  GpuElement el = elements[e];
  for (int k = firstSampleIndex(sIn, step);; ++k) {
    REAL s = REAL(k) * step;
    if (s >= sOut) break;
    VEC3 x = o + s * d;
    InverseResult r = inverseMap(e, x, given, predictXi(e, xi, x - xPrev));
    iterations += uint(r.iterations);
    if (r.status != kStatusInside) {
      r = inverseMap(e, x, seeded, xi);
      iterations += uint(r.iterations);
    }
    if (r.status != kStatusInside) {
      if (r.status == kStatusOutside)
        ++outside;
      else
        ++failures;
      continue;
    }
    xi = r.xi;
    xPrev = x;
    REAL value;
    if (!fieldValueOf(e, el, xi, value)) continue;
    compositeSample(accumulated, transferLookup(float(value), transferPointCount), stepRatio);
    ++samples;
    if (rayTerminated(accumulated)) break;
  }
}

// integrateSegmentNewtonSplit counting every skipped sample in `failures`.
void integrateSegmentNewton(uint e, VEC3 o, VEC3 d, VEC3 xiIn, REAL sIn, REAL sOut,
                            REAL step, float stepRatio, uint transferPointCount,
                            GpuNewtonOptions given, inout vec4 accumulated,
                            inout uint samples, inout uint failures, inout uint iterations) {
  uint outside = 0u;
  integrateSegmentNewtonSplit(e, o, d, xiIn, sIn, sOut, step, stepRatio, transferPointCount,
                              given, accumulated, samples, failures, outside, iterations);
  failures += outside;
}

#endif
