// The tools' promises about their outputs and options, run as subprocesses (XIRAY_BINARY_DIR):
// outputs are checked before any work, temporaries never outlive a run (SIGTERM, stale ones of
// dead processes), non-finite numbers are refused, oversized frames fail with a message, and
// the summaries add up.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <limits>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/ex_writer.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "formats/resample_grid_io.h"
#include "core/builtin.h"
#include "core/model_hash.h"
#include "precompute/resample_grid.h"

namespace {

namespace fs = std::filesystem;

fs::path tool(const std::string& name) { return fs::path(XIRAY_BINARY_DIR) / "tools" / name; }

struct Run {
  int code = -1;       ///< exit status, or 128 + signal
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command line, capturing stdout and stderr.
Run run(const std::string& command) {
  Run r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

/// A fresh empty folder for one test case.
fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("xiray_cli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Names in `dir` that contain ".tmp-" (temporaries of AtomicFile).
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename().string().find(".tmp-") != std::string::npos)
      found.push_back(it->path().filename().string());
  return found;
}

/// A PID that was a process a moment ago and is none now.
pid_t deadPid() {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  REQUIRE(child > 0);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(kill(child, 0) == -1);
  return child;
}

/// Quick precompute options on builtin:heart (a second or two).
const std::string kQuick = " builtin:heart --face-points 2 --control-points 3 --steps 4 "
                           "--baseline-degree 1 --baseline-spline 0 --clusters auto -q";

}  // namespace

TEST_CASE("checkOutputPath: missing folder, a file as folder, a folder as file, read-only",
          "[tools]") {
  const fs::path dir = scratch("check");
  std::ofstream(dir / "file.txt") << "x";
  using xiray::checkOutputPath;
  CHECK(checkOutputPath(dir / "ok.h5").ok());
  // The probe left nothing behind: file.txt only.
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);

