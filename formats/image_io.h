#pragma once
/// Image files (docs/design.md §6 "Output").
///
/// - PNG: 8-bit RGBA via libpng. Channels are clamped to [0, 1] and quantised as
///   round(255·v); no gamma curve is applied (values are written as rendered). Reading accepts
///   any PNG libpng can expand (grey, palette, 16-bit) and returns RGBA in [0, 1].
/// - PFM (portable float map): the float format, for difference metrics. Header "PF\n",
///   "W H\n", "-1.0\n" (negative scale = little-endian), then W·H RGB float32 triples, rows
///   bottom to top. Alpha is not stored (the colour is already composited over the
///   background); reading gives alpha 1. Reading also accepts greyscale "Pf" and big-endian
///   (positive scale) files.
/// Writes are atomic (formats/atomic_file.h): a failed write leaves no file under the name.

#include <filesystem>

#include "core/image.h"
#include "core/result.h"

namespace xiray {

Status writePng(const std::filesystem::path& path, const Image& image);
Result<Image> readPng(const std::filesystem::path& path);

Status writePfm(const std::filesystem::path& path, const Image& image);
Result<Image> readPfm(const std::filesystem::path& path);

/// By extension: ".png" or ".pfm" (case-insensitive); other extensions are an error.
Status writeImage(const std::filesystem::path& path, const Image& image);
Result<Image> readImage(const std::filesystem::path& path);

}  // namespace xiray
