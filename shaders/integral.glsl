// The rendering integral (docs/design.md §6): line-parallel twins of correctedOpacity,
// compositeSample, rayTerminated and firstSampleIndex in core/integral.h (colours in float;
// sample positions in REAL: float, or double with XIRAY_DOUBLE). kTerminationOpacity is
// shaders/shared/integral.h's, shared with the C++.
#ifndef XIRAY_INTEGRAL_GLSL
#define XIRAY_INTEGRAL_GLSL

#include "real.glsl"
#include "shared/integral.h"

float correctedOpacity(float alpha, float stepRatio) {
  return 1.0 - pow(1.0 - clamp(alpha, 0.0, 1.0), stepRatio);
}

void compositeSample(inout vec4 accumulated, vec4 sampleRgba, float stepRatio) {
  float alpha = correctedOpacity(sampleRgba.a, stepRatio);
  float weight = (1.0 - accumulated.a) * alpha;
  accumulated.rgb += weight * sampleRgba.rgb;
  accumulated.a += weight;
}

bool rayTerminated(vec4 accumulated) { return accumulated.a >= kTerminationOpacity; }

// Index of the first sample s_k = k·Δ with s_k >= max(sIn, 0).
int firstSampleIndex(REAL sIn, REAL step) {
  if (sIn <= REAL(0)) return 0;
  int k = int(ceil(sIn / step));
  while (k > 0 && REAL(k - 1) * step >= sIn) --k;
  while (REAL(k) * step < sIn) ++k;
  return k;
}

#endif
