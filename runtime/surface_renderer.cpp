#include "runtime/surface_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/faces.h"
#include "core/parallel.h"

namespace xiray {

std::vector<double> surfaceValues(const Model& model, const ScalarFieldRef& field,
                                  const Camera& camera, int width, int height,
                                  const SurfaceOptions& options,
                                  const std::atomic<bool>* cancel) {
  return surfaceValues(RaySegmenter(model), field, camera, width, height, options, cancel);
}

std::vector<double> surfaceValues(const RaySegmenter& segmenter, const ScalarFieldRef& field,
                                  const Camera& camera, int width, int height,
                                  const SurfaceOptions& options,
                                  const std::atomic<bool>* cancel) {
  const Model& model = segmenter.model();
  std::vector<double> values(static_cast<size_t>(width) * height,
                             std::numeric_limits<double>::quiet_NaN());
  // Per element, bit f: face f lies on the exterior surface and in the face set.
  std::vector<unsigned> faces(model.elements.size(), 0u);
  for (const FaceRef& f : segmenter.adjacency().boundaryFaces)
    if (options.face < 0 || f.face == options.face)
      faces[static_cast<size_t>(f.element)] |= 1u << f.face;
  parallelFor(static_cast<size_t>(height), options.threads, [&](size_t row) {
    if (cancel && *cancel) return;
    SegmentWorkspace workspace;
    std::vector<RaySegment> segments;
    const int y = static_cast<int>(row);
    for (int x = 0; x < width; ++x) {
      const Ray ray = camera.ray(x, y, width, height);
      segmenter.trace(ray.origin, ray.direction, workspace, segments);
      for (const RaySegment& s : segments) {
        if (s.faceIn < 0 || !((faces[static_cast<size_t>(s.element)] >> s.faceIn) & 1u)) continue;
        double v;
        if (evaluateScalar(model, field, s.element, s.xiIn, v))
          values[static_cast<size_t>(y) * width + x] = v;
        break;
      }
    }
  });
  return values;
}

long drawSurface(Image& image, const Model& model, const ScalarFieldRef& field,
                 const TransferFunction& tf, const Camera& camera,
                 const SurfaceOptions& options) {
  return paintSurface(
      image, surfaceValues(model, field, camera, image.width(), image.height(), options), tf,
      options);
}

long paintSurface(Image& image, const std::vector<double>& values, const TransferFunction& tf,
                  const SurfaceOptions& options) {
  const int width = image.width(), height = image.height();
  if (values.size() != static_cast<size_t>(width) * height) return 0;
  const auto at = [&](int x, int y) { return values[static_cast<size_t>(y) * width + x]; };
  const auto onIsoline = [&](int x, int y) {
    const double v = at(x, y);
    for (double iso : options.isolines)
      for (auto [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
        if (nx >= width || ny >= height) continue;
        const double w = at(nx, ny);
        if (std::isnan(w)) continue;
        if ((v - iso) * (w - iso) < 0.0 || (v == iso && w != iso)) return true;
      }
    return false;
  };
  const float a = static_cast<float>(std::clamp(options.opacity, 0.0, 1.0));
  long drawn = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double v = at(x, y);
      if (std::isnan(v)) continue;
      ++drawn;
      Eigen::Vector3d c = tf.lookup(v).head<3>();
      if (onIsoline(x, y)) c = options.isolineColour;
      blendOver(image.at(x, y), static_cast<float>(c.x()), static_cast<float>(c.y()),
                static_cast<float>(c.z()), a);
    }
  return drawn;
}

}  // namespace xiray
