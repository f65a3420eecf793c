// Pre-integrated classification (core/preintegration.h): twins of PreintegrationTable::mean
// and compositeInterval, on the table that runtime/peeled_frame.cpp uploadTransferFunction
// packs after the transfer function's points in `transferTexels` (the including shader's
// uniform samplerBuffer): texel 2·count = (lo, cells per unit of v, 0, 0), then the
// kPreintegrationCells cell means, then the kPreintegrationCells + 1 prefix sums. Compared
// with the C++ in tests/runtime/test_gpu_differential.cpp. Colours and the table in float.
// kIntegration is the kernel's classification (specialisation constant kSpecIntegration).
// The chain of intervals (IntervalChain) holds s in REAL (float, or double with XIRAY_DOUBLE).
#ifndef XIRAY_PREINTEGRATION_GLSL
#define XIRAY_PREINTEGRATION_GLSL

#include "real.glsl"
#include "shared/integral.h"
#include "shared/specialization.h"

layout(constant_id = kSpecIntegration) const uint kIntegration = kIntegrationPreintegrated;
const bool kPreintegrated = kIntegration == kIntegrationPreintegrated;

// The mean of (τ, τ·r, τ·g, τ·b) over the values between vFront and vBack (either order).
vec4 preintegrationMean(float vFront, float vBack, uint transferPointCount) {
  int base = int(2u * transferPointCount);
  int cells = int(kPreintegrationCells);
  vec4 header = texelFetch(transferTexels, base);
  float limit = 1e6;
  float ua = clamp((vFront - header.x) * header.y, -limit, float(cells) + limit);
  float ub = clamp((vBack - header.x) * header.y, -limit, float(cells) + limit);
  float u0 = min(ua, ub), u1 = max(ua, ub);
  int i0 = clamp(int(floor(u0)), 0, cells - 1);
  int i1 = clamp(int(floor(u1)), 0, cells - 1);
  vec4 c0 = texelFetch(transferTexels, base + 1 + i0);
  vec4 c1 = texelFetch(transferTexels, base + 1 + i1);
  vec4 p0 = texelFetch(transferTexels, base + 1 + cells + i0 + 1);
  vec4 p1 = texelFetch(transferTexels, base + 1 + cells + i1);
  float f0 = u0 - float(i0), f1 = u1 - float(i1);
  // The part of cell i0 above u0, the whole cells between, the part of cell i1 below u1.
  vec4 spread = ((1.0 - f0) * c0 + (p1 - p0) + f1 * c1) / ((1.0 - f0) + float(i1 - i0 - 1) + f1);
  return i0 == i1 ? c0 : spread;
}

// The interval from a point of value vFront to one of value vBack, lengthRatio = its length /
// Δref, composited front to back into `accumulated`; nothing where either value is NaN.
void compositeInterval(inout vec4 accumulated, float vFront, float vBack, float lengthRatio,
                       uint transferPointCount) {
  if (isnan(vFront) || isnan(vBack)) return;
  vec4 m = preintegrationMean(vFront, vBack, transferPointCount);
  if (!(m.x > 0.0)) return;
  float alpha = 1.0 - exp(-lengthRatio * m.x);
  float weight = (1.0 - accumulated.a) * alpha / m.x;
  accumulated.rgb += weight * m.yzw;
  accumulated.a += (1.0 - accumulated.a) * alpha;
}

// The chain of intervals along a segment (core/preintegration.h IntervalChain): the last point
// placed (s, value) while open, else where the gap began. Twins of chainStep and chainEnd.
struct IntervalChain {
  REAL s;
  float value;
  bool open;
};

IntervalChain startChain(REAL s, bool known, float value) {
  IntervalChain c;
  c.s = s;
  c.value = value;
  c.open = known;
  return c;
}

bool chainStep(inout IntervalChain chain, REAL s, bool placed, float v, REAL halfStep,
               out float front, out float back, out REAL len) {
  bool has;
  if (placed) {
    front = chain.open ? chain.value : v;
    back = v;
    len = chain.open ? s - chain.s : min(halfStep, s - chain.s);
    has = true;
    chain.value = v;
    chain.open = true;
  } else {
    front = chain.value;
    back = chain.value;
    len = min(halfStep, s - chain.s);
    has = chain.open;
    chain.open = false;
  }
  chain.s = s;
  return has;
}

bool chainEnd(IntervalChain chain, REAL sOut, bool exitKnown, float vOut, REAL halfStep,
              out float front, out float back, out REAL len) {
  front = chain.value;
  back = exitKnown ? vOut : chain.value;
  len = max(REAL(0), exitKnown ? sOut - chain.s : min(halfStep, sOut - chain.s));
  return chain.open;
}

// chainStep, composited: the point at s, placed with value v or skipped.
void chainPoint(inout vec4 accumulated, inout IntervalChain chain, REAL s, bool placed, float v,
                REAL step, float perReferenceStep, uint transferPointCount) {
  float front, back;
  REAL len;
  if (chainStep(chain, s, placed, v, REAL(0.5) * step, front, back, len))
    compositeInterval(accumulated, front, back, float(len) * perReferenceStep,
                      transferPointCount);
}

// chainEnd, composited.
void chainExit(inout vec4 accumulated, IntervalChain chain, REAL sOut, bool exitKnown,
               float vOut, REAL step, float perReferenceStep, uint transferPointCount) {
  float front, back;
  REAL len;
  if (chainEnd(chain, sOut, exitKnown, vOut, REAL(0.5) * step, front, back, len))
    compositeInterval(accumulated, front, back, float(len) * perReferenceStep,
                      transferPointCount);
}

#endif
