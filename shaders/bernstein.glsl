// 1-D Bernstein polynomials: line-parallel twins of xiray::bernstein and
// xiray::bernsteinWithDerivative (core/bernstein.cpp). Entries above the degree are zero.
#ifndef XIRAY_BERNSTEIN_GLSL
#define XIRAY_BERNSTEIN_GLSL

#include "real.glsl"

const REAL kBinomial[16] = REAL[16](1, 0, 0, 0, 1, 1, 0, 0, 1, 2, 1, 0, 1, 3, 3, 1);

void bernstein(int p, REAL t, out REAL b[4]) {
  REAL s = REAL(1) - t;
  REAL tp[4], sp[4];
  tp[0] = REAL(1);
  sp[0] = REAL(1);
  for (int i = 1; i < 4; ++i) {
    tp[i] = tp[i - 1] * t;
    sp[i] = sp[i - 1] * s;
  }
  for (int i = 0; i < 4; ++i) b[i] = i <= p ? kBinomial[4 * p + i] * tp[i] * sp[p - i] : REAL(0);
}

void bernsteinWithDerivative(int p, REAL t, out REAL b[4], out REAL db[4]) {
  bernstein(p, t, b);
  for (int i = 0; i < 4; ++i) db[i] = REAL(0);
  if (p == 0) return;
  // d/dt B_i^p = p (B_{i-1}^{p-1} - B_i^{p-1}).
  REAL lower[4];
  bernstein(p - 1, t, lower);
  for (int i = 0; i <= p; ++i) {
    REAL left = i > 0 ? lower[i - 1] : REAL(0);
    REAL right = i < p ? lower[i] : REAL(0);
    db[i] = REAL(p) * (left - right);
  }
}

#endif
