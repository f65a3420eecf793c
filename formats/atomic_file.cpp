#include "formats/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace xiray {

namespace {
std::atomic<int> counter{0};
}

AtomicFile::AtomicFile(std::filesystem::path finalPath) : final_(std::move(finalPath)) {
  temporary_ = final_;
  temporary_ += ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temporary_, ec);
  }
}

Status AtomicFile::commit() {
  std::error_code ec;
  std::filesystem::rename(temporary_, final_, ec);
  if (ec)
    return Error{"cannot rename '" + temporary_.string() + "' to '" + final_.string() +
                 "': " + ec.message()};
  committed_ = true;
  return Ok{};
}

Status writeFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temporaryPath(), std::ios::binary);
    if (!out)
      return Error{"cannot create '" + file.temporaryPath().string() +
                   "': " + std::strerror(errno)};
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) return Error{"cannot write '" + file.temporaryPath().string() + "'"};
  }
  return file.commit();
}

Result<std::string> readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{"cannot open '" + path.string() + "': " + std::strerror(errno)};
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return Error{"cannot read '" + path.string() + "'"};
  return s.str();
}

}  // namespace xiray
