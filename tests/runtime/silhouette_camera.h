#pragma once
// The camera of the [silhouette] tests (tests/runtime/test_vulkan_direct.cpp and
// test_vulkan_proxy.cpp): the orbit 30,20 of docs/benchmarks.md, whose pixel rays graze the
// heart's endocardium near the base and the tongue's surface.
#include "core/camera.h"
#include "core/model.h"

namespace xiray::test {

inline Camera silhouetteCamera(const Model& model) {
  OrbitParameters orbit;
  orbit.azimuthDegrees = 30.0;
  orbit.elevationDegrees = 20.0;
  return orbitCamera(model.bounds(), orbit);
}

}  // namespace xiray::test
