#include "core/edges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <set>

namespace xiray {

namespace {

// A shared edge's key: its two ends (in order) and its midpoint, quantised.
using EdgeKey = std::array<int64_t, 9>;

EdgeKey edgeKey(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& mid,
                double quantum) {
  const auto q = [&](double v) { return static_cast<int64_t>(std::llround(v / quantum)); };
  std::array<int64_t, 3> qa{q(a.x()), q(a.y()), q(a.z())}, qb{q(b.x()), q(b.y()), q(b.z())};
  if (qb < qa) std::swap(qa, qb);
  return {qa[0], qa[1], qa[2], qb[0], qb[1], qb[2], q(mid.x()), q(mid.y()), q(mid.z())};
}

// Marks the pixels that the image-space segment p0 → p1 crosses (samples every half pixel).
void markSegment(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, int width, int height,
                 std::vector<char>& mask) {
  const double length = (p1 - p0).norm();
  const int steps = static_cast<int>(std::ceil(2.0 * length)) + 1;
  for (int i = 0; i <= steps; ++i) {
    const Eigen::Vector2d p = p0 + (p1 - p0) * (double(i) / steps);
    const double fx = std::floor(p.x()), fy = std::floor(p.y());
    if (!(fx >= 0.0 && fy >= 0.0 && fx < width && fy < height)) continue;
    mask[static_cast<size_t>(fy) * width + static_cast<size_t>(fx)] = 1;
  }
}

struct EdgeProjector {
  const Element& element;
  const Camera& camera;
  int width, height;
  const ElementEdge& edge;
  std::vector<char>& mask;

  bool project(double t, Eigen::Vector2d& p) const {
    const Eigen::Vector3d xi = edge.xiStart + t * (edge.xiEnd - edge.xiStart);
    double s;
    return camera.project(element.worldFromXi(xi), width, height, p.x(), p.y(), s);
  }

  // The piece [t0, t1] with its projected ends: drawn as a chord once its projected midpoint
  // lies within a quarter pixel of the chord's, else halved (at most `depth` more times).
  void draw(double t0, const Eigen::Vector2d& p0, bool ok0, double t1, const Eigen::Vector2d& p1,
            bool ok1, int depth) const {
    const double tm = 0.5 * (t0 + t1);
    Eigen::Vector2d pm;
    const bool okm = project(tm, pm);
    if (ok0 && ok1 && okm && ((pm - 0.5 * (p0 + p1)).norm() <= 0.25 || depth == 0)) {
      markSegment(p0, p1, width, height, mask);
      return;
    }
    if (depth == 0) return;  // a piece behind the eye
    draw(t0, p0, ok0, tm, pm, okm, depth - 1);
    draw(tm, pm, okm, t1, p1, ok1, depth - 1);
  }
};

}  // namespace

std::vector<ElementEdge> modelEdges(const Model& model) {
  std::vector<ElementEdge> out;
  if (model.elements.empty()) return out;
  const double diagonal = model.bounds().diagonal();
  const double quantum = 1e-6 * diagonal;
  std::set<EdgeKey> seen;
  for (int e = 0; e < static_cast<int>(model.elements.size()); ++e) {
    const Element& element = model.elements[e];
    for (int axis = 0; axis < 3; ++axis)
      for (int corner = 0; corner < 4; ++corner) {
        const int b = (axis + 1) % 3, c = (axis + 2) % 3;
        Eigen::Vector3d start = Eigen::Vector3d::Zero();
        start[b] = corner & 1;
        start[c] = (corner >> 1) & 1;
        Eigen::Vector3d end = start;
        end[axis] = 1.0;
        // Collapsed: the curve stays within the quantum (checked at a few points).
        double span = 0.0;
        const Eigen::Vector3d x0 = element.worldFromXi(start);
        for (double t : {0.25, 0.5, 0.75, 1.0})
          span = std::max(span, (element.worldFromXi(start + t * (end - start)) - x0).norm());
        if (span <= quantum) continue;
        const EdgeKey key = edgeKey(x0, element.worldFromXi(end),
                                    element.worldFromXi(0.5 * (start + end)), quantum);
        if (!seen.insert(key).second) continue;
        out.push_back({e, start, end});
      }
  }
  return out;
}

std::vector<char> edgeCoverage(const Model& model, const std::vector<ElementEdge>& edges,
                               const Camera& camera, int width, int height) {
  std::vector<char> mask(static_cast<size_t>(width) * height, 0);
  for (const ElementEdge& edge : edges) {
    const EdgeProjector projector{model.elements[edge.element], camera, width, height, edge,
                                  mask};
    // Four pieces to start with, so that an edge that bends back on itself in the image is
    // not taken for a straight one.
    constexpr int kStart = 4;
    std::array<Eigen::Vector2d, kStart + 1> p;
    std::array<bool, kStart + 1> ok;
    for (int i = 0; i <= kStart; ++i) ok[i] = projector.project(double(i) / kStart, p[i]);
    for (int i = 0; i < kStart; ++i)
      projector.draw(double(i) / kStart, p[i], ok[i], double(i + 1) / kStart, p[i + 1],
                     ok[i + 1], 12);
  }
  return mask;
}

long drawEdges(Image& image, const Model& model, const std::vector<ElementEdge>& edges,
               const Camera& camera, const EdgeStyle& style) {
  const std::vector<char> mask =
      edgeCoverage(model, edges, camera, image.width(), image.height());
  const float a = static_cast<float>(std::clamp(style.opacity, 0.0, 1.0));
  const Eigen::Vector3f colour = style.colour.cast<float>();
  long drawn = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      if (!mask[static_cast<size_t>(y) * image.width() + x]) continue;
      blendOver(image.at(x, y), colour.x(), colour.y(), colour.z(), a);
      ++drawn;
    }
  return drawn;
}

}  // namespace xiray
