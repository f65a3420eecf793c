#include "core/refine.h"

#include <algorithm>
#include <cstdlib>

#include "core/basis_conversion.h"
#include "core/check.h"

namespace xiray {

namespace {

/// (q+1)×(p+1): the degree-q Bernstein coefficients over [0, 1] of the degree-p polynomial with
/// coefficients c restricted to [a, b] (q ≥ p). Its values at the nodes m/q are the original's
/// at a + (b − a)·m/q, and Bernstein coefficients through equispaced values are exact for a
/// polynomial of degree ≤ q.
Eigen::MatrixXd resample(int p, int q, double a, double b) {
  XIRAY_CHECK(p >= 0 && q >= p && q <= kMaxDegree && 0.0 <= a && a < b && b <= 1.0);
  if (q == 0) return Eigen::MatrixXd::Identity(1, 1);
  Eigen::MatrixXd values(q + 1, p + 1);
  double basis[kMaxDegree + 1];
  for (int m = 0; m <= q; ++m) {
    bernstein(p, a + (b - a) * static_cast<double>(m) / q, basis);
    for (int i = 0; i <= p; ++i) values(m, i) = basis[i];
  }
  return bernsteinFromEquispacedLagrange(q) * values;
}

/// The basis string with the directions in `raised` named c.Lagrange (cubic after elevation),
/// or unchanged when it does not name three directions.
std::string raisedBasis(const std::string& basis, const std::array<bool, 3>& raised) {
  std::array<std::string, 3> parts;
  size_t start = 0;
  for (int a = 0; a < 3; ++a) {
    const size_t star = basis.find('*', start);
    if ((star == std::string::npos) != (a == 2)) return basis;
    parts[a] = basis.substr(start, star == std::string::npos ? std::string::npos : star - start);
    start = star + 1;
  }
  std::string out;
  for (int a = 0; a < 3; ++a) out += (a ? "*" : "") + (raised[a] ? "c.Lagrange" : parts[a]);
  return out;
}

}  // namespace

Eigen::MatrixXd bernsteinRestriction(int p, double a, double b) { return resample(p, p, a, b); }

BernsteinVolume elevateVolume(const BernsteinVolume& volume, int degree) {
  std::array<Eigen::MatrixXd, 3> m;
  for (int a = 0; a < 3; ++a) {
    const int p = volume.degrees()[a];
    m[a] = resample(p, std::max(p, degree), 0.0, 1.0);
  }
  return toBernstein(m, volume.components(), volume.coeffs());
}

BernsteinVolume restrictVolume(const BernsteinVolume& volume, const Eigen::Vector3d& lo,
                               const Eigen::Vector3d& hi) {
  std::array<Eigen::MatrixXd, 3> m;
  for (int a = 0; a < 3; ++a) m[a] = bernsteinRestriction(volume.degrees()[a], lo[a], hi[a]);
  return toBernstein(m, volume.components(), volume.coeffs());
}

GridSamples restrictGrid(const GridSamples& grid, int components, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi) {
  GridSamples out;
  out.n = grid.n;
  out.values.resize(grid.values.size());
  double* v = out.values.data();
  for (int k = 0; k < grid.n[2]; ++k)
    for (int j = 0; j < grid.n[1]; ++j)
      for (int i = 0; i < grid.n[0]; ++i, v += components) {
        const Eigen::Vector3d t{static_cast<double>(i) / (grid.n[0] - 1),
                                static_cast<double>(j) / (grid.n[1] - 1),
                                static_cast<double>(k) / (grid.n[2] - 1)};
        evaluateGrid(grid, components, lo + t.cwiseProduct(hi - lo), v, nullptr);
      }
  return out;
}

Result<Model> refineModel(const Model& model, const std::array<int, 3>& splits,
                          int geometryDegree) {
  for (int s : splits)
    if (s < 1) return Error{"refinement splits must be at least 1, got " + std::to_string(s)};
  if (geometryDegree < 0 || geometryDegree > kMaxDegree)
    return Error{"the geometry degree must be in 0.." + std::to_string(kMaxDegree) + ", got " +
                 std::to_string(geometryDegree)};
  Model out;
  out.name = model.name;
  out.source = model.source;
  const int perElement = splits[0] * splits[1] * splits[2];
  out.elements.reserve(model.elements.size() * perElement);
  for (const Field& field : model.fields) {
    Field copy;
    copy.name = field.name;
    copy.components = field.components;
    copy.componentNames = field.componentNames;
    copy.representation = field.representation;
    out.fields.push_back(std::move(copy));
  }
  for (size_t e = 0; e < model.elements.size(); ++e) {
    const Element& parent = model.elements[e];
    std::array<bool, 3> raised;
    for (int a = 0; a < 3; ++a) raised[a] = parent.degrees()[a] < geometryDegree;
    const std::string childBasis = raisedBasis(parent.basis, raised);
    for (int k = 0; k < splits[2]; ++k)
      for (int j = 0; j < splits[1]; ++j)
        for (int i = 0; i < splits[0]; ++i) {
          const Eigen::Vector3d lo{static_cast<double>(i) / splits[0],
                                   static_cast<double>(j) / splits[1],
                                   static_cast<double>(k) / splits[2]};
          const Eigen::Vector3d hi{static_cast<double>(i + 1) / splits[0],
                                   static_cast<double>(j + 1) / splits[1],
                                   static_cast<double>(k + 1) / splits[2]};
          Element child(parent.coordinates(),
                        elevateVolume(restrictVolume(parent.geometry(), lo, hi), geometryDegree));
          child.basis = childBasis;
          out.elements.push_back(std::move(child));
          for (size_t f = 0; f < model.fields.size(); ++f) {
            const Field& field = model.fields[f];
            // Where the field is undefined on the parent it stays undefined.
            if (field.representation == FieldRepresentation::Grid) {
              const GridSamples& g = field.grid[e];
              out.fields[f].grid.push_back(g.values.empty()
                                               ? GridSamples{}
                                               : restrictGrid(g, field.components, lo, hi));
            } else {
              const BernsteinVolume& v = field.bernstein[e];
              out.fields[f].bernstein.push_back(
                  v.components() == 0 ? BernsteinVolume{} : restrictVolume(v, lo, hi));
            }
          }
        }
  }
  return out;
}

Result<std::array<int, 3>> parseRefineSplits(const std::string& text) {
  std::array<int, 3> splits{};
  std::vector<int> values;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 16)
      return Error{"--refine expects N or N1,N2,N3 with every N in 1..16, got '" + text + "'"};
    values.push_back(static_cast<int>(v));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values.size() == 1) splits = {values[0], values[0], values[0]};
  else if (values.size() == 3) splits = {values[0], values[1], values[2]};
  else
    return Error{"--refine expects N or N1,N2,N3 with every N in 1..16, got '" + text + "'"};
  return splits;
}

}  // namespace xiray