  auto missing = checkOutputPath(dir / "missing" / "dir" / "x.h5");
  REQUIRE(!missing.ok());
  CHECK(missing.error() == "cannot write '" + (dir / "missing/dir/x.h5").string() +
                               "': folder '" + (dir / "missing/dir").string() +
                               "' does not exist");
  auto underFile = checkOutputPath(dir / "file.txt" / "x.h5");
  REQUIRE(!underFile.ok());
  CHECK(underFile.error().find("'" + (dir / "file.txt").string() + "' is not a folder") !=
        std::string::npos);
  auto folder = checkOutputPath(dir);
  REQUIRE(!folder.ok());
  CHECK(folder.error().find("it is a folder") != std::string::npos);
  CHECK(!checkOutputPath(dir.string() + "/").ok());
  auto device = checkOutputPath("/dev/null");
  REQUIRE(!device.ok());
  CHECK(device.error().find("not a regular file") != std::string::npos);
  // /proc takes no new files, whoever asks (permission bits would not stop root).
  if (fs::is_directory("/proc")) {
    auto proc = checkOutputPath("/proc/x.h5");
    REQUIRE(!proc.ok());
    CHECK(proc.error().find("cannot create a file in folder '/proc'") != std::string::npos);
  }
  // A folder without write permission: only meaningful for a user that permissions stop
  // (root ignores them, and CI runs as root; /proc above covers the read-only case there).
  if (geteuid() != 0) {
    fs::create_directory(dir / "ro");
    REQUIRE(chmod((dir / "ro").c_str(), 0555) == 0);
    auto ro = checkOutputPath(dir / "ro" / "x.h5");
    chmod((dir / "ro").c_str(), 0755);
    REQUIRE(!ro.ok());
    CHECK(ro.error().find("Permission denied") != std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("xiray-precompute, -render, -convert, -inspect: outputs are checked before any work",
          "[tools]") {
  REQUIRE(fs::exists(tool("xiray-precompute")));
  const fs::path dir = scratch("outputs");
  std::ofstream(dir / "file.txt") << "x";
  const std::string pre = tool("xiray-precompute").string() + kQuick;
  struct Case {
    std::string command, path, reason;
  };
  const std::string render = tool("xiray-render").string() +
                             " builtin:heart --mode reference --size 16x16";
  const std::vector<Case> cases = {
      {pre + " --out " + (dir / "missing/dir/x.h5").string(), "missing/dir/x.h5",
       "does not exist"},
      {pre + " --out " + (dir / "file.txt/x.h5").string(), "file.txt/x.h5", "is not a folder"},
      {pre + " --out " + dir.string(), dir.string(), "it is a folder"},
      {pre + " --out /proc/x.h5", "/proc/x.h5", "cannot create a file in folder '/proc'"},
      {pre + " --out " + (dir / "c.h5").string() + " --resample 4 --resample-out " +
           (dir / "missing/g.h5").string(),
       "missing/g.h5", "does not exist"},
      {render + " --out " + (dir / "missing/x.png").string(), "missing/x.png", "does not exist"},
      {render + " --out " + (dir / "x.png").string() + " --float " + dir.string(), dir.string(),
       "it is a folder"},
      {render + " --out " + (dir / "x.png").string() + " --save-camera " +
           (dir / "file.txt/c.json").string(),
       "file.txt/c.json", "is not a folder"},
      {tool("xiray-convert").string() + " builtin:heart " + (dir / "missing/h.exf").string(),
       "missing/h.exf", "does not exist"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.command);
    const Run r = run(c.command);
    CAPTURE(r.output);
    CHECK(r.code == 1);
    // One line of complaint naming the path and the reason; no summary, no render line.
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    CHECK(r.output.find(c.path) != std::string::npos);
    CHECK(r.output.find(c.reason) != std::string::npos);
    CHECK(r.output.find("model ") == std::string::npos);
    CHECK(r.output.find("reference 16x16") == std::string::npos);
  }
  // Nothing was written beside the bad outputs.
  CHECK(!fs::exists(dir / "c.h5"));
  CHECK(!fs::exists(dir / "x.png"));
  CHECK(temporaries(dir).empty());
  fs::remove_all(dir);
}

TEST_CASE("AtomicFile: SIGTERM removes the live temporary, then ends the process", "[tools]") {
  const fs::path dir = scratch("signal");
  const fs::path out = dir / "data.bin";
  int pipeFds[2];
  REQUIRE(pipe(pipeFds) == 0);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // Catch2 handles SIGTERM in the test process; a tool starts with the default action.
    signal(SIGTERM, SIG_DFL);
    xiray::AtomicFile file(out);
    std::ofstream(file.temporaryPath()) << "half a file";
    const char ready = 1;
    if (write(pipeFds[1], &ready, 1) != 1) _exit(3);
    pause();  // until the parent's SIGTERM
    _exit(4);
  }
  close(pipeFds[1]);
  char ready = 0;
  REQUIRE(read(pipeFds[0], &ready, 1) == 1);
  close(pipeFds[0]);
  REQUIRE(temporaries(dir).size() == 1);
  REQUIRE(kill(child, SIGTERM) == 0);
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGTERM);
  CHECK(temporaries(dir).empty());
  CHECK(!fs::exists(out));
  fs::remove_all(dir);
}

TEST_CASE("AtomicFile: stale temporaries of dead processes are removed, live ones kept",
          "[tools]") {
  const fs::path dir = scratch("stale");
  const fs::path out = dir / "c.h5";
  const std::string dead = "c.h5.tmp-" + std::to_string(deadPid()) + "-0";
  const std::string live = "c.h5.tmp-" + std::to_string(getpid()) + "-99";
  const std::string other = "d.h5.tmp-" + std::to_string(deadPid()) + "-0";  // another output
  for (const std::string& name : {dead, live, other, std::string("c.h5.tmp-x-1")})
    std::ofstream(dir / name) << "stale";
  CHECK(xiray::removeStaleTemporaries(out) == 1);
  CHECK(!fs::exists(dir / dead));
  CHECK(fs::exists(dir / live));
  CHECK(fs::exists(dir / other));
  CHECK(fs::exists(dir / "c.h5.tmp-x-1"));

  // The next run of the tool removes a stale temporary of its own output.
  const std::string again = "c.h5.tmp-" + std::to_string(deadPid()) + "-3";
  std::ofstream(dir / again) << "stale";
  const Run r = run(tool("xiray-precompute").string() + kQuick + " --out " + out.string());
  CAPTURE(r.output);
  REQUIRE(r.code == 0);
  CHECK(fs::exists(out));
  CHECK(!fs::exists(dir / again));
  CHECK(fs::exists(dir / live));
  fs::remove_all(dir);
}

TEST_CASE("xiray-precompute: SIGTERM while it writes leaves no temporary", "[tools]") {
  const fs::path dir = scratch("sigterm");
  const fs::path out = dir / "c.h5";
  const std::string exe = tool("xiray-precompute").string();
  // --clusters none stores every curve: a cache of some MiB, so that its write takes long
  // enough to be caught while the temporary exists.
  const std::vector<std::string> args = {
      exe, "builtin:heart", "--face-points", "4", "--control-points", "12", "--steps", "8",
      "--baseline-degree", "1", "--baseline-spline", "0", "--clusters", "none", "-q",
      "--out", out.string()};
  bool caught = false;
  for (int attempt = 0; attempt < 5 && !caught; ++attempt) {
    fs::remove(out);
    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      const int devNull = open("/dev/null", O_WRONLY);
      if (devNull < 0 || dup2(devNull, STDOUT_FILENO) < 0) _exit(126);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    // Poll until the temporary exists (the work has begun and the write is under way).
    int status = 0;
    bool exited = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!exited && temporaries(dir).empty() && std::chrono::steady_clock::now() < deadline) {
      exited = waitpid(child, &status, WNOHANG) == child;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (exited) continue;  // finished before the write was seen: try again
    REQUIRE(kill(child, SIGTERM) == 0);
    REQUIRE(waitpid(child, &status, 0) == child);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) continue;  // the write was just done
    caught = true;
    CHECK(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == SIGTERM);
    CHECK(temporaries(dir).empty());
    CHECK(!fs::exists(out));
  }
  CHECK(caught);
  fs::remove_all(dir);
}

