// Precision selection for the shaders that exist in float and double variants (docs/design.md §2):
// compiled once plain (float) and once with -DXIRAY_DOUBLE (needs shaderFloat64).
// GLSL has no double sin/cos/exp, so the double variant brings its own (below).
#ifndef XIRAY_REAL_GLSL
#define XIRAY_REAL_GLSL

#ifdef XIRAY_DOUBLE
#define REAL double
#define VEC3 dvec3
#define VEC4 dvec4
#define MAT3 dmat3
// The spacing of REAL numbers at 1.
const double kRealEpsilon = 2.220446049250313e-16lf;

// sin and cos to ~1e-16: x = k·π/2 + r with |r| <= π/4 (two-part π/2), Taylor to r^17.
void realSinCos(double x, out double s, out double c) {
  const double twoOverPi = 0.63661977236758134308lf;
  const double halfPiHi = 1.5707963267341256lf;      // leading bits of π/2
  const double halfPiLo = 6.077100506506192e-11lf;   // π/2 − halfPiHi
  double k = floor(x * twoOverPi + 0.5lf);
  double r = (x - k * halfPiHi) - k * halfPiLo;
  double r2 = r * r;
  double sr = 0.0lf, cr = 0.0lf;
  double term = r;
  for (int n = 1; n <= 17; n += 2) {  // sr = r − r³/3! + …
    sr += term;
    term *= -r2 / double((n + 1) * (n + 2));
  }
  term = 1.0lf;
  for (int n = 0; n <= 16; n += 2) {  // cr = 1 − r²/2! + …
    cr += term;
    term *= -r2 / double((n + 1) * (n + 2));
  }
  int q = int(k - 4.0lf * floor(k * 0.25lf));
  if (q == 0) { s = sr; c = cr; }
  else if (q == 1) { s = cr; c = -sr; }
  else if (q == 2) { s = -sr; c = -cr; }
  else { s = -cr; c = sr; }
}
// exp to ~1e-16: x = k·ln 2 + r with |r| <= ln 2 / 2, Taylor to r^16, then ldexp.
double realExp(double x) {
  const double ln2Hi = 0.6931471803691238lf;
  const double ln2Lo = 1.9082149292705877e-10lf;
  double k = floor(x * 1.4426950408889634lf + 0.5lf);
  double r = (x - k * ln2Hi) - k * ln2Lo;
  double sum = 1.0lf, term = 1.0lf;
  for (int n = 1; n <= 16; ++n) {
    term *= r / double(n);
    sum += term;
  }
  return ldexp(sum, int(k));
}
void realCoshSinh(double x, out double ch, out double sh) {
  double e = realExp(x);
  ch = 0.5lf * (e + 1.0lf / e);
  if (abs(x) < 0.5lf) {  // avoid the cancellation in (e − 1/e)/2
    double x2 = x * x, term = x;
    sh = 0.0lf;
    for (int n = 1; n <= 19; n += 2) {
      sh += term;
      term *= x2 / double((n + 1) * (n + 2));
    }
  } else {
    sh = 0.5lf * (e - 1.0lf / e);
  }
}
#else
#define REAL float
#define VEC3 vec3
#define VEC4 vec4
#define MAT3 mat3
const float kRealEpsilon = 1.1920929e-7;

void realSinCos(float x, out float s, out float c) {
  s = sin(x);
  c = cos(x);
}
void realCoshSinh(float x, out float ch, out float sh) {
  ch = cosh(x);
  sh = sinh(x);
}
#endif

#endif
