// libFuzzer target for the VTU reader (formats/vtu.h): any byte string must give a model or an
// error naming the file, never a crash, a hang or a sanitizer report. A model that parses is
// also evaluated and written back out, and the written text must parse again.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "formats/vtu.h"

/// Keeps the evaluations from being optimised away.
volatile double sink = 0.0;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xiray;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Result<Model> model = readVtuModelFromBuffer(text, "fuzz.vtu");
  if (!model) {
    if (model.error().find("fuzz.vtu") == std::string::npos) {
      std::fprintf(stderr, "error does not name the file: %s\n", model.error().c_str());
      std::abort();
    }
    return 0;
  }
  double sum = 0.0;
  for (const Element& e : model->elements) sum += e.worldFromXi({0.5, 0.5, 0.5})[0];
  if (model->elements.size() <= 16) {
    Result<std::string> written = vtuModelToString(*model, 2);
    if (!written) std::abort();
    Result<Model> again = readVtuModelFromBuffer(*written, "fuzz-rewritten.vtu");
    // Huge coordinates may overflow to Inf when resampled; anything else must read back.
    if (!again && again.error().find("infinite") == std::string::npos) {
      std::fprintf(stderr, "rewritten model does not parse: %s\n", again.error().c_str());
      std::abort();
    }
  }
  sink = sum;
  return 0;
}