TEST_CASE("tools refuse nan, inf and non-positive numbers with sensible bounds", "[tools]") {
  const std::string pre = tool("xiray-precompute").string() + " builtin:heart --out /tmp/x.h5";
  const std::string render = tool("xiray-render").string() +
                             " builtin:heart --size 8x8 --out /tmp/xiray_cli_nan.png";
  struct Case {
    std::string command, expected;
  };
  const std::vector<Case> cases = {
      {render + " --step nan", "--step: expected a finite number >= 0, found 'nan'"},
      {render + " --step inf", "--step: expected a finite number >= 0, found 'inf'"},
      {render + " --step -1", "--step: expected a finite number >= 0, found '-1'"},
      {render + " --fov nan", "--fov: expected degrees in (0, 180)"},
      {render + " --threads -2", "--threads: expected a finite number >= 0, found '-2'"},
      {tool("xiray-render").string() + " --compare a.png b.png --threshold nan",
       "--threshold: expected a finite number >= 0, found 'nan'"},
      {pre + " --tolerance nan", "--tolerance: expected a finite number > 0, found 'nan'"},
      {pre + " --tolerance 0", "--tolerance: expected a finite number > 0, found '0'"},
      {pre + " --tolerance inf", "--tolerance: expected a finite number > 0, found 'inf'"},
      {pre + " --max-fit-error inf", "--max-fit-error: expected a finite number >= 0"},
      {pre + " --extension nan", "--extension: expected a finite number in [0, 2], found 'nan'"},
      {pre + " --extension 3", "--extension: expected a finite number in [0, 2], found '3'"},
      {pre + " --threads -1", "--threads: expected a finite number >= 0, found '-1'"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.command);
    const Run r = run(c.command);
    CAPTURE(r.output);
    CHECK(r.code == 2);
    CHECK(r.output.find(c.expected) != std::string::npos);
    // No bound printed in full (DBL_MAX has 309 digits).
    CHECK(!std::regex_search(r.output, std::regex("[0-9]{20}")));
  }
}

