#include "tools/bench_plot.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

namespace xiray {

namespace {

constexpr int kGlyphWidth = 5, kGlyphHeight = 7;

/// One glyph: 7 rows of 5 pixels, '#' = ink, row 0 at the top.
struct Glyph {
  char c;
  const char* rows;  ///< 35 characters
};

// clang-format off
constexpr Glyph kFont[] = {
  {'A', ".###." "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
  {'B', "####." "#...#" "#...#" "####." "#...#" "#...#" "####."},
  {'C', ".###." "#...#" "#...." "#...." "#...." "#...#" ".###."},
  {'D', "####." "#...#" "#...#" "#...#" "#...#" "#...#" "####."},
  {'E', "#####" "#...." "#...." "####." "#...." "#...." "#####"},
  {'F', "#####" "#...." "#...." "####." "#...." "#...." "#...."},
  {'G', ".###." "#...#" "#...." "#.###" "#...#" "#...#" ".####"},
  {'H', "#...#" "#...#" "#...#" "#####" "#...#" "#...#" "#...#"},
  {'I', ".###." "..#.." "..#.." "..#.." "..#.." "..#.." ".###."},
  {'J', "..###" "...#." "...#." "...#." "...#." "#..#." ".##.."},
  {'K', "#...#" "#..#." "#.#.." "##..." "#.#.." "#..#." "#...#"},
  {'L', "#...." "#...." "#...." "#...." "#...." "#...." "#####"},
  {'M', "#...#" "##.##" "#.#.#" "#.#.#" "#...#" "#...#" "#...#"},
  {'N', "#...#" "#...#" "##..#" "#.#.#" "#..##" "#...#" "#...#"},
  {'O', ".###." "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
  {'P', "####." "#...#" "#...#" "####." "#...." "#...." "#...."},
  {'Q', ".###." "#...#" "#...#" "#...#" "#.#.#" "#..#." ".##.#"},
  {'R', "####." "#...#" "#...#" "####." "#.#.." "#..#." "#...#"},
  {'S', ".####" "#...." "#...." ".###." "....#" "....#" "####."},
  {'T', "#####" "..#.." "..#.." "..#.." "..#.." "..#.." "..#.."},
  {'U', "#...#" "#...#" "#...#" "#...#" "#...#" "#...#" ".###."},
  {'V', "#...#" "#...#" "#...#" "#...#" "#...#" ".#.#." "..#.."},
  {'W', "#...#" "#...#" "#...#" "#.#.#" "#.#.#" "#.#.#" ".#.#."},
  {'X', "#...#" "#...#" ".#.#." "..#.." ".#.#." "#...#" "#...#"},
  {'Y', "#...#" "#...#" ".#.#." "..#.." "..#.." "..#.." "..#.."},
  {'Z', "#####" "....#" "...#." "..#.." ".#..." "#...." "#####"},
  {'0', ".###." "#...#" "#..##" "#.#.#" "##..#" "#...#" ".###."},
  {'1', "..#.." ".##.." "..#.." "..#.." "..#.." "..#.." ".###."},
  {'2', ".###." "#...#" "....#" "...#." "..#.." ".#..." "#####"},
  {'3', "#####" "...#." "..#.." "...#." "....#" "#...#" ".###."},
  {'4', "...#." "..##." ".#.#." "#..#." "#####" "...#." "...#."},
  {'5', "#####" "#...." "####." "....#" "....#" "#...#" ".###."},
  {'6', "..##." ".#..." "#...." "####." "#...#" "#...#" ".###."},
  {'7', "#####" "....#" "...#." "..#.." ".#..." ".#..." ".#..."},
  {'8', ".###." "#...#" "#...#" ".###." "#...#" "#...#" ".###."},
  {'9', ".###." "#...#" "#...#" ".####" "....#" "...#." ".##.."},
  {' ', "....." "....." "....." "....." "....." "....." "....."},
  {'.', "....." "....." "....." "....." "....." ".##.." ".##.."},
  {',', "....." "....." "....." "....." ".##.." "..#.." ".#..."},
  {':', "....." ".##.." ".##.." "....." ".##.." ".##.." "....."},
  {'-', "....." "....." "....." "#####" "....." "....." "....."},
  {'+', "....." "..#.." "..#.." "#####" "..#.." "..#.." "....."},
  {'(', "...#." "..#.." ".#..." ".#..." ".#..." "..#.." "...#."},
  {')', ".#..." "..#.." "...#." "...#." "...#." "..#.." ".#..."},
  {'[', ".###." ".#..." ".#..." ".#..." ".#..." ".#..." ".###."},
  {']', ".###." "...#." "...#." "...#." "...#." "...#." ".###."},
  {'/', "....." "....#" "...#." "..#.." ".#..." "#...." "....."},
  {'%', "##..." "##..#" "...#." "..#.." ".#..." "#..##" "...##"},
  {'=', "....." "....." "#####" "....." "#####" "....." "....."},
  {'<', "...#." "..#.." ".#..." "#...." ".#..." "..#.." "...#."},
  {'>', ".#..." "..#.." "...#." "....#" "...#." "..#.." ".#..."},
  {'_', "....." "....." "....." "....." "....." "....." "#####"},
  {'^', "..#.." ".#.#." "#...#" "....." "....." "....." "....."},
  {'*', "....." "..#.." "#.#.#" ".###." "#.#.#" "..#.." "....."},
  {'|', "..#.." "..#.." "..#.." "..#.." "..#.." "..#.." "..#.."},
  {'\'', "..#.." "..#.." ".#..." "....." "....." "....." "....."},
  {'?', ".###." "#...#" "....#" "...#." "..#.." "....." "..#.."},
};
// clang-format on

const Glyph* findGlyph(char c) {
  const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (const Glyph& g : kFont)
    if (g.c == u) return &g;
  return nullptr;
}

void setPixel(Image& image, int x, int y, Rgba colour) {
  if (x < 0 || y < 0 || x >= image.width() || y >= image.height()) return;
  image.at(x, y) = colour;
}

void fillRect(Image& image, int x0, int y0, int x1, int y1, Rgba colour) {
  for (int y = std::max(0, y0); y <= std::min(image.height() - 1, y1); ++y)
    for (int x = std::max(0, x0); x <= std::min(image.width() - 1, x1); ++x)
      image.at(x, y) = colour;
}

/// A line of the given thickness (a disc of that diameter stamped along a DDA walk).
void drawLine(Image& image, double x0, double y0, double x1, double y1, double thickness,
              Rgba colour) {
  const double length = std::hypot(x1 - x0, y1 - y0);
  const int steps = std::max(1, static_cast<int>(std::ceil(length * 2.0)));
  const double r = 0.5 * thickness;
  const int ri = static_cast<int>(std::ceil(r));
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    const double cx = x0 + t * (x1 - x0), cy = y0 + t * (y1 - y0);
    for (int dy = -ri; dy <= ri; ++dy)
      for (int dx = -ri; dx <= ri; ++dx) {
        const int px = static_cast<int>(std::lround(cx)) + dx;
        const int py = static_cast<int>(std::lround(cy)) + dy;
        if (std::hypot(px - cx, py - cy) <= r + 0.25) setPixel(image, px, py, colour);
      }
  }
}

/// Marker shapes, by series index: square, circle, triangle, diamond, cross, plus.
void drawMarker(Image& image, double cx, double cy, int shape, int size, Rgba colour) {
  const int s = size;
  const int x = static_cast<int>(std::lround(cx)), y = static_cast<int>(std::lround(cy));
  switch (shape % 6) {
    case 0: fillRect(image, x - s, y - s, x + s, y + s, colour); break;
    case 1:
      for (int dy = -s; dy <= s; ++dy)
        for (int dx = -s; dx <= s; ++dx)
          if (dx * dx + dy * dy <= s * s + s) setPixel(image, x + dx, y + dy, colour);
      break;
    case 2:
      for (int dy = -s; dy <= s; ++dy) {
        const int half = (dy + s) / 2;
        for (int dx = -half; dx <= half; ++dx) setPixel(image, x + dx, y + dy, colour);
      }
      break;
    case 3:
      for (int dy = -s; dy <= s; ++dy)
        for (int dx = -s; dx <= s; ++dx)
          if (std::abs(dx) + std::abs(dy) <= s) setPixel(image, x + dx, y + dy, colour);
      break;
    case 4:
      drawLine(image, x - s, y - s, x + s, y + s, 2.5, colour);
      drawLine(image, x - s, y + s, x + s, y - s, 2.5, colour);
      break;
    default:
      fillRect(image, x - s, y - 1, x + s, y + 1, colour);
      fillRect(image, x - 1, y - s, x + 1, y + s, colour);
      break;
  }
}

Rgba seriesColour(size_t i) {
  static constexpr Rgba palette[] = {
      {0.00f, 0.45f, 0.70f, 1.0f}, {0.84f, 0.37f, 0.00f, 1.0f}, {0.00f, 0.62f, 0.45f, 1.0f},
      {0.80f, 0.47f, 0.65f, 1.0f}, {0.35f, 0.35f, 0.35f, 1.0f}, {0.90f, 0.62f, 0.00f, 1.0f},
      {0.34f, 0.71f, 0.91f, 1.0f}, {0.60f, 0.10f, 0.10f, 1.0f}};
  return palette[i % (sizeof(palette) / sizeof(palette[0]))];
}

/// A mapping of data values onto a pixel interval.
struct AxisMap {
  AxisScale scale = AxisScale::Linear;
  double lo = 0.0, hi = 1.0;  ///< in data units
  double p0 = 0.0, p1 = 1.0;  ///< pixels of lo and hi

  double transform(double v) const { return scale == AxisScale::Log ? std::log10(v) : v; }
  double toPixel(double v) const {
    const double a = transform(lo), b = transform(hi);
    return p0 + (transform(v) - a) / (b - a) * (p1 - p0);
  }
  bool usable(double v) const { return std::isfinite(v) && (scale == AxisScale::Linear || v > 0); }
};

/// The range and ticks of one axis from its data and requested ticks.
void chooseRange(const PlotAxis& axis, const std::vector<double>& data, AxisMap& map,
                 std::vector<double>& ticks, std::vector<double>& minorTicks) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : data)
    if (map.usable(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  for (double t : axis.ticks)
    if (map.usable(t)) {
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
  ticks.clear();
  minorTicks.clear();
  if (map.scale == AxisScale::Log) {
    if (!axis.ticks.empty()) {
      // Explicit ticks: a margin of a fifth of a decade-ish around them.
      const double margin = std::max(0.08, 0.06 * std::log10(hi / lo));
      map.lo = lo / std::pow(10.0, margin);
      map.hi = hi * std::pow(10.0, margin);
      for (double t : axis.ticks)
        if (map.usable(t)) ticks.push_back(t);
      return;
    }
    double a = std::floor(std::log10(lo)), b = std::ceil(std::log10(hi));
    if (b <= a) b = a + 1;
    map.lo = std::pow(10.0, a);
    map.hi = std::pow(10.0, b);
    for (double e = a; e <= b + 0.5; e += 1.0) {
      ticks.push_back(std::pow(10.0, e));
      if (e < b)
        for (int m = 2; m <= 9; ++m) minorTicks.push_back(m * std::pow(10.0, e));
    }
    return;
  }
  if (!(hi > lo)) {
    const double pad = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  if (!axis.ticks.empty()) {
    const double margin = 0.05 * (hi - lo);
    map.lo = lo - margin;
    map.hi = hi + margin;
    for (double t : axis.ticks)
      if (map.usable(t)) ticks.push_back(t);
    return;
  }
  const double rough = (hi - lo) / 6.0;
  const double decade = std::pow(10.0, std::floor(std::log10(rough)));
  double step = decade;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= rough) {
      step = m * decade;
      break;
    }
  map.lo = std::floor(lo / step) * step;
  map.hi = std::ceil(hi / step) * step;
  for (double t = map.lo; t <= map.hi + 0.5 * step; t += step)
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
}

}  // namespace

bool fontHasGlyph(char c) { return findGlyph(c) != nullptr; }

int textWidth(const std::string& text, int scale) {
  if (text.empty()) return 0;
  return static_cast<int>(text.size()) * (kGlyphWidth + 1) * scale - scale;
}

void drawText(Image& image, int x, int y, const std::string& text, int scale, Rgba colour,
              bool vertical) {
  static const Glyph* const unknown = findGlyph('?');
  int pen = 0;
  for (char c : text) {
    const Glyph* g = findGlyph(c);
    if (!g) g = unknown;
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < kGlyphWidth; ++col) {
        if (g->rows[row * kGlyphWidth + col] != '#') continue;
        for (int sy = 0; sy < scale; ++sy)
          for (int sx = 0; sx < scale; ++sx) {
            const int u = pen + col * scale + sx;  // along the text
            const int v = row * scale + sy;        // down the glyph
            if (vertical)
              setPixel(image, x + v, y - u, colour);
            else
              setPixel(image, x + u, y + v, colour);
          }
      }
    pen += (kGlyphWidth + 1) * scale;
  }
}

std::string formatTickLabel(double value) {
  char text[32];
  const double a = std::abs(value);
  if (a >= 1.0 && a < 1e7 && std::abs(value - std::round(value)) <= 1e-9 * a)
    std::snprintf(text, sizeof(text), "%.0f", value);
  else if (a >= 1e-3)
    std::snprintf(text, sizeof(text), "%.3g", value);
  else
    std::snprintf(text, sizeof(text), "%.2g", value);
  return text;
}

Result<Image> renderPlot(const std::vector<PlotSeries>& series, const PlotOptions& options) {
  if (options.width < 200 || options.height < 150)
    return Error{"plot '" + options.title + "': expected a canvas of at least 200x150 pixels, "
                 "found " + std::to_string(options.width) + "x" + std::to_string(options.height)};
  const int ts = std::max(1, options.textScale);
  AxisMap xm, ym;
  xm.scale = options.x.scale;
  ym.scale = options.y.scale;
  std::vector<double> xs, ys;
  size_t drawable = 0;
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size())
      return Error{"plot '" + options.title + "': series '" + s.label + "' has " +
                   std::to_string(s.x.size()) + " x values but " + std::to_string(s.y.size()) +
                   " y values"};
    for (size_t i = 0; i < s.x.size(); ++i)
      if (xm.usable(s.x[i]) && ym.usable(s.y[i])) {
        xs.push_back(s.x[i]);
        ys.push_back(s.y[i]);
        ++drawable;
      }
  }
  if (drawable == 0)
    return Error{"plot '" + options.title + "': no series has a point that can be drawn (finite, "
                 "and positive on a log axis)"};
  std::vector<double> xTicks, yTicks, xMinor, yMinor;
  chooseRange(options.x, xs, xm, xTicks, xMinor);
  chooseRange(options.y, ys, ym, yTicks, yMinor);

