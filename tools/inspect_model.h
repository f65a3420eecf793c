#pragma once
/// xiray-inspect on a model: the summary of core/model_summary.h as text or JSON.

#include <string>

namespace xiray {

/// Loads `spec` (formats/model_io.h), prints its summary to stdout (text, or one JSON object
/// with `json`), and returns the exit code: 0 ok, 1 the model could not be read.
int inspectModelMain(const std::string& spec, bool json, int quadraturePoints);

}  // namespace xiray
