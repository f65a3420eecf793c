#pragma once
/// Bounding volume hierarchy over axis-aligned world boxes (docs/design.md §5 "BVH of element
/// hulls"). Items are the indices of the boxes passed to the constructor (for a Model: element
/// indices, boxes from Element::bounds()). Queries run on a fixed-size stack and call a visitor,
/// so they never allocate.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/check.h"
#include "core/element.h"

namespace xiray {

class Model;

/// Parameter interval [sIn, sOut] in which the ray o + s·d lies in `box`, clipped to
/// [sMin, sMax]. Returns false when the interval is empty. Boundaries count as inside (a ray
/// that only touches the box is reported with sIn == sOut). A direction component of exactly 0
/// is handled as a slab test on the origin. `d` need not be normalised; s is in units of |d|.
bool rayBoxInterval(const Box3& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    double sMin, double sMax, double& sIn, double& sOut);

/// The element boxes of a model, each grown by `relativePadding` × its diagonal on every side
/// (a little padding absorbs rounding of hits that lie exactly on a box face).
std::vector<Box3> elementBoxes(const Model& model, double relativePadding = 0.0);

/// A binary BVH built by median split of box centroids along the longest axis (leaves of at
/// most kLeafSize items). Immutable after construction; queries are thread-safe.
class Bvh {
 public:
  static constexpr int kLeafSize = 2;
  /// Traversal stack depth; the median split keeps depth ≈ log2(n / kLeafSize), so this
  /// serves well over 10^9 items.
  static constexpr int kStackSize = 64;

  struct Node {
    Box3 box;
    /// Inner node: index of the second child (the first is the next node). Leaf: first item
    /// in items().
    int index = 0;
    /// Number of items for a leaf, 0 for an inner node.
    int count = 0;
  };

  Bvh() = default;
  /// Builds over `boxes`; item i is boxes[i]. Empty boxes are never reported.
  explicit Bvh(std::span<const Box3> boxes);

  /// Number of boxes passed to the constructor (empty ones included).
  int itemCount() const { return static_cast<int>(boxes_.size()); }
  /// The box of item `item` as given.
  const Box3& itemBox(int item) const { return boxes_[item]; }
  /// Flattened tree, root first (for inspection and GPU upload).
  const std::vector<Node>& nodes() const { return nodes_; }
  /// Leaf item lists: node.count items from node.index.
  const std::vector<int>& items() const { return items_; }
  /// Union of all boxes.
  Box3 bounds() const { return nodes_.empty() ? Box3{} : nodes_[0].box; }

  /// Calls visit(item, sIn, sOut) for every item whose box the ray o + s·d (s ∈ [sMin, sMax])
  /// meets, with the ray's entry and exit parameters of that box (rayBoxInterval). Children are
  /// visited near first, but the calls are not sorted by sIn. No allocation.
  template <typename Visit>
  void queryRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double sMin, double sMax,
                Visit&& visit) const {
    if (nodes_.empty()) return;
    int stack[kStackSize];
    int top = 0;
    stack[top++] = 0;
    double sIn, sOut;
    while (top > 0) {
      const int n = stack[--top];
      const Node& node = nodes_[n];
      if (!rayBoxInterval(node.box, o, d, sMin, sMax, sIn, sOut)) continue;
      if (node.count > 0) {
        for (int i = node.index; i < node.index + node.count; ++i) {
          const int item = items_[i];
          if (rayBoxInterval(boxes_[item], o, d, sMin, sMax, sIn, sOut)) visit(item, sIn, sOut);
        }
        continue;
      }
      XIRAY_CHECK(top + 2 <= kStackSize);
      // Push the farther child first so the nearer one is visited first.
      const int a = n + 1, b = node.index;
      double sa = 0, sb = 0, tmp;
      const bool hitA = rayBoxInterval(nodes_[a].box, o, d, sMin, sMax, sa, tmp);
      const bool hitB = rayBoxInterval(nodes_[b].box, o, d, sMin, sMax, sb, tmp);
      if (hitA && hitB) {
        stack[top++] = sa <= sb ? b : a;
        stack[top++] = sa <= sb ? a : b;
      } else if (hitA) {
        stack[top++] = a;
      } else if (hitB) {
        stack[top++] = b;
      }
    }
  }

  /// Calls visit(item) for every item whose box contains xWorld (Box3::contains with `slack`,
  /// world units). No allocation.
  template <typename Visit>
  void queryPoint(const Eigen::Vector3d& xWorld, double slack, Visit&& visit) const {
    if (nodes_.empty()) return;
    int stack[kStackSize];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (!node.box.contains(xWorld, slack)) continue;
      if (node.count > 0) {
        for (int i = node.index; i < node.index + node.count; ++i)
          if (boxes_[items_[i]].contains(xWorld, slack)) visit(items_[i]);
        continue;
      }
      XIRAY_CHECK(top + 2 <= kStackSize);
      stack[top++] = node.index;
      stack[top++] = static_cast<int>(&node - nodes_.data()) + 1;
    }
  }

 private:
  int build(int begin, int end, std::vector<Eigen::Vector3d>& centroids);

  std::vector<Box3> boxes_;
  std::vector<Node> nodes_;
  std::vector<int> items_;
};

}  // namespace xiray
