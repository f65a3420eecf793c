#include "formats/model_io.h"

#include <algorithm>

#include "core/builtin.h"
#include "formats/ex_reader.h"
#include "formats/vtu.h"

namespace xiray {

namespace {

std::string lowerExtension(std::filesystem::path p) {
  std::string ext = p.extension().string();
  if (ext == ".gz") ext = p.stem().extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

Result<Model> loadExFiles(const std::vector<std::filesystem::path>& files) {
  for (const auto& f : files)
    if (!std::filesystem::exists(f)) return Error{"model file '" + f.string() + "' does not exist"};
  return readExModel(files);
}

}  // namespace

bool isExFileName(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  return ext == ".exfile" || ext == ".exf" || ext == ".ex2" || ext == ".ex3" || ext == ".exnode" ||
         ext == ".exelem";
}

std::string modelSpecHelp() {
  return "builtin:heart | builtin:tongue[:N] | FILE.vtu | EX file(s) (.exf .ex2 .exfile .exnode "
         ".exelem, optionally .gz; several joined by commas) | a folder of EX files";
}

Result<Model> loadModel(const std::string& spec) {
  if (spec.rfind("builtin:", 0) == 0) return makeBuiltinModel(spec);
  if (spec.find(',') != std::string::npos) {
    std::vector<std::filesystem::path> files;
    size_t start = 0;
    while (start <= spec.size()) {
      const size_t comma = std::min(spec.find(',', start), spec.size());
      if (comma > start) files.emplace_back(spec.substr(start, comma - start));
      start = comma + 1;
    }
    return loadExFiles(files);
  }
  const std::filesystem::path path(spec);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    std::vector<std::filesystem::path> files;
    for (const auto& entry : std::filesystem::directory_iterator(path, ec))
      if (entry.is_regular_file() && isExFileName(entry.path())) files.push_back(entry.path());
    if (files.empty())
      return Error{"folder '" + spec + "' holds no EX file (.exf .ex2 .exfile .exnode .exelem)"};
    std::sort(files.begin(), files.end());
    return loadExFiles(files);
  }
  if (!std::filesystem::exists(path, ec))
    return Error{"model '" + spec + "' is neither a file nor a folder nor builtin:NAME (expected " +
                 modelSpecHelp() + ")"};
  if (lowerExtension(path) == ".vtu") return readVtuModel(path);
  if (isExFileName(path)) return loadExFiles({path});
  return Error{"model file '" + spec + "': unknown extension '" + path.extension().string() +
               "' (expected " + modelSpecHelp() + ")"};
}

}  // namespace xiray
