#pragma once
/// Cameras and primary rays (docs/design.md §5, §6). World units throughout; rays have |d| = 1.
///
/// Pixel (0, 0) is the top-left pixel; pixel centres sit at (px + ½, py + ½). A perspective
/// camera's rays start at the eye; an orthographic camera's rays start on the plane through
/// the eye perpendicular to the view direction. Sample positions along a ray are measured
/// from that origin (core/integral.h), so every rendering mode samples the same world points.
/// GLSL twin of Camera::rayAt: shaders/camera.glsl.

#include <Eigen/Core>

#include "core/element.h"

namespace xiray {

/// A world-space ray r(s) = origin + s·direction, |direction| = 1.
struct Ray {
  Eigen::Vector3d origin{0.0, 0.0, 0.0};
  Eigen::Vector3d direction{0.0, 0.0, -1.0};
  Eigen::Vector3d at(double s) const { return origin + s * direction; }
};

/// Orbit parameters: a camera on a sphere around the model's bounding-box centre.
struct OrbitParameters {
  double azimuthDegrees = 30.0;    ///< around `up`, from the reference axis (see orbitCamera)
  double elevationDegrees = 20.0;  ///< above the plane perpendicular to `up`
  /// Eye distance from the box centre (world units); 0 = fit the box's bounding sphere.
  double distance = 0.0;
  Eigen::Vector3d up{0.0, 0.0, 1.0};
};

/// A look-at camera.
struct Camera {
  Eigen::Vector3d eye{0.0, 0.0, 5.0};
  Eigen::Vector3d centre{0.0, 0.0, 0.0};
  Eigen::Vector3d up{0.0, 1.0, 0.0};
  /// Vertical field of view in degrees (perspective only), in (0, 180).
  double fovYDegrees = 30.0;
  bool orthographic = false;
  /// Height of the view in world units (orthographic only).
  double viewHeight = 2.0;

  bool operator==(const Camera&) const = default;

  /// The ray through the centre of pixel (px, py) of a width × height image.
  Ray ray(int px, int py, int width, int height) const;
  /// The ray through the continuous image position (x, y) in pixels (x right, y down).
  Ray rayAt(double x, double y, int width, int height) const;
  /// Unit view direction (centre − eye).
  Eigen::Vector3d forward() const;
  /// The inverse of rayAt: the image position (x, y) in pixels of world point `p` and its ray
  /// parameter s (p = ray.at(s) for the ray through (x, y)); false where p lies at or behind the
  /// eye's plane (perspective) — then x, y and s are not set.
  bool project(const Eigen::Vector3d& p, int width, int height, double& x, double& y,
               double& s) const;
  /// True when eye ≠ centre, up is not parallel to the view direction, the field of view is
  /// in (0, 180) and the view height is positive.
  bool valid() const;
};

/// The orbit camera for a box: eye = c + distance·(cos el·cos az·e1 + cos el·sin az·e2 +
/// sin el·up) with c the box centre, up normalised, e1 the world x axis made perpendicular to
/// up (the y axis where up is parallel to x) and e2 = up × e1. With distance 0, the box's
/// bounding sphere fills the vertical field of view with a 5 % margin. An orthographic
/// camera gets a view height of the sphere's diameter × 1.05.
Camera orbitCamera(const Box3& box, const OrbitParameters& orbit, double fovYDegrees = 30.0,
                   bool orthographic = false);

}  // namespace xiray
