// EX reader: the θ wrap (see formats/ex_theta.h), in three steps: where each basis node's
// value sits among the component's parameters, the apex copy, and the walk along xi1.
// Neighbour: formats/ex_assembler.cpp calls it.
#include "formats/ex_theta.h"

#include <cstddef>
#include <numbers>

namespace xiray::ex {

namespace {

/// The value parameters (first function of each basis node) of one component, addressed by
/// basis node (m1, m2, m3).
class NodeValues {
 public:
  NodeValues(const std::vector<ExBasis1D>& bases, std::vector<double>& values)
      : values_(values) {
    n1 = exBasisNodeCount(bases[0]);
    n2 = bases.size() > 1 ? exBasisNodeCount(bases[1]) : 1;
    n3 = bases.size() > 2 ? exBasisNodeCount(bases[2]) : 1;
    int f = 0;
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m2 = 0; m2 < n2; ++m2)
        for (int m1 = 0; m1 < n1; ++m1) {
          int count = 1;
          const int m[3] = {m1, m2, m3};
          for (size_t a = 0; a < bases.size(); ++a)
            count *= static_cast<int>(exBasisNodeDofs(bases[a], m[a]).size());
          first_.push_back(f);
          f += count;
        }
  }
  double& operator()(int m1, int m2, int m3) { return values_[first_[(m3 * n2 + m2) * n1 + m1]]; }

  int n1 = 1, n2 = 1, n3 = 1;

 private:
  std::vector<double>& values_;
  std::vector<int> first_;  // first function (the value) of each basis node, EX order
};

/// A side ξ3 = 0, ξ3 = 1, ξ2 = 0 or ξ2 = 1 (the first, in that order) whose angles are all
/// zero is an apex: it takes the angles of the layer or row next to it.
void copyApex(NodeValues& at) {
  const int n1 = at.n1, n2 = at.n2, n3 = at.n3;
  bool xi2lo = n2 > 1, xi2hi = n2 > 1, xi3lo = n3 > 1, xi3hi = n3 > 1;
  for (int m3 = 0; m3 < n3; ++m3)
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) {
        const bool zero = at(m1, m2, m3) == 0.0;
        if (m2 == 0)
          xi2lo = xi2lo && zero;
        else if (m2 == n2 - 1)
          xi2hi = xi2hi && zero;
        if (m3 == 0)
          xi3lo = xi3lo && zero;
        else if (m3 == n3 - 1)
          xi3hi = xi3hi && zero;
      }
  if (xi3lo) {
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, m2, 0) = at(m1, m2, 1);
  } else if (xi3hi) {
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, m2, n3 - 1) = at(m1, m2, n3 - 2);
  } else if (xi2lo) {
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, 0, m3) = at(m1, 1, m3);
  } else if (xi2hi) {
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, n2 - 1, m3) = at(m1, n2 - 2, m3);
  }
}

/// θ at a node against `last`, the θ before it along xi1, by the modify function.
void wrapAgainst(Modify mode, double last, double& t) {
  const double pi = std::numbers::pi, twoPi = 2.0 * std::numbers::pi;
  switch (mode) {
    case Modify::Closest:
      if (last < t - pi)
        t -= twoPi;
      else if (last > t + pi)
        t += twoPi;
      break;
    case Modify::Decreasing:
      if (last <= t) t -= twoPi;
      break;
    case Modify::Increasing:
      if (last >= t) t += twoPi;
      break;
    case Modify::NonDecreasing:
      if (last > t) t += twoPi;
      break;
    case Modify::NonIncreasing:
      if (last < t) t -= twoPi;
      break;
    case Modify::None:
      break;
  }
}

/// The offset (0 or ±2π) that brings `t`, the first node of a row or layer, within π of
/// `reference`, the first node of the previous one.
double offsetAgainst(double reference, double t) {
  const double pi = std::numbers::pi, twoPi = 2.0 * std::numbers::pi;
  if (t > reference + pi) return -twoPi;
  if (t < reference - pi) return twoPi;
  return 0.0;
}

/// The walk along the xi1 rows: each node against the one before it, each row's and layer's
/// first node against the previous row's or layer's, the offsets carried along.
void walkXi1(NodeValues& at, Modify mode) {
  const int n1 = at.n1, n2 = at.n2, n3 = at.n3;
  double offset2 = 0.0, offset3 = 0.0;
  for (int m3 = 0; m3 < n3; ++m3) {
    const double layerFirst = at(0, 0, m3);
    for (int m2 = 0; m2 < n2; ++m2) {
      const double rowFirst = at(0, m2, m3);
      for (int m1 = 1; m1 < n1; ++m1) {
        const double last = at(m1 - 1, m2, m3);
        double& t = at(m1, m2, m3);
        t += offset2 + offset3;
        wrapAgainst(mode, last, t);
      }
      if (m2 + 1 < n2) {  // first node of the next row, against this row's first node
        double& t = at(0, m2 + 1, m3);
        offset2 = offsetAgainst(rowFirst, t);
        t += offset2;
      }
    }
    if (m3 + 1 < n3) {  // first node of the next layer, against this layer's first node
      offset2 = 0.0;
      double& t = at(0, 0, m3 + 1);
      offset3 = offsetAgainst(layerFirst, t);
      t += offset3;
    }
  }
}

}  // namespace

void modifyTheta(const std::vector<ExBasis1D>& bases, Modify mode, std::vector<double>& values) {
  NodeValues at(bases, values);
  copyApex(at);
  walkXi1(at, mode);
}

}  // namespace xiray::ex
