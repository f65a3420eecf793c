#pragma once
/// Transfer functions (docs/design.md §6): piecewise-linear RGBA over field values.
///
/// Control points (x, r, g, b, a) are sorted by x (non-decreasing; two points with the same x
/// make a step). Below the first point and above the last the end values hold (as in
/// ParaView). Colours are linear in [0, 1]; a is the opacity of one *reference step* Δref
/// (world units) and is corrected to the actual step by α' = 1 − (1 − α)^(Δ/Δref)
/// (core/integral.h). The JSON format is in docs/transfer-functions.md.
/// GLSL twin of TransferFunction::lookup: shaders/transfer_function.glsl.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/result.h"

namespace xiray {

struct TransferFunctionPoint {
  double x = 0.0;
  double r = 0.0, g = 0.0, b = 0.0, a = 0.0;
  bool operator==(const TransferFunctionPoint&) const = default;
};

class TransferFunction {
 public:
  std::string name;
  /// Sorted by x. At least one point for a usable function.
  std::vector<TransferFunctionPoint> points;
  /// True: the points describe a shape, to be stretched onto the rendered field's range
  /// before use (smooth colour maps, ParaView presets). False: x are field values (three-band).
  bool rescale = false;
  /// World length that `a` refers to; 0 = the renderer's default (bounding-box diagonal / 512).
  double referenceStep = 0.0;

  bool operator==(const TransferFunction&) const = default;

  /// RGBA at field value v (colour in rgba[0..2], opacity per reference step in rgba[3]).
  /// NaN gives transparent black. Never allocates.
  Eigen::Vector4d lookup(double v) const;
  /// Smallest and largest x.
  double domainLo() const;
  double domainHi() const;
  /// A copy with x mapped affinely from [domainLo, domainHi] onto [lo, hi] (rescale = false
  /// afterwards). A one-point or zero-width function maps every point to lo. A zero-width
  /// range (a constant field) is widened to its centre ± 1e-3·max(1, |centre|), so that the
  /// value gets the function's middle, not whichever side of a stack of steps rounding picks.
  TransferFunction rescaledTo(double lo, double hi) const;
  /// Checks that there is at least one point, x are finite and sorted, channels in [0, 1],
  /// and referenceStep >= 0. The message names the offending point.
  Status validate() const;
};

/// The seed's Figure 8 preset (Liu et al. 2012): red on [−0.184, −0.130], green on
/// [0.017, 0.044], blue on [0.236, 0.263], transparent elsewhere. Field values, no rescale.
TransferFunction threeBandPreset();
/// The three bands over a faint grey context layer: every other value has opacity
/// kContextOpacity, so the whole model shows as a translucent shell around the bands (the
/// demo's preset). Field values in [−1, 1], no rescale.
TransferFunction threeBandContextPreset();
inline constexpr double kContextOpacity = 0.004;
/// Moreland's cool-warm diverging map on [0, 1] with a linear opacity ramp, rescaled onto
/// the field range.
TransferFunction coolWarmPreset();
/// Viridis on [0, 1] (5-point approximation) with a linear opacity ramp, rescaled.
TransferFunction viridisPreset();
/// Names accepted by transferFunctionPreset.
std::vector<std::string> transferFunctionPresetNames();
/// A preset by name ("three-band", "three-band-context", "cool-warm", "viridis"); the error
/// lists the names.
Result<TransferFunction> transferFunctionPreset(const std::string& name);

}  // namespace xiray
