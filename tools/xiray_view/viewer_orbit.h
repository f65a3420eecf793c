#pragma once
/// The viewer's camera control (xiray-view): an orbit around a target point, built with
/// orbitCamera (core/camera.h) so that an orbit state and xiray-render --orbit give the same
/// camera. Azimuth and elevation are in degrees about the orbit up axis (default +z, as in
/// xiray-render); the target starts at the bounding-box centre and moves with pan.
///
/// A camera loaded from a file (setCamera) is shown exactly until the next interaction, which
/// continues from its eye, centre and field of view (its roll about the view axis is dropped
/// where its up differs from the orbit axis).

#include <Eigen/Core>

#include "core/camera.h"
#include "core/element.h"

namespace xiray {

class OrbitController {
 public:
  /// `initial` and the projection as for orbitCamera(bounds, initial, fovYDegrees, orthographic).
  OrbitController(const Box3& bounds, const OrbitParameters& initial, double fovYDegrees = 30.0,
                  bool orthographic = false);

  /// The current camera.
  Camera camera() const;

  /// Turns the eye about the target: azimuth += dAz, elevation += dEl (degrees), elevation
  /// clamped to ±89°.
  void orbit(double dAzimuthDegrees, double dElevationDegrees);
  /// Moves the target (and the eye) in the image plane by (dx, dy) pixels of an image
  /// `heightPixels` tall (x right, y down): the model follows the mouse.
  void pan(double dxPixels, double dyPixels, int heightPixels);
  /// Multiplies the eye distance (perspective) and the view height (orthographic) by
  /// `factor` > 0; factor < 1 moves closer.
  void zoom(double factor);
  /// Back to the initial orbit.
  void reset();
  /// Shows `camera` exactly (see the header comment); the orbit continues from it.
  void setCamera(const Camera& camera);

  double azimuthDegrees() const { return azimuth_; }
  double elevationDegrees() const { return elevation_; }
  double distance() const { return distance_; }

 private:
  void leaveExact();

  Box3 bounds_;
  OrbitParameters initial_;
  double initialFov_;
  bool initialOrthographic_;
  Eigen::Vector3d target_;
  Eigen::Vector3d up_;
  double azimuth_ = 0.0, elevation_ = 0.0, distance_ = 1.0;
  double fovYDegrees_ = 30.0;
  bool orthographic_ = false;
  double viewHeight_ = 2.0;
  bool exact_ = false;
  Camera exactCamera_;
};

}  // namespace xiray