TEST_CASE("xiray-render: a frame larger than the memory fails with a message, not an abort",
          "[tools]") {
  const fs::path dir = scratch("memory");
  // 32768² needs 16 GiB float RGBA + 4 GiB for the PNG; 16G is less on any machine.
  const Run big = run("XIRAY_MEMORY_LIMIT=16G " + tool("xiray-render").string() +
                      " builtin:heart --mode reference --size 32768x32768 --out " +
                      (dir / "big.png").string());
  CAPTURE(big.output);
  CHECK(big.code == 1);
  CHECK(big.output.find("--size 32768x32768") != std::string::npos);
  CHECK(big.output.find("needs 20.0 GiB (21474836480 bytes)") != std::string::npos);
  CHECK(big.output.find("only 16.0 GiB (17179869184 bytes) can be used") != std::string::npos);
  CHECK(!fs::exists(dir / "big.png"));
  fs::remove_all(dir);
}

namespace {

/// The summary's K line: {K, k-means, exact, zero centroids}; all -1 where it does not parse.
std::array<long, 4> kLine(const std::string& output) {
  std::smatch m;
  static const std::regex line(
      "\nK +([0-9]+) \\(([0-9]+) k-means \\+ ([0-9]+) exact"
      "(?: \\+ ([0-9]+) zero centroids? for the affine elements)?;");
  if (!std::regex_search(output, m, line)) return {-1, -1, -1, -1};
  return {std::stol(m[1]), std::stol(m[2]), std::stol(m[3]),
          m[4].matched ? std::stol(m[4]) : 0};
}

}  // namespace

TEST_CASE("xiray-precompute: the K of the summary is the sum of its parts", "[tools]") {
  const fs::path dir = scratch("summary");
  // The tongue's curved elements and one affine cube: k-means, exact and the shared zero
  // centroid of the affine element.
  auto tongue = xiray::loadModel("builtin:tongue:2");
  auto cube = xiray::loadModel(XIRAY_TEST_DATA_DIR "/ex/cube_tricubic_lagrange_1");
  REQUIRE(tongue.ok());
  REQUIRE(cube.ok());
  xiray::Model mixed = *tongue;
  mixed.name = "mixed";
  mixed.fields.clear();
  mixed.elements.push_back(cube->elements.front());
  REQUIRE(xiray::writeExModel(mixed, dir / "mixed.exf").ok());

  const std::string options = " --face-points 2 --control-points 3 --steps 4 "
                              "--baseline-degree 1 --baseline-spline 0 --clusters auto "
                              "--cluster-criterion max -q --out ";
  const Run withAffine = run(tool("xiray-precompute").string() + " " +
                             (dir / "mixed.exf").string() + options + (dir / "m.h5").string());
  CAPTURE(withAffine.output);
  REQUIRE(withAffine.code == 0);
  CHECK(withAffine.output.find("affine         1 elements") != std::string::npos);
  const auto k = kLine(withAffine.output);
  CHECK(k[3] == 1);
  CHECK(k[1] > 0);
  CHECK(k[0] == k[1] + k[2] + k[3]);
  // The cache holds exactly that many centroids.
  auto table = xiray::readProxyCache(dir / "m.h5");
  REQUIRE(table.ok());
  CHECK(static_cast<long>(table->clusterCount()) == k[0]);

  const Run heart = run(tool("xiray-precompute").string() + kQuick + " --out " +
                        (dir / "h.h5").string());
  CAPTURE(heart.output);
  REQUIRE(heart.code == 0);
  const auto kh = kLine(heart.output);
  CHECK(kh[3] == 0);
  CHECK(kh[0] > 0);
  CHECK(kh[0] == kh[1] + kh[2]);
  fs::remove_all(dir);
}

