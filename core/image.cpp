#include "core/image.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace xiray {

Image::Image(int width, int height, Rgba fill)
    : width_(width), height_(height), pixels_(static_cast<size_t>(width) * height, fill) {
  XIRAY_CHECK(width >= 0 && height >= 0);
}

float Image::channel(int x, int y, int c) const {
  const Rgba& p = at(x, y);
  switch (c) {
    case 0: return p.r;
    case 1: return p.g;
    case 2: return p.b;
    default: return p.a;
  }
}

ImageDifference compareImages(const Image& a, const Image& b, double threshold,
                              bool includeAlpha) {
  XIRAY_CHECK(a.width() == b.width() && a.height() == b.height());
  const int channels = includeAlpha ? 4 : 3;
  ImageDifference d;
  d.threshold = threshold;
  double sumSquares = 0.0;
  size_t above = 0;
  for (size_t i = 0; i < a.pixelCount(); ++i) {
    const Rgba& pa = a.pixels()[i];
    const Rgba& pb = b.pixels()[i];
    const double diffs[4] = {double(pa.r) - pb.r, double(pa.g) - pb.g, double(pa.b) - pb.b,
                             double(pa.a) - pb.a};
    double pixelMax = 0.0;
    for (int c = 0; c < channels; ++c) {
      sumSquares += diffs[c] * diffs[c];
      pixelMax = std::max(pixelMax, std::abs(diffs[c]));
    }
    d.maxAbsError = std::max(d.maxAbsError, pixelMax);
    if (pixelMax > threshold) ++above;
  }
  const double n = static_cast<double>(a.pixelCount()) * channels;
  d.rmse = n > 0 ? std::sqrt(sumSquares / n) : 0.0;
  d.psnr = d.rmse > 0 ? 20.0 * std::log10(1.0 / d.rmse) : std::numeric_limits<double>::infinity();
  d.fractionAboveThreshold = a.pixelCount() ? double(above) / a.pixelCount() : 0.0;
  return d;
}

Rgba heatColour(double t) {
  // Not a number (a NaN pixel in either image) is drawn as the largest error, white.
  t = std::isnan(t) ? 1.0 : std::clamp(t, 0.0, 1.0);
  // Piecewise-linear through black, blue, magenta, red, yellow, white at equal spacing.
  static constexpr float kStops[6][3] = {{0, 0, 0}, {0, 0, 1}, {1, 0, 1},
                                         {1, 0, 0}, {1, 1, 0}, {1, 1, 1}};
  const double x = t * 5.0;
  const int i = std::min(4, static_cast<int>(x));
  const float f = static_cast<float>(x - i);
  Rgba c;
  c.r = kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]);
  c.g = kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]);
  c.b = kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2]);
  c.a = 1.0f;
  return c;
}

Image differenceHeatmap(const Image& a, const Image& b, double scale) {
  XIRAY_CHECK(a.width() == b.width() && a.height() == b.height());
  XIRAY_CHECK(scale > 0.0);
  Image out(a.width(), a.height());
  for (size_t i = 0; i < a.pixelCount(); ++i) {
    const Rgba& pa = a.pixels()[i];
    const Rgba& pb = b.pixels()[i];
    const double m = std::max({std::abs(double(pa.r) - pb.r), std::abs(double(pa.g) - pb.g),
                               std::abs(double(pa.b) - pb.b)});
    out.pixels()[i] = heatColour(m / scale);
  }
  return out;
}

}  // namespace xiray
