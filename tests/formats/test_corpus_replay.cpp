// Replays the committed fuzz corpus (fuzz/corpus/{vtu,ex}) and every crash reproducer
// (fuzz/crashes/{vtu,ex}) through both parsers, the way the libFuzzer targets in fuzz/ feed them,
// with the normal compiler: each input must give a model or an error that names the file —
// never a crash.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/ex_reader.h"
#include "formats/vtu.h"

using namespace xiray;

namespace {

std::vector<std::filesystem::path> inputs(const std::vector<std::string>& folders) {
  std::vector<std::filesystem::path> files;
  for (const std::string& folder : folders) {
    const std::filesystem::path dir = std::filesystem::path(XIRAY_SOURCE_DIR) / "fuzz" / folder;
    if (!std::filesystem::is_directory(dir)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(dir))
      if (entry.is_regular_file() && entry.path().filename().string()[0] != '.')
        files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

void writeBytes(const std::filesystem::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

/// Feeds `bytes` to the EX reader exactly as fuzz/fuzz_ex.cpp does.
Result<Model> readExLikeTheFuzzer(std::string_view bytes, std::vector<std::filesystem::path>& files) {
  const std::filesystem::path dir =
      std::filesystem::path(XIRAY_BINARY_DIR) / "test_output" / "corpus_replay";
  std::filesystem::create_directories(dir);
  const std::string_view marker = "\n%%split%%\n";
  const size_t split = bytes.find(marker);
  if (split != std::string_view::npos) {
    files = {dir / "fuzz.exnode", dir / "fuzz.exelem"};
    writeBytes(files[0], bytes.substr(0, split));
    writeBytes(files[1], bytes.substr(split + marker.size()));
  } else {
    files = {dir / "fuzz.exf"};
    writeBytes(files[0], bytes);
  }
  return readExModel(files);
}

bool namesAFile(const std::string& message, const std::vector<std::filesystem::path>& files) {
  for (const auto& f : files)
    if (message.find(f.filename().string()) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("fuzz corpus and crash reproducers give a clean Result in both parsers", "[formats]") {
  const std::vector<std::filesystem::path> vtu = inputs({"corpus/vtu", "crashes/vtu"});
  const std::vector<std::filesystem::path> ex = inputs({"corpus/ex", "crashes/ex"});
  CAPTURE(vtu.size(), ex.size());
  REQUIRE(vtu.size() >= 5);
  REQUIRE(ex.size() >= 3);
  std::vector<std::filesystem::path> all = vtu;
  all.insert(all.end(), ex.begin(), ex.end());
  int vtuModels = 0, exModels = 0;
  for (const auto& path : all) {
    CAPTURE(path.string());
    Result<std::string> bytes = readFile(path);
    REQUIRE(bytes.ok());
    Result<Model> a = readVtuModelFromBuffer(*bytes, path);
    if (a.ok()) {
      ++vtuModels;
      CHECK(!a->elements.empty());
    } else {
      CAPTURE(a.error());
      CHECK(a.error().find(path.string()) != std::string::npos);
    }
    std::vector<std::filesystem::path> files;
    Result<Model> b = readExLikeTheFuzzer(*bytes, files);
    if (b.ok()) {
      ++exModels;
      CHECK(!b->elements.empty());
    } else {
      CAPTURE(b.error());
      CHECK(!b.error().empty());
      CHECK(namesAFile(b.error(), files));
    }
  }
  // The corpus holds valid models of each kind, so the replay is not all rejections.
  CAPTURE(vtuModels, exModels);
  CHECK(vtuModels >= 3);
  CHECK(exModels >= 1);
}