TEST_CASE("xiray-inspect: elements count from 1 in text, JSON and --element", "[tools]") {
  const fs::path dir = scratch("inspect");
  const fs::path cache = dir / "h.h5";
  REQUIRE(run(tool("xiray-precompute").string() + kQuick + " --out " + cache.string()).code == 0);
  const std::string inspect = tool("xiray-inspect").string() + " " + cache.string();

  const Run json = run(inspect + " --json");
  CAPTURE(json.output);
  REQUIRE(json.code == 0);
  // 16 heart elements: "element" 1..16 and "index" 0..15, never an element 0 or 17.
  CHECK(json.output.find("\"element\": 1,") != std::string::npos);
  CHECK(json.output.find("\"element\": 16,") != std::string::npos);
  CHECK(json.output.find("\"element\": 0,") == std::string::npos);
  CHECK(json.output.find("\"element\": 17,") == std::string::npos);
  CHECK(json.output.find("\"index\": 0,") != std::string::npos);
  CHECK(json.output.find("\"index\": 15,") != std::string::npos);

  const Run text = run(inspect);
  CAPTURE(text.output);
  REQUIRE(text.code == 0);
  CHECK(std::regex_search(text.output, std::regex("\n +1 +(yes|no) ")));
  CHECK(std::regex_search(text.output, std::regex("\n +16 +(yes|no) ")));
  CHECK(!std::regex_search(text.output, std::regex("\n +0 +(yes|no) ")));

  const std::string exportOf = inspect + " --model builtin:heart --export " +
                               (dir / "rays.vtp").string() + " --element ";
  CHECK(run(exportOf + "0").code == 2);
  CHECK(run(exportOf + "17").code == 2);
  const Run last = run(exportOf + "16");
  CAPTURE(last.output);
  CHECK(last.code == 0);
  CHECK(last.output.find("exported       element 16 chords") != std::string::npos);
  CHECK(fs::exists(dir / "rays.vtp"));

  // The model summary's JSON numbers its elements the same way.
  const Run model = run(tool("xiray-inspect").string() + " builtin:heart --json");
  CAPTURE(model.output);
  REQUIRE(model.code == 0);
  CHECK(model.output.find("\"element\": 0,") == std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("xiray-inspect --validate: non-finite errors exit 1 and name the elements", "[tools]") {
  const fs::path dir = scratch("validate");
  const fs::path good = dir / "good.h5", bad = dir / "bad.h5";
  REQUIRE(run(tool("xiray-precompute").string() + kQuick + " --out " + good.string()).code == 0);
  const std::string validate = " --model builtin:heart --validate 3 -q";
  const Run fine = run(tool("xiray-inspect").string() + " " + good.string() + validate);
  CAPTURE(fine.output);
  CHECK(fine.code == 0);
  CHECK(fine.output.find("not finite") == std::string::npos);

  // Element 3's proxies point at a centroid of nan: its lookup errors are nan, the others'
  // are not.
  auto table = xiray::readProxyCache(good);
  REQUIRE(table.ok());
  xiray::ProxyTable t = *table;
  const size_t pairs = static_cast<size_t>(t.pointsPerElement()) * t.pointsPerElement();
  const size_t dim = t.centroids.size() / t.clusterCount();
  const uint32_t poisoned = static_cast<uint32_t>(t.clusterCount());
  t.centroids.insert(t.centroids.end(), dim, std::numeric_limits<float>::quiet_NaN());
  for (size_t q = 0; q < pairs; ++q)
    if (t.cluster[2 * pairs + q] != xiray::kInvalidProxy) t.cluster[2 * pairs + q] = poisoned;
  REQUIRE(xiray::writeProxyCache(bad, t).ok());
  const Run nan = run(tool("xiray-inspect").string() + " " + bad.string() + validate);
  CAPTURE(nan.output);
  CHECK(nan.code == 1);
  CHECK(nan.output.find("the lookup errors are not finite (nan or inf) in element 3;") !=
        std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("xiray-convert --refine writes an exact refinement of a real heart", "[tools]") {
  const fs::path dir = scratch("refine");
  const fs::path out = dir / "cap_lv_128.exf";
  const std::string convert = tool("xiray-convert").string() + " " + XIRAY_TEST_DATA_DIR +
                              "/ex/cap_lv_16 ";
  const Run r = run(convert + out.string() + " --refine 2");
  CAPTURE(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("refined 16 elements into 128") != std::string::npos);
  using namespace xiray;
  Result<Model> original = loadModel(std::string(XIRAY_TEST_DATA_DIR) + "/ex/cap_lv_16");
  Result<Model> refined = loadModel(out.string());
  REQUIRE(original);
  REQUIRE(refined);
  REQUIRE(refined->elements.size() == 128);
  CHECK(modelVolume(*refined, 8) == Approx(modelVolume(*original, 8)).epsilon(1e-7));
  // The same point: the first element's centre is the corner (1,1,1) of its first sub-element.
  const Eigen::Vector3d centre = original->elements[0].worldFromXi({0.5, 0.5, 0.5});
  CHECK((refined->elements[0].worldFromXi({1, 1, 1}) - centre).norm() <=
        1e-9 * original->bounds().diagonal());
  // Bad splits are a usage error that names the option.
  const Run bad = run(convert + (dir / "x.exf").string() + " --refine 0,2");
  CHECK(bad.code == 2);
  CHECK(bad.output.find("--refine") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "x.exf"));
}

TEST_CASE("xiray-render refuses a resample grid of other field values", "[tools][gpu]") {
  // A grid records the geometry and, since field_hash, the field's values: a grid built from
  // other values of the same field on the same geometry (another version of a built-in model,
  // an edited data file) must not render them silently.
  using namespace xiray;
  const fs::path dir = scratch("grid_values");
  Model heart = makeBuiltinModel("heart").value();
  Model edited = heart;
  edited.findField("radial_strain")->grid[3].values[7] += 0.1;
  ResampleOptions options;
  options.samples = 16;
  options.progress = false;
  const ScalarFieldRef field = resolveScalarField(heart, "radial_strain").value();
  ResampleGrid same = buildResampleGrid(heart, field, options).value();
  ResampleGrid other = buildResampleGrid(edited, field, options).value();
  CHECK(same.fieldHash == fieldValuesHashString(heart, field));
  CHECK(other.fieldHash != same.fieldHash);
  CHECK(other.modelHash == same.modelHash);
  ResampleGrid unrecorded = same;
  unrecorded.fieldHash.clear();
  REQUIRE(writeResampleGrid(dir / "same.h5", same).ok());
  REQUIRE(writeResampleGrid(dir / "other.h5", other).ok());
  REQUIRE(writeResampleGrid(dir / "unrecorded.h5", unrecorded).ok());
  const std::string render = tool("xiray-render").string() +
                             " builtin:heart --mode resample --field radial_strain --size 16x16 "
                             "--out " + (dir / "x.png").string() + " --grid ";
  const Run ok = run(render + (dir / "same.h5").string());
  CAPTURE(ok.output);
  CHECK(ok.code == 0);
  const Run stale = run(render + (dir / "other.h5").string());
  CAPTURE(stale.output);
  CHECK(stale.code == 1);
  CHECK(stale.output.find("holds other values of 'radial_strain'") != std::string::npos);
  const Run old = run(render + (dir / "unrecorded.h5").string());
  CAPTURE(old.output);
  CHECK(old.code == 1);
  CHECK(old.output.find("before grids recorded their field values") != std::string::npos);
}
