#pragma once
/// JSON files of cameras and transfer functions (docs/transfer-functions.md), and import of
/// ParaView colour-map presets.
///
/// Camera (format "xiray.camera", version 1):
///   {"format": "xiray.camera", "version": 1, "projection": "perspective" | "orthographic",
///    "eye": [x, y, z], "centre": [x, y, z], "up": [x, y, z],
///    "fovYDegrees": 30, "viewHeight": 2.0}
/// fovYDegrees and viewHeight are optional (defaults of core/camera.h); the others required.
///
/// Transfer function (format "xiray.transfer-function", version 1): see
/// docs/transfer-functions.md.
///
/// ParaView presets (File → Export of the colour-map editor): a JSON list of objects (or one
/// object) with "Name", "RGBPoints" [x, r, g, b, …] and optional "Points" [x, a, midpoint,
/// sharpness, …]. Colours are interpolated linearly in RGB (ParaView's "ColorSpace" is not
/// reproduced); the midpoint and sharpness entries are read but only the default (0.5, 0) shape,
/// linear, is represented. Without "Points" the opacity is ParaView's default ramp 0 → 1 over
/// the colour range. Imported functions have rescale = true.
/// Writers are atomic; readers name the file, the line, the expected and the found value.

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/result.h"
#include "core/transfer_function.h"

namespace xiray {

std::string cameraToJson(const Camera& camera);
/// `source` names the text in messages (a file name).
Result<Camera> cameraFromJson(const std::string& text, const std::string& source);
Status writeCamera(const std::filesystem::path& path, const Camera& camera);
Result<Camera> readCamera(const std::filesystem::path& path);

std::string transferFunctionToJson(const TransferFunction& tf);
Result<TransferFunction> transferFunctionFromJson(const std::string& text,
                                                  const std::string& source);
Status writeTransferFunction(const std::filesystem::path& path, const TransferFunction& tf);

/// All presets in a ParaView preset export.
Result<std::vector<TransferFunction>> paraViewPresetsFromJson(const std::string& text,
                                                              const std::string& source);

/// Reads a transfer function file, our format or a ParaView export (detected from the
/// content). For a ParaView file with several presets, `presetName` picks one (empty = the
/// first); the error lists the names found.
Result<TransferFunction> readTransferFunction(const std::filesystem::path& path,
                                              const std::string& presetName = "");

}  // namespace xiray
