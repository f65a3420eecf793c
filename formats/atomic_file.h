#pragma once
/// Writing files so that nothing is lost (DESIGN.md §8): write to a temporary file in the same
/// folder, then rename it over the final name. An interrupted or failed write never leaves a
/// half file under the final name.

#include <filesystem>
#include <string>

#include "core/result.h"

namespace xiray {

class AtomicFile {
 public:
  /// Chooses a temporary path beside `finalPath` ("NAME.tmp-PID-N").
  explicit AtomicFile(std::filesystem::path finalPath);
  /// Removes the temporary file unless commit() succeeded.
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// Where the writer writes.
  const std::filesystem::path& temporaryPath() const { return temporary_; }
  const std::filesystem::path& finalPath() const { return final_; }
  /// Renames the temporary file to the final path (atomic on POSIX within one folder).
  Status commit();

 private:
  std::filesystem::path final_, temporary_;
  bool committed_ = false;
};

/// Writes `contents` to `path` atomically.
Status writeFileAtomically(const std::filesystem::path& path, const std::string& contents);

/// Reads a whole file; the error names the file and the reason.
Result<std::string> readFile(const std::filesystem::path& path);

}  // namespace xiray
