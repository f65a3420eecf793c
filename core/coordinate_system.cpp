#include "core/coordinate_system.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace xiray {

Eigen::Vector3d CoordinateSystem::toCartesian(const Eigen::Vector3d& q) const {
  switch (type) {
    case CoordinateSystemType::RectangularCartesian:
      return q;
    case CoordinateSystemType::CylindricalPolar:
      return {q[0] * std::cos(q[1]), q[0] * std::sin(q[1]), q[2]};
    case CoordinateSystemType::ProlateSpheroidal: {
      const double sh = std::sinh(q[0]), sm = std::sin(q[1]);
      return {focus * std::cosh(q[0]) * std::cos(q[1]), focus * sh * sm * std::cos(q[2]),
              focus * sh * sm * std::sin(q[2])};
    }
  }
  return q;
}

void CoordinateSystem::toCartesianWithJacobian(const Eigen::Vector3d& q, Eigen::Vector3d& x,
                                               Eigen::Matrix3d& dxdq) const {
  switch (type) {
    case CoordinateSystemType::RectangularCartesian:
      x = q;
      dxdq.setIdentity();
      return;
    case CoordinateSystemType::CylindricalPolar: {
      const double c = std::cos(q[1]), s = std::sin(q[1]);
      x = {q[0] * c, q[0] * s, q[2]};
      dxdq << c, -q[0] * s, 0,  //
          s, q[0] * c, 0,       //
          0, 0, 1;
      return;
    }
    case CoordinateSystemType::ProlateSpheroidal: {
      const double ch = std::cosh(q[0]), sh = std::sinh(q[0]);
      const double cm = std::cos(q[1]), sm = std::sin(q[1]);
      const double ct = std::cos(q[2]), st = std::sin(q[2]);
      const double d = focus;
      x = {d * ch * cm, d * sh * sm * ct, d * sh * sm * st};
      dxdq << d * sh * cm, -d * ch * sm, 0,  //
          d * ch * sm * ct, d * sh * cm * ct, -d * sh * sm * st,  //
          d * ch * sm * st, d * sh * cm * st, d * sh * sm * ct;
      return;
    }
  }
}

Interval operator*(Interval a, Interval b) {
  const double p[4] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {*std::min_element(p, p + 4), *std::max_element(p, p + 4)};
}

Interval operator*(double s, Interval a) {
  return s >= 0 ? Interval{s * a.lo, s * a.hi} : Interval{s * a.hi, s * a.lo};
}

namespace {
// Does [lo, hi] contain a point phase + k·period for an integer k?
bool containsLattice(Interval a, double phase, double period) {
  const double k = std::ceil((a.lo - phase) / period);
  return phase + k * period <= a.hi;
}
}  // namespace

Interval intervalCos(Interval a) {
  constexpr double pi = std::numbers::pi;
  const double c0 = std::cos(a.lo), c1 = std::cos(a.hi);
  Interval r{std::min(c0, c1), std::max(c0, c1)};
  if (containsLattice(a, 0.0, 2 * pi)) r.hi = 1.0;
  if (containsLattice(a, pi, 2 * pi)) r.lo = -1.0;
  return r;
}

Interval intervalSin(Interval a) {
  constexpr double pi = std::numbers::pi;
  return intervalCos({a.lo - pi / 2, a.hi - pi / 2});
}

Interval intervalCosh(Interval a) {
  const double c0 = std::cosh(a.lo), c1 = std::cosh(a.hi);
  Interval r{std::min(c0, c1), std::max(c0, c1)};
  if (a.lo <= 0.0 && a.hi >= 0.0) r.lo = 1.0;
  return r;
}

Interval intervalSinh(Interval a) { return {std::sinh(a.lo), std::sinh(a.hi)}; }

void CoordinateSystem::boundsToCartesian(const Eigen::Vector3d& qLo, const Eigen::Vector3d& qHi,
                                         Eigen::Vector3d& xLo, Eigen::Vector3d& xHi) const {
  const Interval q0{qLo[0], qHi[0]}, q1{qLo[1], qHi[1]}, q2{qLo[2], qHi[2]};
  Interval x0 = q0, x1 = q1, x2 = q2;
  switch (type) {
    case CoordinateSystemType::RectangularCartesian:
      break;
    case CoordinateSystemType::CylindricalPolar:
      x0 = q0 * intervalCos(q1);
      x1 = q0 * intervalSin(q1);
      break;
    case CoordinateSystemType::ProlateSpheroidal: {
      const Interval radial = focus * (intervalSinh(q0) * intervalSin(q1));
      x0 = focus * (intervalCosh(q0) * intervalCos(q1));
      x1 = radial * intervalCos(q2);
      x2 = radial * intervalSin(q2);
      break;
    }
  }
  xLo = {x0.lo, x1.lo, x2.lo};
  xHi = {x0.hi, x1.hi, x2.hi};
}

std::string CoordinateSystem::describe() const {
  switch (type) {
    case CoordinateSystemType::RectangularCartesian:
      return "rectangular cartesian";
    case CoordinateSystemType::CylindricalPolar:
      return "cylindrical polar";
    case CoordinateSystemType::ProlateSpheroidal: {
      std::ostringstream s;
      s << "prolate spheroidal, focus=" << focus;
      return s.str();
    }
  }
  return "?";
}

}  // namespace xiray
