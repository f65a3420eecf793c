#pragma once
/// The transfer-function editor of xiray-view (Dear ImGui): RGBA control points dragged over
/// a histogram of the rendered field, presets, load and save (formats/json_io.h).
///
/// The canvas spans the field's value range; x is the field value, y the opacity a. A
/// function with rescale = true is shown stretched onto the range, and turned into field
/// values (rescaledTo) on its first edit. Left-drag moves a point, a double click adds one,
/// a right click removes one (two stay at least); the selected point's colour, value and
/// opacity are edited below the canvas.

#include <string>
#include <vector>

#include "core/field.h"
#include "core/model.h"
#include "core/transfer_function.h"

namespace xiray {

/// Counts of field values in `bins` equal bins over [lo, hi], from an n³ lattice of ξ points
/// per element (cell centres; values outside [lo, hi] go to the end bins; undefined samples
/// are skipped). Unweighted by element volume.
std::vector<double> fieldHistogram(const Model& model, const ScalarFieldRef& field, double lo,
                                   double hi, int bins, int samplesPerAxis = 6);

class TransferFunctionEditor {
 public:
  /// Sets the field's range and histogram (after a field change).
  void setField(double lo, double hi, std::vector<double> histogram);
  /// Draws the editor into the current ImGui window; true when `tf` changed.
  bool draw(TransferFunction& tf);
  /// Selects a control point (the script's select-point), -1 = none.
  void select(int index) { selected_ = index; }
  /// A message for the panel (load/save result), empty when none.
  const std::string& message() const { return message_; }

 private:
  double lo_ = 0.0, hi_ = 1.0;
  std::vector<double> histogram_;
  int selected_ = -1;
  int dragging_ = -1;
  std::string path_ = "transfer-function.json";
  std::string message_;
};

}  // namespace xiray
