#pragma once
// What the VTU tests share (test_vtu.cpp, test_vtu_reader.cpp): a temporary folder, a small
// tricubic model with a scalar and a vector field, and a comparison of two models.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <catch2/catch.hpp>

#include "core/model.h"
#include "formats/atomic_file.h"
#include "tests/core/test_elements.h"

namespace xiray::test {

inline std::filesystem::path tempDir() {
  const std::filesystem::path dir =
      std::filesystem::path(XIRAY_BINARY_DIR) / "test_output" / "vtu";
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = tempDir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

/// A random tricubic Bernstein volume with `components` values.
inline BernsteinVolume randomVolume(std::mt19937& rng, Degrees degrees, int components) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BernsteinVolume v(degrees, components);
  for (double& c : v.coeffs()) c = u(rng);
  return v;
}

/// Four distorted tricubic rectangular cartesian elements with a tricubic scalar field and a
/// vector field of degrees (1, 2, 2).
inline Model tricubicModel() {
  std::mt19937 rng(7);
  Model m;
  m.name = "tricubic";
  for (int e = 0; e < 4; ++e) {
    Element element = test::distortedTricubic(rng, 0.15, 1.0 + 0.5 * e);
    m.elements.push_back(element);
  }
  Field scalar;
  scalar.name = "temperature";
  scalar.components = 1;
  Field vector;
  vector.name = "fibre";
  vector.components = 3;
  vector.componentNames = {"x", "y", "z"};
  for (int e = 0; e < 4; ++e) {
    scalar.bernstein.push_back(randomVolume(rng, {3, 3, 3}, 1));
    vector.bernstein.push_back(randomVolume(rng, {1, 2, 2}, 3));
  }
  m.fields = {scalar, vector};
  return m;
}

/// Largest |X_a(ξ) − X_b(ξ)| / diameter and largest field difference over random ξ.
inline void compareModels(const Model& a, const Model& b, double& geometryError, double& fieldError) {
  REQUIRE(a.elements.size() == b.elements.size());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  geometryError = fieldError = 0.0;
  for (size_t e = 0; e < a.elements.size(); ++e)
    for (int s = 0; s < 50; ++s) {
      const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      const double d = a.elements[e].worldFromXi(xi).norm() + a.elements[e].diameter();
      geometryError = std::max(
          geometryError,
          (a.elements[e].worldFromXi(xi) - b.elements[e].worldFromXi(xi)).norm() / d);
      for (const Field& fa : a.fields) {
        const Field* fb = b.findField(fa.name);
        REQUIRE(fb != nullptr);
        REQUIRE(fb->components == fa.components);
        double va[kMaxComponents], vb[kMaxComponents];
        REQUIRE(fa.evaluate(int(e), xi, va));
        REQUIRE(fb->evaluate(int(e), xi, vb));
        for (int c = 0; c < fa.components; ++c)
          fieldError = std::max(fieldError, std::abs(va[c] - vb[c]) / (1.0 + std::abs(va[c])));
      }
    }
}

inline std::string slurp(const std::filesystem::path& p) {
  Result<std::string> s = readFile(p);
  REQUIRE(s.ok());
  return *s;
}

}  // namespace xiray::test
