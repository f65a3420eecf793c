#pragma once
// Small elements and trace options the precompute tests share (test_precompute.cpp,
// test_precompute_repeatable.cpp).
#include <array>

#include <Eigen/Core>

#include "core/element.h"
#include "precompute/proxy_trace.h"

namespace xiray::test {

/// A trilinear element with the given 8 corners (corner (i,j,k) at index i + 2j + 4k).
inline Element trilinear(const std::array<Eigen::Vector3d, 8>& corners) {
  BernsteinVolume g({1, 1, 1}, 3);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        for (int c = 0; c < 3; ++c) g.at(i, j, k, c) = corners[i + 2 * j + 4 * k][c];
  return Element({}, g);
}

/// An affine map: a sheared, scaled parallelepiped.
inline Element parallelepiped() {
  const Eigen::Vector3d o{1.0, -2.0, 0.5}, a{2.0, 0.3, 0.1}, b{-0.4, 1.5, 0.2}, c{0.3, 0.2, 0.9};
  std::array<Eigen::Vector3d, 8> corners;
  for (int n = 0; n < 8; ++n) corners[n] = o + (n & 1) * a + ((n >> 1) & 1) * b + ((n >> 2) & 1) * c;
  return trilinear(corners);
}

/// Small grids; no polynomial or spline baseline, so that the tests of the ξ-chord and the
/// affine coordinate baseline see those (the fitted ones have tests of their own).
inline ProxyTraceOptions smallOptions() {
  ProxyTraceOptions o;
  o.facePoints = 3;
  o.controlPoints = 8;
  o.steps = 32;
  o.baselineDegree = 0;
  o.baselineSpline = 0;
  return o;
}

}  // namespace xiray::test
