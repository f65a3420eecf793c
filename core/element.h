#pragma once
/// The canonical element (docs/design.md §2, §3): a tensor-product Bernstein volume holding the
/// geometry components of its coordinate system, X(ξ) = toCartesian(Σ B P).
/// GLSL twin of worldFromXi and worldAndJacobian: shaders/element.glsl.

#include <string>

#include <Eigen/Core>

#include "core/bernstein.h"
#include "core/coordinate_system.h"

namespace xiray {

/// Axis-aligned box in world space.
struct Box3 {
  Eigen::Vector3d lo{1e300, 1e300, 1e300};
  Eigen::Vector3d hi{-1e300, -1e300, -1e300};

  bool empty() const { return lo[0] > hi[0]; }
  void extend(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Box3& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  bool contains(const Eigen::Vector3d& p, double slack = 0.0) const {
    return (p.array() >= lo.array() - slack).all() && (p.array() <= hi.array() + slack).all();
  }
  Eigen::Vector3d centre() const { return 0.5 * (lo + hi); }
  double diagonal() const { return empty() ? 0.0 : (hi - lo).norm(); }
};

/// Face numbering (docs/design.md §2): f = 2·axis + side; side 0 ⇒ ξ_axis = 0, side 1 ⇒ ξ_axis = 1.
/// (u, v) are the two other ξ components in increasing axis order.
inline constexpr int kFaceCount = 6;
inline int faceAxis(int face) { return face / 2; }
inline int faceSide(int face) { return face % 2; }
/// The two ξ axes that parametrise a face, in increasing order.
inline void faceParameterAxes(int face, int& uAxis, int& vAxis) {
  const int a = faceAxis(face);
  uAxis = a == 0 ? 1 : 0;
  vAxis = a == 2 ? 1 : 2;
}
/// ξ of the face point with parameters (u, v).
Eigen::Vector3d faceXi(int face, double u, double v);
/// (u, v) of a ξ on a face (the face's own axis is dropped).
Eigen::Vector2d faceUv(int face, const Eigen::Vector3d& xi);

class Element {
 public:
  Element() = default;
  /// `geometry` holds the three components of `coordinates` as a Bernstein volume.
  Element(CoordinateSystem coordinates, BernsteinVolume geometry);

  const CoordinateSystem& coordinates() const { return coordinates_; }
  const BernsteinVolume& geometry() const { return geometry_; }
  const Degrees& degrees() const { return geometry_.degrees(); }

  /// Components q(ξ) in the element's coordinate system.
  Eigen::Vector3d components(const Eigen::Vector3d& xi) const;
  /// World position X(ξ).
  Eigen::Vector3d worldFromXi(const Eigen::Vector3d& xi) const;
  /// World position and J(ξ) = ∂x/∂ξ (chain rule through the coordinate system).
  void worldAndJacobian(const Eigen::Vector3d& xi, Eigen::Vector3d& xWorld,
                        Eigen::Matrix3d& jacobian) const;
  /// det J(ξ).
  double jacobianDeterminant(const Eigen::Vector3d& xi) const;

  /// Conservative world bounding box: control-point bounds of the components (convex hull),
  /// then interval arithmetic through the coordinate system.
  const Box3& bounds() const { return bounds_; }
  /// A length scale: the bounding box diagonal. Tolerances are relative to it.
  double diameter() const { return bounds_.diagonal(); }

  /// Free-form description of the source basis, e.g. "c.Hermite*c.Hermite*l.Lagrange".
  std::string basis;

 private:
  CoordinateSystem coordinates_;
  BernsteinVolume geometry_;
  Box3 bounds_;
};

}  // namespace xiray
