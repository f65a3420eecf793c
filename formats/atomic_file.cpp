#include "formats/atomic_file.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/types.h>
#include <unistd.h>

namespace xiray {

namespace {

std::atomic<int> counter{0};

/// The registry of live temporaries that the signal handler removes. Fixed storage, so the
/// handler touches nothing but lock-free atomics and plain characters.
constexpr int kSlots = 64;
constexpr size_t kPathBytes = 4096;
enum SlotState : int { kFree = 0, kBusy = 1, kLive = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};
static_assert(std::atomic<int>::is_always_lock_free);
Slot slots[kSlots];

/// Removes every registered temporary (unlink is async-signal-safe), then ends the process
/// with the signal's default action.
extern "C" void removeTemporariesAndReraise(int signal) {
  for (Slot& s : slots)
    if (s.state.load() == kLive) ::unlink(s.path);
  struct sigaction action {};
  action.sa_handler = SIG_DFL;
  sigemptyset(&action.sa_mask);
  ::sigaction(signal, &action, nullptr);
  // The signal is blocked while its handler runs: it is delivered, with the default action,
  // as soon as the handler returns.
  ::raise(signal);
}

/// Installs the handler for SIGINT, SIGTERM and SIGHUP where their action is the default one
/// (a tool started with SIGINT ignored, or with its own handler, keeps it). Asked at every
/// registration, so that a program that sets a signal back to the default gets it again.
void installHandlers() {
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(signal, nullptr, &old) != 0 || (old.sa_flags & SA_SIGINFO) ||
        old.sa_handler != SIG_DFL)
      continue;
    struct sigaction action {};
    action.sa_handler = removeTemporariesAndReraise;
    sigemptyset(&action.sa_mask);
    ::sigaction(signal, &action, nullptr);
  }
}

/// Registers `path`; -1 where it is too long or every slot is taken (the temporary is then
/// still removed by the destructor and by the next run, only not on a signal).
int registerTemporary(const std::string& path) {
  if (path.size() + 1 > kPathBytes) return -1;
  installHandlers();
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kBusy)) continue;
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(kLive);
    return i;
  }
  return -1;
}

void releaseTemporary(int slot) {
  if (slot >= 0) slots[slot].state.store(kFree);
}

/// PID of "NAME.tmp-PID-N" given the final file name NAME; 0 where `name` is not one.
pid_t temporaryPid(const std::string& name, const std::string& finalName) {
  const std::string prefix = finalName + ".tmp-";
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string rest = name.substr(prefix.size());
  const size_t dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || dash + 1 == rest.size() || dash > 9) return 0;
  for (size_t i = 0; i < rest.size(); ++i)
    if (i != dash && (rest[i] < '0' || rest[i] > '9')) return 0;
  return static_cast<pid_t>(std::stol(rest.substr(0, dash)));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path finalPath) : final_(std::move(finalPath)) {
  removeStaleTemporaries(final_);
  temporary_ = final_;
  temporary_ += ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  slot_ = registerTemporary(temporary_.string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temporary_, ec);
  }
  releaseTemporary(slot_);
}

Status AtomicFile::commit() {
  std::error_code ec;
  std::filesystem::rename(temporary_, final_, ec);
  if (ec)
    return Error{"cannot rename '" + temporary_.string() + "' to '" + final_.string() +
                 "': " + ec.message()};
  committed_ = true;
  // Released after the rename: a signal in between unlinks a name that no longer exists.
  releaseTemporary(slot_);
  slot_ = -1;
  return Ok{};
}

int removeStaleTemporaries(const std::filesystem::path& finalPath) {
  const std::string finalName = finalPath.filename().string();
  if (finalName.empty()) return 0;
  const std::filesystem::path folder =
      finalPath.has_parent_path() ? finalPath.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::filesystem::directory_iterator it(folder, ec), end;
  int removed = 0;
  for (; !ec && it != end; it.increment(ec)) {
    const pid_t pid = temporaryPid(it->path().filename().string(), finalName);
    if (pid <= 0 || !(::kill(pid, 0) == -1 && errno == ESRCH)) continue;
    std::error_code removeError;
    if (std::filesystem::remove(it->path(), removeError)) ++removed;
  }
  return removed;
}

Status checkOutputPath(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  const std::string p = path.string();
  if (p.empty()) return Error{"the output path is empty"};
  if (!path.has_filename())
    return Error{"cannot write '" + p + "': it names a folder, expected a file name"};
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const std::string f = folder.string();
  std::error_code ec;
  const fs::file_status folderStatus = fs::status(folder, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    return Error{"cannot write '" + p + "': folder '" + f + "': " + ec.message()};
  if (!fs::exists(folderStatus))
    return Error{"cannot write '" + p + "': folder '" + f + "' does not exist"};
  if (!fs::is_directory(folderStatus))
    return Error{"cannot write '" + p + "': '" + f + "' is not a folder"};
  const fs::file_status own = fs::status(path, ec);
  if (fs::is_directory(own))
    return Error{"cannot write '" + p + "': it is a folder, expected a file name"};
  if (fs::exists(own) && !fs::is_regular_file(own))
    return Error{"cannot write '" + p + "': it exists and is not a regular file (the write "
                 "would replace it)"};
  // Permission bits alone do not tell (root ignores them; read-only mounts do not show in
  // them): create and remove a file of our own.
  const fs::path probe = folder / ("." + path.filename().string() + ".probe-" +
                                   std::to_string(getpid()) + "-" + std::to_string(counter++));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0)
    return Error{"cannot write '" + p + "': cannot create a file in folder '" + f +
                 "': " + std::strerror(errno)};
  ::close(fd);
  ::unlink(probe.c_str());
  removeStaleTemporaries(path);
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
