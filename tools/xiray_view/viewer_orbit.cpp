#include "tools/xiray_view/viewer_orbit.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "core/check.h"

namespace xiray {

namespace {
constexpr double kDegrees = std::numbers::pi / 180.0;
constexpr double kMaxElevation = 89.0;
}  // namespace

OrbitController::OrbitController(const Box3& bounds, const OrbitParameters& initial,
                                 double fovYDegrees, bool orthographic)
    : bounds_(bounds),
      initial_(initial),
      initialFov_(fovYDegrees),
      initialOrthographic_(orthographic) {
  XIRAY_CHECK(!bounds.empty());
  reset();
}

void OrbitController::reset() {
  const Camera c = orbitCamera(bounds_, initial_, initialFov_, initialOrthographic_);
  target_ = c.centre;
  up_ = initial_.up.normalized();
  azimuth_ = initial_.azimuthDegrees;
  elevation_ = std::clamp(initial_.elevationDegrees, -kMaxElevation, kMaxElevation);
  distance_ = (c.eye - c.centre).norm();
  fovYDegrees_ = initialFov_;
  orthographic_ = initialOrthographic_;
  viewHeight_ = c.viewHeight;
  exact_ = false;
}

Camera OrbitController::camera() const {
  if (exact_) return exactCamera_;
  OrbitParameters o;
  o.azimuthDegrees = azimuth_;
  o.elevationDegrees = elevation_;
  o.distance = distance_;
  o.up = up_;
  Camera c = orbitCamera(bounds_, o, fovYDegrees_, orthographic_);
  // orbitCamera looks at the box centre; the pan offset moves eye and centre together (an
  // exact no-op before any pan).
  const Eigen::Vector3d shift = target_ - bounds_.centre();
  c.eye += shift;
  c.centre += shift;
  c.viewHeight = viewHeight_;
  return c;
}

void OrbitController::leaveExact() {
  exact_ = false;
}

void OrbitController::orbit(double dAzimuthDegrees, double dElevationDegrees) {
  leaveExact();
  azimuth_ = std::fmod(azimuth_ + dAzimuthDegrees, 360.0);
  elevation_ = std::clamp(elevation_ + dElevationDegrees, -kMaxElevation, kMaxElevation);
}

void OrbitController::pan(double dxPixels, double dyPixels, int heightPixels) {
  if (heightPixels <= 0) return;
  const Camera c = camera();
  leaveExact();
  const Eigen::Vector3d forward = c.forward();
  const Eigen::Vector3d right = forward.cross(c.up).normalized();
  const Eigen::Vector3d upOnScreen = right.cross(forward);
  const double viewHeight =
      c.orthographic ? c.viewHeight
                     : 2.0 * (c.eye - c.centre).norm() * std::tan(0.5 * c.fovYDegrees * kDegrees);
  const double worldPerPixel = viewHeight / heightPixels;
  target_ += worldPerPixel * (-dxPixels * right + dyPixels * upOnScreen);
}

void OrbitController::zoom(double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) return;
  leaveExact();
  distance_ *= factor;
  viewHeight_ *= factor;
}

void OrbitController::setCamera(const Camera& camera) {
  exactCamera_ = camera;
  exact_ = true;
  // The orbit state that continues from it, in orbitCamera's frame (e1, e2, up).
  Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
  if (std::abs(up_.dot(ref)) > 0.999) ref = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (ref - ref.dot(up_) * up_).normalized();
  const Eigen::Vector3d e2 = up_.cross(e1);
  const Eigen::Vector3d offset = camera.eye - camera.centre;
  target_ = camera.centre;
  distance_ = std::max(offset.norm(), 1e-12);
  const Eigen::Vector3d dir = offset / distance_;
  elevation_ = std::clamp(std::asin(std::clamp(dir.dot(up_), -1.0, 1.0)) / kDegrees, -kMaxElevation,
                          kMaxElevation);
  azimuth_ = std::atan2(dir.dot(e2), dir.dot(e1)) / kDegrees;
  fovYDegrees_ = camera.fovYDegrees;
  orthographic_ = camera.orthographic;
  viewHeight_ = camera.viewHeight;
}

}  // namespace xiray
