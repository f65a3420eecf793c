#include "core/transfer_function.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace xiray {

Eigen::Vector4d TransferFunction::lookup(double v) const {
  XIRAY_DCHECK(!points.empty());
  if (std::isnan(v)) return Eigen::Vector4d::Zero();
  auto rgba = [](const TransferFunctionPoint& p) { return Eigen::Vector4d(p.r, p.g, p.b, p.a); };
  if (v < points.front().x) return rgba(points.front());
  if (v >= points.back().x) return rgba(points.back());
  // First point with x > v; v lies in [x_{i-1}, x_i) with x_{i-1} < x_i.
  const auto it = std::upper_bound(points.begin(), points.end(), v,
                                   [](double value, const TransferFunctionPoint& p) {
                                     return value < p.x;
                                   });
  const TransferFunctionPoint& p1 = *it;
  const TransferFunctionPoint& p0 = *(it - 1);
  const double t = (v - p0.x) / (p1.x - p0.x);
  return (1.0 - t) * rgba(p0) + t * rgba(p1);
}

double TransferFunction::domainLo() const { return points.empty() ? 0.0 : points.front().x; }
double TransferFunction::domainHi() const { return points.empty() ? 0.0 : points.back().x; }

TransferFunction TransferFunction::rescaledTo(double lo, double hi) const {
  TransferFunction out = *this;
  out.rescale = false;
  // A constant field (det J of an affine element, say) has no width to stretch onto: centre
  // the function on its value instead of stacking every point on it, where the colour would
  // depend on the last bit of each mode's arithmetic.
  if (!(hi - lo > 1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)}))) {
    const double centre = 0.5 * (lo + hi), half = 1e-3 * std::max(1.0, std::abs(centre));
    lo = centre - half;
    hi = centre + half;
  }
  const double d0 = domainLo(), width = domainHi() - d0;
  for (auto& p : out.points) p.x = width > 0.0 ? lo + (p.x - d0) / width * (hi - lo) : lo;
  return out;
}

Status TransferFunction::validate() const {
  if (points.empty()) return Error{"transfer function '" + name + "': expected at least one point, found none"};
  for (size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    std::ostringstream where;
    where << "transfer function '" << name << "', point " << i << " (x = " << p.x << "): ";
    if (!std::isfinite(p.x)) return Error{where.str() + "expected a finite x"};
    if (i > 0 && p.x < points[i - 1].x)
      return Error{where.str() + "expected x >= the previous point's x (points sorted)"};
    for (double c : {p.r, p.g, p.b, p.a})
      if (!(c >= 0.0 && c <= 1.0))
        return Error{where.str() + "expected every channel in [0, 1]"};
  }
  if (!(referenceStep >= 0.0) || !std::isfinite(referenceStep))
    return Error{"transfer function '" + name + "': expected referenceStep >= 0"};
  return Ok{};
}

namespace {

/// The seed's three bands, each a plateau with hard edges, over a grey floor of opacity
/// `floor` (0: transparent outside the bands).
TransferFunction threeBands(const char* name, double floor) {
  TransferFunction tf;
  tf.name = name;
  tf.rescale = false;
  const double grey = 0.8;
  if (floor > 0.0) tf.points.push_back({-1.0, grey, grey, grey, floor});
  auto band = [&](double lo, double hi, double r, double g, double b, double a) {
    // Outside the band: the floor's grey, or (no floor) the band's own colour at opacity 0.
    const TransferFunctionPoint edge =
        floor > 0.0 ? TransferFunctionPoint{0.0, grey, grey, grey, floor}
                    : TransferFunctionPoint{0.0, r, g, b, 0.0};
    tf.points.push_back({lo, edge.r, edge.g, edge.b, edge.a});
    tf.points.push_back({lo, r, g, b, a});
    tf.points.push_back({hi, r, g, b, a});
    tf.points.push_back({hi, edge.r, edge.g, edge.b, edge.a});
  };
  band(-0.184, -0.130, 1.0, 0.0, 0.0, 0.15);
  band(0.017, 0.044, 0.0, 1.0, 0.0, 0.15);
  band(0.236, 0.263, 0.0, 0.0, 1.0, 0.15);
  if (floor > 0.0) tf.points.push_back({1.0, grey, grey, grey, floor});
  return tf;
}

}  // namespace

TransferFunction threeBandPreset() { return threeBands("three-band", 0.0); }

TransferFunction threeBandContextPreset() {
  return threeBands("three-band-context", kContextOpacity);
}

TransferFunction coolWarmPreset() {
  TransferFunction tf;
  tf.name = "cool-warm";
  tf.rescale = true;
  // Moreland, "Diverging Color Maps for Scientific Visualization" (2009), sampled at 5 points.
  const double c[5][3] = {{0.2298, 0.2987, 0.7537},
                          {0.5543, 0.6901, 0.9955},
                          {0.8654, 0.8654, 0.8654},
                          {0.9567, 0.5980, 0.4773},
                          {0.7057, 0.0156, 0.1502}};
  for (int i = 0; i < 5; ++i) {
    const double x = i / 4.0;
    tf.points.push_back({x, c[i][0], c[i][1], c[i][2], 0.02 + 0.13 * x});
  }
  return tf;
}

TransferFunction viridisPreset() {
  TransferFunction tf;
  tf.name = "viridis";
  tf.rescale = true;
  const double c[5][3] = {{0.267, 0.005, 0.329},
                          {0.229, 0.322, 0.546},
                          {0.128, 0.567, 0.551},
                          {0.369, 0.789, 0.383},
                          {0.993, 0.906, 0.144}};
  for (int i = 0; i < 5; ++i) {
    const double x = i / 4.0;
    tf.points.push_back({x, c[i][0], c[i][1], c[i][2], 0.02 + 0.13 * x});
  }
  return tf;
}

std::vector<std::string> transferFunctionPresetNames() {
  return {"three-band", "three-band-context", "cool-warm", "viridis"};
}

Result<TransferFunction> transferFunctionPreset(const std::string& name) {
  if (name == "three-band") return threeBandPreset();
  if (name == "three-band-context") return threeBandContextPreset();
  if (name == "cool-warm") return coolWarmPreset();
  if (name == "viridis") return viridisPreset();
  std::string known;
  for (const auto& n : transferFunctionPresetNames()) known += (known.empty() ? "" : ", ") + n;
  return Error{"unknown transfer function preset '" + name + "'; expected one of: " + known};
}

}  // namespace xiray
