#include "core/camera.h"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "core/check.h"

namespace xiray {

namespace {
constexpr double kDegrees = std::numbers::pi / 180.0;
}

Eigen::Vector3d Camera::forward() const { return (centre - eye).normalized(); }

bool Camera::valid() const {
  const Eigen::Vector3d f = centre - eye;
  if (!(f.norm() > 0.0) || !(up.norm() > 0.0)) return false;
  if (f.normalized().cross(up.normalized()).norm() < 1e-9) return false;
  if (orthographic) return viewHeight > 0.0;
  return fovYDegrees > 0.0 && fovYDegrees < 180.0;
}

Ray Camera::rayAt(double x, double y, int width, int height) const {
  XIRAY_DCHECK(width > 0 && height > 0);
  const Eigen::Vector3d f = forward();
  const Eigen::Vector3d right = f.cross(up).normalized();
  const Eigen::Vector3d trueUp = right.cross(f);
  // Image-plane coordinates in [-aspect, aspect] × [-1, 1], y up.
  const double aspect = static_cast<double>(width) / height;
  const double u = (2.0 * x / width - 1.0) * aspect;
  const double v = 1.0 - 2.0 * y / height;
  Ray r;
  if (orthographic) {
    const double half = 0.5 * viewHeight;
    r.origin = eye + half * (u * right + v * trueUp);
    r.direction = f;
  } else {
    const double t = std::tan(0.5 * fovYDegrees * kDegrees);
    r.origin = eye;
    r.direction = (f + t * (u * right + v * trueUp)).normalized();
  }
  return r;
}

bool Camera::project(const Eigen::Vector3d& p, int width, int height, double& x, double& y,
                     double& s) const {
  XIRAY_DCHECK(width > 0 && height > 0);
  const Eigen::Vector3d f = forward();
  const Eigen::Vector3d right = f.cross(up).normalized();
  const Eigen::Vector3d trueUp = right.cross(f);
  const double aspect = static_cast<double>(width) / height;
  const Eigen::Vector3d d = p - eye;
  const double depth = d.dot(f);
  double u, v;
  if (orthographic) {
    const double half = 0.5 * viewHeight;
    u = d.dot(right) / half;
    v = d.dot(trueUp) / half;
    s = depth;
  } else {
    if (!(depth > 0.0)) return false;
    const double t = std::tan(0.5 * fovYDegrees * kDegrees);
    u = d.dot(right) / (depth * t);
    v = d.dot(trueUp) / (depth * t);
    s = d.norm();
  }
  x = 0.5 * (u / aspect + 1.0) * width;
  y = 0.5 * (1.0 - v) * height;
  return true;
}

Ray Camera::ray(int px, int py, int width, int height) const {
  return rayAt(px + 0.5, py + 0.5, width, height);
}

Camera orbitCamera(const Box3& box, const OrbitParameters& orbit, double fovYDegrees,
                   bool orthographic) {
  XIRAY_CHECK(!box.empty());
  const Eigen::Vector3d up = orbit.up.normalized();
  Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
  if (std::abs(up.dot(ref)) > 0.999) ref = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (ref - ref.dot(up) * up).normalized();
  const Eigen::Vector3d e2 = up.cross(e1);
  const double az = orbit.azimuthDegrees * kDegrees, el = orbit.elevationDegrees * kDegrees;
  const Eigen::Vector3d dir =
      std::cos(el) * std::cos(az) * e1 + std::cos(el) * std::sin(az) * e2 + std::sin(el) * up;
  const double radius = 0.5 * box.diagonal();
  double distance = orbit.distance;
  if (distance <= 0.0) {
    distance = 1.05 * radius / std::sin(0.5 * fovYDegrees * kDegrees);
  }
  Camera c;
  c.centre = box.centre();
  c.eye = c.centre + distance * dir;
  // Looking straight along up: pick another up so the camera stays valid.
  c.up = std::abs(dir.dot(up)) > 0.9999 ? e2 : up;
  c.fovYDegrees = fovYDegrees;
  c.orthographic = orthographic;
  c.viewHeight = 2.0 * radius * 1.05;
  return c;
}

}  // namespace xiray
