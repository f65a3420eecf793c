// libFuzzer target for the EX reader (formats/ex_reader.h), through its public file API: the
// input is written to a temporary file (or, when it contains the line "%%split%%", to an
// .exnode file holding the part before and an .exelem file holding the part after) and read.
// Any input must give a model or an error, never a crash, a hang or a sanitizer report.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "formats/ex_reader.h"

namespace {

std::filesystem::path scratchDir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("xiray-fuzz-ex-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void writeBytes(const std::filesystem::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace

/// Keeps the evaluations from being optimised away.
volatile double sink = 0.0;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace xiray;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::filesystem::path> files;
  const std::string_view marker = "\n%%split%%\n";
  const std::size_t split = text.find(marker);
  if (split != std::string_view::npos) {
    files = {scratchDir() / "fuzz.exnode", scratchDir() / "fuzz.exelem"};
    writeBytes(files[0], text.substr(0, split));
    writeBytes(files[1], text.substr(split + marker.size()));
  } else {
    files = {scratchDir() / "fuzz.exf"};
    writeBytes(files[0], text);
  }
  Result<Model> model = readExModel(files);
  if (!model && model.error().empty()) std::abort();
  if (model) {
    double sum = 0.0;
    for (const Element& e : model->elements) sum += e.worldFromXi({0.5, 0.5, 0.5})[0];
    sink = sum;
  }
  return 0;
}
