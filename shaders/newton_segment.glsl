// Newton per sample along one ray segment (float): the integration of the `direct` mode
// (shaders/direct.comp) and of the `proxy` mode's fallback segments (shaders/proxy.comp). The
// float twin of the per-segment loop of ReferenceRenderer::renderRay
// (runtime/reference_renderer.cpp). Needs newton.glsl, grid_field.glsl, integral.glsl and
// transfer_function.glsl (with the including shader's `transferPoints`).
#ifndef XIRAY_NEWTON_SEGMENT_GLSL
#define XIRAY_NEWTON_SEGMENT_GLSL

// Integrates the samples s_k = k·Δ in [sIn, sOut) of element e's segment of the ray o + s·d
// into `accumulated`: Newton from the previous ξ plus the predictor (options `given`,
// kGuessGiven), retried from the best of the seed grid; a sample that still fails is skipped
// and counted in `failures`, composited ones in `samples`.
void integrateSegmentNewton(uint e, vec3 o, vec3 d, vec3 xiIn, float sIn, float sOut,
                            float step, float stepRatio, uint transferPointCount,
                            GpuNewtonOptions given, inout vec4 accumulated,
                            inout uint samples, inout uint failures) {
  GpuNewtonOptions seeded = given;
  seeded.initialGuess = kGuessBestOfGrid;
  vec3 xi = xiIn;
  vec3 xPrev = o + sIn * d;
  for (int k = firstSampleIndex(sIn, step);; ++k) {
    float s = float(k) * step;
    if (s >= sOut) break;
    vec3 x = o + s * d;
    InverseResult r = inverseMap(e, x, given, predictXi(e, xi, x - xPrev));
    if (r.status != kStatusInside) r = inverseMap(e, x, seeded, xi);
    if (r.status != kStatusInside) {
      ++failures;
      continue;
    }
    xi = r.xi;
    xPrev = x;
    float value;
    if (!fieldValue(e, xi, value)) continue;
    compositeSample(accumulated, transferLookup(value, transferPointCount), stepRatio);
    ++samples;
    if (rayTerminated(accumulated)) break;
  }
}

#endif
