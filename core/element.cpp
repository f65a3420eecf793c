#include "core/element.h"

#include <Eigen/LU>

#include "core/check.h"

namespace xiray {

Eigen::Vector3d faceXi(int face, double u, double v) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  Eigen::Vector3d xi;
  xi[faceAxis(face)] = faceSide(face);
  xi[ua] = u;
  xi[va] = v;
  return xi;
}

Eigen::Vector2d faceUv(int face, const Eigen::Vector3d& xi) {
  int ua, va;
  faceParameterAxes(face, ua, va);
  return {xi[ua], xi[va]};
}

Element::Element(CoordinateSystem coordinates, BernsteinVolume geometry)
    : coordinates_(coordinates), geometry_(std::move(geometry)) {
  XIRAY_CHECK(geometry_.components() == 3);
  double lo[3], hi[3];
  geometry_.controlBounds(lo, hi);
  coordinates_.boundsToCartesian({lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}, bounds_.lo,
                                 bounds_.hi);
}

Eigen::Vector3d Element::components(const Eigen::Vector3d& xi) const {
  Eigen::Vector3d q;
  geometry_.evaluate(xi, q.data());
  return q;
}

Eigen::Vector3d Element::worldFromXi(const Eigen::Vector3d& xi) const {
  return coordinates_.toCartesian(components(xi));
}

void Element::worldAndJacobian(const Eigen::Vector3d& xi, Eigen::Vector3d& xWorld,
                               Eigen::Matrix3d& jacobian) const {
  Eigen::Vector3d q;
  double grad[9];  // grad[c*3 + a] = ∂q_c/∂ξ_a
  geometry_.evaluateWithGradient(xi, q.data(), grad);
  const Eigen::Matrix3d dqdxi = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(grad);
  if (coordinates_.type == CoordinateSystemType::RectangularCartesian) {
    xWorld = q;
    jacobian = dqdxi;
    return;
  }
  Eigen::Matrix3d dxdq;
  coordinates_.toCartesianWithJacobian(q, xWorld, dxdq);
  jacobian = dxdq * dqdxi;
}

double Element::jacobianDeterminant(const Eigen::Vector3d& xi) const {
  Eigen::Vector3d x;
  Eigen::Matrix3d j;
  worldAndJacobian(xi, x, j);
  return j.determinant();
}

}  // namespace xiray
