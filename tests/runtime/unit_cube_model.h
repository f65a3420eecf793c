#pragma once
// The unit cube as one trilinear element (identity map) with the field "linear",
// v = 0.1 + 0.6·ξ1 + 0.2·ξ2 (exact in the degree-1 Bernstein form): closed-form answers for
// the reference (test_reference.cpp) and the surface map (test_surface.cpp).
#include "core/model.h"

namespace xiray::test {

inline Model unitCubeModel() {
  BernsteinVolume geometry({1, 1, 1}, 3);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) {
        geometry.at(i, j, k, 0) = i;
        geometry.at(i, j, k, 1) = j;
        geometry.at(i, j, k, 2) = k;
      }
  Model m;
  m.name = "cube";
  m.elements.emplace_back(CoordinateSystem{}, geometry);
  Field f;
  f.name = "linear";
  BernsteinVolume values({1, 1, 1}, 1);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) values.at(i, j, k, 0) = 0.1 + 0.6 * i + 0.2 * j;
  f.bernstein.push_back(values);
  m.fields.push_back(f);
  return m;
}

}  // namespace xiray::test
