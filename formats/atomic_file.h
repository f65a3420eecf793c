#pragma once
/// Writing files so that nothing is lost (docs/design.md §8): write to a temporary file in the same
/// folder, then rename it over the final name. An interrupted or failed write never leaves a
/// half file under the final name.
///
/// Temporaries are named "NAME.tmp-PID-N". Every live one is kept in a small process-wide
/// registry: SIGINT and SIGTERM (where their action is the default one) remove the registered
/// temporaries with unlink() and then end the process with the default action, so an
/// interrupted tool leaves nothing behind. A temporary left by a process that was killed
/// outright (SIGKILL, a power cut) is removed by the next AtomicFile for the same final name
/// once its PID is no longer a running process.

#include <filesystem>
#include <string>

#include "core/result.h"

namespace xiray {

class AtomicFile {
 public:
  /// Chooses a temporary path beside `finalPath` ("NAME.tmp-PID-N"), registers it for removal
  /// on SIGINT/SIGTERM and removes stale temporaries of `finalPath` (removeStaleTemporaries).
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
  int slot_ = -1;  ///< registry slot of the temporary (-1: not registered, the registry is full)
  bool committed_ = false;
};

/// Removes the temporaries "NAME.tmp-PID-N" of `finalPath` whose PID is not a running process
/// (kill(PID, 0) fails with ESRCH); returns how many it removed. Temporaries of live processes,
/// this one included, are left alone.
int removeStaleTemporaries(const std::filesystem::path& finalPath);

/// Checks before any work that `path` can be written as an output: its folder exists and is a
/// folder, a new file can be created in it (probed by creating and removing one, so that
/// read-only folders and file systems are caught whoever runs the tool), and `path` itself is
/// not a folder. The error names the path and the reason. Also removes stale temporaries of
/// `path` (removeStaleTemporaries).
Status checkOutputPath(const std::filesystem::path& path);

/// Writes `contents` to `path` atomically.
Status writeFileAtomically(const std::filesystem::path& path, const std::string& contents);

/// Reads a whole file; the error names the file and the reason.
Result<std::string> readFile(const std::filesystem::path& path);

}  // namespace xiray
