#pragma once
/// An RGBA float image held in memory (no I/O; formats/image_io.h reads and writes it).
/// Row 0 is the top row. Colour channels are linear values in [0, 1] for rendered images,
/// alpha is the accumulated opacity A of the rendering integral (core/integral.h).

#include <array>
#include <vector>

#include "core/check.h"

namespace xiray {

/// One RGBA pixel.
struct Rgba {
  float r = 0.0f, g = 0.0f, b = 0.0f, a = 0.0f;
  bool operator==(const Rgba&) const = default;
};

/// Paints an opaque colour (r, g, b) over `p` at `opacity` in [0, 1]: the colour moves towards
/// it by that fraction and the alpha becomes a + (1 − a)·opacity (the overlays' blend:
/// core/edges.h, runtime/surface_renderer.h).
inline void blendOver(Rgba& p, float r, float g, float b, float opacity) {
  p.r += opacity * (r - p.r);
  p.g += opacity * (g - p.g);
  p.b += opacity * (b - p.b);
  p.a += opacity * (1.0f - p.a);
}

class Image {
 public:
  Image() = default;
  /// A width × height image filled with `fill`.
  Image(int width, int height, Rgba fill = {});

  int width() const { return width_; }
  int height() const { return height_; }
  size_t pixelCount() const { return static_cast<size_t>(width_) * height_; }
  bool empty() const { return pixelCount() == 0; }

  Rgba& at(int x, int y) {
    XIRAY_DCHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    return pixels_[static_cast<size_t>(y) * width_ + x];
  }
  const Rgba& at(int x, int y) const {
    XIRAY_DCHECK(x >= 0 && x < width_ && y >= 0 && y < height_);
    return pixels_[static_cast<size_t>(y) * width_ + x];
  }
  /// Channel c (0 = r, 1 = g, 2 = b, 3 = a) of pixel (x, y).
  float channel(int x, int y, int c) const;

  const std::vector<Rgba>& pixels() const { return pixels_; }
  std::vector<Rgba>& pixels() { return pixels_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<Rgba> pixels_;
};

/// Difference metrics of two images of equal size over the colour channels (r, g, b).
struct ImageDifference {
  double rmse = 0.0;          ///< root mean square of the per-channel differences
  double psnr = 0.0;          ///< 20·log10(1 / rmse) in dB (peak 1); +inf for equal images
  double maxAbsError = 0.0;   ///< largest per-channel |A − B|
  /// Fraction of pixels whose largest per-channel |A − B| exceeds the threshold.
  double fractionAboveThreshold = 0.0;
  double threshold = 0.0;
};

/// Compares a and b (same size required: a bug otherwise; callers check sizes first).
/// `includeAlpha` adds the alpha channel to every metric.
ImageDifference compareImages(const Image& a, const Image& b, double threshold,
                              bool includeAlpha = false);

/// A heatmap of max-channel |A − B| scaled by 1 / scale (values ≥ scale saturate): black →
/// blue → magenta → red → yellow → white. Opaque. scale > 0.
Image differenceHeatmap(const Image& a, const Image& b, double scale);

/// The heatmap colour of t ∈ [0, 1] (clamped).
Rgba heatColour(double t);

}  // namespace xiray
