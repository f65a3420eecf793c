#pragma once
/// Coordinate systems in which an element's geometry components are interpolated
/// (docs/design.md §3 "Curvilinear coordinate systems"; zinc src/general/geometry.cpp).
///
/// - RectangularCartesian: components (x, y, z).
/// - CylindricalPolar (r, θ, z): x = r cos θ, y = r sin θ, z = z.
/// - ProlateSpheroidal (λ, μ, θ; focus d): x = d cosh λ cos μ, y = d sinh λ sin μ cos θ,
///   z = d sinh λ sin μ sin θ.
/// Angles are in radians.
/// GLSL twin of toCartesian and toCartesianWithJacobian: shaders/element.glsl.

#include <string>

#include <Eigen/Core>

namespace xiray {

enum class CoordinateSystemType { RectangularCartesian, CylindricalPolar, ProlateSpheroidal };

/// A coordinate system with its parameter (focus for prolate spheroidal, else unused).
struct CoordinateSystem {
  CoordinateSystemType type = CoordinateSystemType::RectangularCartesian;
  double focus = 1.0;

  bool operator==(const CoordinateSystem&) const = default;

  /// World (rectangular cartesian) position of the components q.
  Eigen::Vector3d toCartesian(const Eigen::Vector3d& q) const;
  /// World position and the 3×3 Jacobian ∂x/∂q.
  void toCartesianWithJacobian(const Eigen::Vector3d& q, Eigen::Vector3d& x,
                               Eigen::Matrix3d& dxdq) const;
  /// Conservative world bounding box of the component box [qLo, qHi] (interval arithmetic
  /// through the conversion).
  void boundsToCartesian(const Eigen::Vector3d& qLo, const Eigen::Vector3d& qHi,
                         Eigen::Vector3d& xLo, Eigen::Vector3d& xHi) const;

  /// "rectangular cartesian", "cylindrical polar", "prolate spheroidal, focus=42".
  std::string describe() const;
};

/// A closed interval [lo, hi] with the operations the bounds above need.
struct Interval {
  double lo = 0.0, hi = 0.0;
};
Interval operator*(Interval a, Interval b);
Interval operator*(double s, Interval a);
Interval intervalCos(Interval a);
Interval intervalSin(Interval a);
Interval intervalCosh(Interval a);
Interval intervalSinh(Interval a);

}  // namespace xiray