  const Rgba white{1, 1, 1, 1}, black{0, 0, 0, 1}, grid{0.88f, 0.88f, 0.88f, 1},
      minorGrid{0.95f, 0.95f, 0.95f, 1};
  Image image(options.width, options.height, white);
  const int glyphH = kGlyphHeight * ts;
  size_t longestY = 0;
  for (double t : yTicks) longestY = std::max(longestY, formatTickLabel(t).size());
  const int left = glyphH + 3 * ts + textWidth(std::string(longestY, '0'), ts) + 6 * ts;
  const int right = options.width - 6 * ts;
  const int top = options.title.empty() ? 4 * ts : glyphH + 8 * ts;
  const int bottom = options.height - (2 * glyphH + 10 * ts);
  if (right - left < 60 || bottom - top < 60)
    return Error{"plot '" + options.title + "': the canvas is too small for its labels"};
  xm.p0 = left;
  xm.p1 = right;
  ym.p0 = bottom;
  ym.p1 = top;

  for (double t : xMinor)
    if (t > xm.lo && t < xm.hi) {
      const int px = static_cast<int>(std::lround(xm.toPixel(t)));
      fillRect(image, px, top, px, bottom, minorGrid);
    }
  for (double t : yMinor)
    if (t > ym.lo && t < ym.hi) {
      const int py = static_cast<int>(std::lround(ym.toPixel(t)));
      fillRect(image, left, py, right, py, minorGrid);
    }
  for (double t : xTicks) {
    const int px = static_cast<int>(std::lround(xm.toPixel(t)));
    fillRect(image, px, top, px, bottom, grid);
    fillRect(image, px, bottom, px, bottom + 3 * ts, black);
    const std::string label = formatTickLabel(t);
    drawText(image, px - textWidth(label, ts) / 2, bottom + 5 * ts, label, ts, black);
  }
  for (double t : yTicks) {
    const int py = static_cast<int>(std::lround(ym.toPixel(t)));
    fillRect(image, left, py, right, py, grid);
    fillRect(image, left - 3 * ts, py, left, py, black);
    const std::string label = formatTickLabel(t);
    drawText(image, left - 5 * ts - textWidth(label, ts), py - glyphH / 2, label, ts, black);
  }
  // The frame.
  fillRect(image, left, top, right, top, black);
  fillRect(image, left, bottom, right, bottom, black);
  fillRect(image, left, top, left, bottom, black);
  fillRect(image, right, top, right, bottom, black);
  // Labels and title.
  if (!options.title.empty())
    drawText(image, (left + right - textWidth(options.title, ts)) / 2, 3 * ts, options.title, ts,
             black);
  drawText(image, (left + right - textWidth(options.x.label, ts)) / 2,
           options.height - glyphH - 3 * ts, options.x.label, ts, black);
  drawText(image, 2 * ts, (top + bottom + textWidth(options.y.label, ts)) / 2, options.y.label,
           ts, black, true);

