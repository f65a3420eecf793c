#pragma once
/// Small line plots for xiray-bench (time per frame against resolution, error against time):
/// axes with linear or log10 scales and ticks, one polyline with markers per series, a legend
/// (in the corner that hides the fewest points)
/// and labels in a built-in 5×7 bitmap font (upper case, digits and common punctuation; lower
/// case is drawn as upper case, other characters as '?'). Drawn into a core/image.h Image,
/// written as PNG by formats/image_io.h.

#include <string>
#include <vector>

#include "core/image.h"
#include "core/result.h"

namespace xiray {

enum class AxisScale { Linear, Log };

struct PlotAxis {
  std::string label;
  AxisScale scale = AxisScale::Linear;
  /// Tick positions with labels; empty = automatic (decades on a log axis, 1-2-5 steps on a
  /// linear one). The range covers the data and these ticks.
  std::vector<double> ticks;
};

/// One line of a plot: points (x[i], y[i]) joined in order. Points that are not finite, or
/// not positive on a log axis, are left out (and break the line).
struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  /// Colour and marker index (so that one mode looks the same in several plots); -1 = the
  /// series' position in the list.
  int style = -1;
};

struct PlotOptions {
  std::string title;
  PlotAxis x, y;
  int width = 800, height = 560;  ///< pixels
  int textScale = 2;              ///< font pixel size: the 5×7 glyphs are drawn textScale× larger
  bool lines = true;              ///< join the points; false = markers only
};

/// Renders the plot. Fails when no series has a drawable point, when x and y of a series
/// differ in length, or when the canvas is smaller than 200×150.
Result<Image> renderPlot(const std::vector<PlotSeries>& series, const PlotOptions& options);

/// Draws `text` with its top-left corner at (x, y) in the bitmap font, each glyph pixel a
/// scale×scale block; `vertical` draws it rotated a quarter turn anticlockwise (reading bottom
/// to top, (x, y) then being the bottom-left corner). Pixels outside the image are clipped.
void drawText(Image& image, int x, int y, const std::string& text, int scale, Rgba colour,
              bool vertical = false);
/// Width in pixels of `text` drawn at `scale` (6·scale per character, less one column).
int textWidth(const std::string& text, int scale);
/// Whether the bitmap font has a glyph for `c` (after mapping lower case to upper case).
bool fontHasGlyph(char c);

/// A tick label: whole numbers below 10^7 as integers ("1000"), others with up to 3
/// significant digits ("0.01", "2.5"), below 10^-3 in exponent form ("1e-05").
std::string formatTickLabel(double value);

}  // namespace xiray
