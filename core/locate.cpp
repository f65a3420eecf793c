#include "core/locate.h"

#include "core/model.h"

namespace xiray {

namespace {

bool tryElement(const Element& element, const Eigen::Vector3d& xWorld,
                const NewtonOptions& options, PointLocation& out, int index) {
  InverseResult r = inverseMap(element, xWorld, options);
  if (r.status == InverseStatus::NotConverged || r.status == InverseStatus::Singular) {
    NewtonOptions given = options;
    given.initialGuess = InitialGuess::Given;
    static constexpr double kSeeds[9][3] = {{0.5, 0.5, 0.5},    {0.25, 0.25, 0.25},
                                            {0.75, 0.25, 0.25}, {0.25, 0.75, 0.25},
                                            {0.75, 0.75, 0.25}, {0.25, 0.25, 0.75},
                                            {0.75, 0.25, 0.75}, {0.25, 0.75, 0.75},
                                            {0.75, 0.75, 0.75}};
    for (const auto& s : kSeeds) {
      r = inverseMap(element, xWorld, given, {s[0], s[1], s[2]});
      if (r.status == InverseStatus::Inside) break;
    }
  }
  if (r.status != InverseStatus::Inside) return false;
  out.element = index;
  out.xi = r.xi;
  return true;
}

}  // namespace

std::optional<PointLocation> locatePoint(const Model& model, const Bvh& bvh,
                                         const Eigen::Vector3d& xWorld,
                                         const PointLocation* hint,
                                         const NewtonOptions& options) {
  PointLocation found;
  if (hint && hint->element >= 0 && hint->element < static_cast<int>(model.elements.size())) {
    const Element& el = model.elements[hint->element];
    if (el.bounds().contains(xWorld)) {
      NewtonOptions given = options;
      given.initialGuess = InitialGuess::Given;
      const InverseResult r = inverseMap(el, xWorld, given, hint->xi);
      if (r.status == InverseStatus::Inside) return PointLocation{hint->element, r.xi};
    }
  }
  bool ok = false;
  const int skip = hint ? hint->element : -1;
  bvh.queryPoint(xWorld, 0.0, [&](int e) {
    if (ok || e == skip) return;
    ok = tryElement(model.elements[e], xWorld, options, found, e);
  });
  if (!ok && skip >= 0 && skip < static_cast<int>(model.elements.size()) &&
      model.elements[skip].bounds().contains(xWorld))
    ok = tryElement(model.elements[skip], xWorld, options, found, skip);
  if (!ok) return std::nullopt;
  return found;
}

}  // namespace xiray