  // Series: lines, then markers on top.
  const double thickness = 1.0 + ts;
  for (size_t si = 0; si < series.size(); ++si) {
    const PlotSeries& s = series[si];
    const size_t style = s.style >= 0 ? static_cast<size_t>(s.style) : si;
    const Rgba colour = seriesColour(style);
    bool havePrevious = false;
    double px = 0, py = 0;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!xm.usable(s.x[i]) || !ym.usable(s.y[i])) {
        havePrevious = false;
        continue;
      }
      const double qx = xm.toPixel(s.x[i]), qy = ym.toPixel(s.y[i]);
      if (options.lines && havePrevious) drawLine(image, px, py, qx, qy, thickness, colour);
      px = qx;
      py = qy;
      havePrevious = true;
    }
    for (size_t i = 0; i < s.x.size(); ++i)
      if (xm.usable(s.x[i]) && ym.usable(s.y[i]))
        drawMarker(image, xm.toPixel(s.x[i]), ym.toPixel(s.y[i]), static_cast<int>(style),
                   2 * ts, colour);
  }

  // Legend: on a white box in the corner of the frame that covers the fewest points.
  if (!series.empty()) {
    int widest = 0;
    for (const PlotSeries& s : series) widest = std::max(widest, textWidth(s.label, ts));
    const int lineH = glyphH + 4 * ts;
    const int boxW = 20 * ts + widest + 6 * ts;
    const int boxH = static_cast<int>(series.size()) * lineH + 4 * ts;
    const int corners[4][2] = {{left + 6 * ts, top + 6 * ts},
                               {right - 6 * ts - boxW, top + 6 * ts},
                               {left + 6 * ts, bottom - 6 * ts - boxH},
                               {right - 6 * ts - boxW, bottom - 6 * ts - boxH}};
    int bx = corners[0][0], by = corners[0][1];
    size_t fewest = std::numeric_limits<size_t>::max();
    for (const auto& corner : corners) {
      size_t covered = 0;
      const int margin = 4 * ts;
      for (size_t i = 0; i < xs.size(); ++i) {
        const double qx = xm.toPixel(xs[i]), qy = ym.toPixel(ys[i]);
        if (qx >= corner[0] - margin && qx <= corner[0] + boxW + margin &&
            qy >= corner[1] - margin && qy <= corner[1] + boxH + margin)
          ++covered;
      }
      if (covered < fewest) {
        fewest = covered;
        bx = corner[0];
        by = corner[1];
      }
    }
    fillRect(image, bx, by, bx + boxW, by + boxH, white);
    fillRect(image, bx, by, bx + boxW, by, black);
    fillRect(image, bx, by + boxH, bx + boxW, by + boxH, black);
    fillRect(image, bx, by, bx, by + boxH, black);
    fillRect(image, bx + boxW, by, bx + boxW, by + boxH, black);
    for (size_t si = 0; si < series.size(); ++si) {
      const int cy = by + 2 * ts + static_cast<int>(si) * lineH + lineH / 2;
      const int style = series[si].style >= 0 ? series[si].style : static_cast<int>(si);
      const Rgba colour = seriesColour(static_cast<size_t>(style));
      if (options.lines) drawLine(image, bx + 3 * ts, cy, bx + 15 * ts, cy, thickness, colour);
      drawMarker(image, bx + 9 * ts, cy, style, 2 * ts, colour);
      drawText(image, bx + 20 * ts, cy - glyphH / 2, series[si].label, ts, black);
    }
  }
  return image;
}

}  // namespace xiray
