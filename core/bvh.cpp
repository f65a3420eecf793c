#include "core/bvh.h"

#include <algorithm>

#include "core/model.h"

namespace xiray {

bool rayBoxInterval(const Box3& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double sMin, double sMax, double& sIn, double& sOut) {
  if (box.empty()) return false;
  double lo = sMin, hi = sMax;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < box.lo[a] || o[a] > box.hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double t0 = (box.lo[a] - o[a]) * inv;
    double t1 = (box.hi[a] - o[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  sIn = lo;
  sOut = hi;
  return true;
}

std::vector<Box3> elementBoxes(const Model& model, double relativePadding) {
  std::vector<Box3> boxes;
  boxes.reserve(model.elements.size());
  for (const Element& e : model.elements) {
    Box3 b = e.bounds();
    if (!b.empty()) {
      const double pad = relativePadding * b.diagonal();
      b.lo.array() -= pad;
      b.hi.array() += pad;
    }
    boxes.push_back(b);
  }
  return boxes;
}

Bvh::Bvh(std::span<const Box3> boxes) : boxes_(boxes.begin(), boxes.end()) {
  std::vector<Eigen::Vector3d> centroids(boxes_.size());
  for (size_t i = 0; i < boxes_.size(); ++i) {
    if (boxes_[i].empty()) continue;
    items_.push_back(static_cast<int>(i));
    centroids[i] = boxes_[i].centre();
  }
  if (items_.empty()) return;
  nodes_.reserve(2 * items_.size() / kLeafSize + 2);
  build(0, static_cast<int>(items_.size()), centroids);
}

int Bvh::build(int begin, int end, std::vector<Eigen::Vector3d>& centroids) {
  const int n = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Box3 box, centreBox;
  for (int i = begin; i < end; ++i) {
    box.extend(boxes_[items_[i]]);
    centreBox.extend(centroids[items_[i]]);
  }
  nodes_[n].box = box;
  if (end - begin <= kLeafSize) {
    nodes_[n].index = begin;
    nodes_[n].count = end - begin;
    return n;
  }
  int axis;
  (centreBox.hi - centreBox.lo).maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                   [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  build(begin, mid, centroids);
  const int second = build(mid, end, centroids);
  nodes_[n].index = second;
  nodes_[n].count = 0;
  return n;
}

}  // namespace xiray
