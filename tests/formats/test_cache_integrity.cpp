// Integrity of the proxy cache and the resample grid files (formats/hdf5_integrity.h): a byte
// flipped anywhere in the raw data of any dataset is refused by the reader with the dataset
// named and by xiray-inspect with exit code 1; files without checksums are still read; broken
// .h5 files are told apart from models (formats/hdf5_probe.h).
#include <catch2/catch.hpp>

#include <hdf5.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>

#include "core/builtin.h"
#include "core/field.h"
#include "formats/hdf5_integrity.h"
#include "formats/hdf5_probe.h"
#include "formats/proxy_cache.h"
#include "formats/resample_grid_io.h"
#include "precompute/proxy_precompute.h"
#include "precompute/resample_grid.h"
#include "tests/formats/hdf5_test_util.h"

using namespace xiray;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(XIRAY_BINARY_DIR) / "test_cache_integrity";
  fs::create_directories(dir);
  return dir / name;
}

fs::path inspectTool() { return fs::path(XIRAY_BINARY_DIR) / "tools" / "xiray-inspect"; }

/// Exit status of `command` (a shell command line).
int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// xiray-inspect on `file`: its exit code, and its stderr in `err`.
int inspect(const fs::path& file, std::string& err) {
  const fs::path errFile = scratch("inspect.err");
  const int code = run(inspectTool().string() + " '" + file.string() + "' > /dev/null 2> '" +
                       errFile.string() + "'");
  err = slurp(errFile);
  return code;
}

/// A cheap builtin:heart cache that still has every dataset: 3×3 face points, small polynomial
/// and spline baselines (the default ones make every element affine: nothing to cluster), so
/// two elements keep proxies that FLANN clusters.
const fs::path& heartCache() {
  static const fs::path path = [] {
    const Model heart = makeBuiltinModel("heart").value();
    ProxyPrecomputeOptions o;
    o.progress = false;
    o.threads = 2;
    o.trace.facePoints = 3;
    o.trace.baselineDegree = 2;
    o.trace.baselineSpline = 4;
    auto table = precomputeProxyTable(heart, o);
    REQUIRE(table.ok());
    const fs::path p = scratch("heart.h5");
    REQUIRE(writeProxyCache(p, *table).ok());
    return p;
  }();
  return path;
}

/// builtin:heart's fibre-angle grid of `samples` on the longest axis, written to `name`.
ResampleGrid writeHeartGrid(int samples, const std::string& name) {
  const Model heart = makeBuiltinModel("heart").value();
  auto field = resolveScalarField(heart, "fibre_angle");
  REQUIRE(field.ok());
  ResampleOptions o;
  o.samples = samples;
  o.threads = 2;
  auto grid = buildResampleGrid(heart, *field, o);
  REQUIRE(grid.ok());
  REQUIRE(writeResampleGrid(scratch(name), *grid).ok());
  return std::move(*grid);
}

/// A builtin:heart fibre-angle grid of 24 samples on the longest axis.
const fs::path& heartGrid() {
  static const fs::path path = [] {
    writeHeartGrid(24, "heart_grid.h5");
    return scratch("heart_grid.h5");
  }();
  return path;
}

/// Copies `from` to `to` and inverts the byte at `offset`.
void copyWithFlippedByte(const fs::path& from, const fs::path& to, uint64_t offset) {
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  std::fstream f(to, std::ios::in | std::ios::out | std::ios::binary);
  REQUIRE(f.good());
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  REQUIRE(f.good());
  c = static_cast<char>(~c);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
  REQUIRE(f.good());
}

/// 20 copies of `file`, each with one byte inverted inside the raw data of a dataset (the
/// dataset drawn uniformly, then a byte of its data; seed fixed): `read` must refuse each
/// naming the file and the dataset, and xiray-inspect must exit 1 saying the same.
template <typename Read>
void requireFlipsRefused(const fs::path& file, Read read, const std::string& kind) {
  const std::vector<testing::RawRange> ranges = testing::rawDataRanges(file);
  REQUIRE(ranges.size() >= 2);
  std::vector<std::string> datasets;
  for (const auto& r : ranges)
    if (datasets.empty() || datasets.back() != r.dataset) datasets.push_back(r.dataset);
  std::mt19937_64 rng(20260513);
  std::map<std::string, int> hits;
  for (int trial = 0; trial < 20; ++trial) {
    const std::string& name = datasets[rng() % datasets.size()];
    uint64_t total = 0;
    for (const auto& r : ranges)
      if (r.dataset == name) total += r.bytes;
    uint64_t at = rng() % total, offset = 0;
    bool chunked = false;
    for (const auto& r : ranges) {
      if (r.dataset != name) continue;
      if (at < r.bytes) {
        offset = r.offset + at;
        chunked = r.chunked;
        break;
      }
      at -= r.bytes;
    }
    ++hits[name];
    const fs::path copy = scratch(kind + "_flip_" + std::to_string(trial) + ".h5");
    copyWithFlippedByte(file, copy, offset);
    CAPTURE(trial, name, offset, chunked);
    const std::string message = read(copy);
    CAPTURE(message);
    CHECK(message.find("'" + copy.string() + "'") != std::string::npos);
    CHECK(message.find("dataset " + name + " ") != std::string::npos);
    // A contiguous dataset has no other check: only the checksum can catch the flip. A
    // deflated chunk may already fail to inflate.
    if (!chunked) {
      CHECK(message.find("fails its checksum (stored crc32 0x") != std::string::npos);
    } else {
      CHECK((message.find("fails its checksum") != std::string::npos ||
             message.find("cannot be read") != std::string::npos));
    }
    CHECK(message.find("the file is damaged") != std::string::npos);
    std::string err;
    CHECK(inspect(copy, err) == 1);
    CAPTURE(err);
    CHECK(err.find("dataset " + name + " ") != std::string::npos);
    CHECK(err.find("unknown extension") == std::string::npos);
    fs::remove(copy);
  }
  // The draw reached several datasets, contiguous and chunked ones among them.
  CHECK(hits.size() >= 5);
}

/// Removes the crc32 attribute of `dataset` (or of every dataset when empty), as in a file
/// written before checksums.
void stripChecksums(const fs::path& path, const std::string& dataset = {}) {
  const hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const std::string& name : testing::datasetList(path))
    if (dataset.empty() || name == dataset) {
      const hid_t set = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
      REQUIRE(H5Adelete(set, "crc32") >= 0);
      H5Dclose(set);
    }
  H5Fclose(f);
}

}  // namespace

TEST_CASE("Every dataset of a cache and a grid carries its crc32; the files read back",
          "[formats]") {
  for (const fs::path& file : {heartCache(), heartGrid()}) {
    CAPTURE(file);
    const std::vector<std::string> names = testing::datasetList(file);
    const auto sums = testing::datasetChecksums(file);
    REQUIRE(names.size() >= 2);
    CHECK(sums.size() == names.size());
  }
  auto cache = readProxyCache(heartCache());
  if (!cache) FAIL(cache.error());
  CHECK(cache->baselineDegree > 0);
  CHECK(cache->baselineSplineSize > 0);
  CHECK(cache->clusterCount() > 1);
  bool verified = false;
  auto grid = readResampleGrid(heartGrid(), {}, &verified);
  if (!grid) FAIL(grid.error());
  CHECK(verified);
  // The cache's datasets: contiguous ones and deflated chunks both present.
  bool contiguous = false, chunked = false;
  for (const auto& r : testing::rawDataRanges(heartCache())) (r.chunked ? chunked : contiguous) = true;
  CHECK(contiguous);
  CHECK(chunked);
}

TEST_CASE("A byte flipped in the raw data of a proxy cache is refused, dataset named",
          "[formats]") {
  REQUIRE(fs::exists(inspectTool()));
  requireFlipsRefused(
      heartCache(),
      [](const fs::path& p) {
        auto r = readProxyCache(p);
        return r ? std::string("read without complaint") : r.error();
      },
      "cache");
}

TEST_CASE("A byte flipped in the raw data of a resample grid is refused, dataset named",
          "[formats]") {
  REQUIRE(fs::exists(inspectTool()));
  const fs::path file = heartGrid();
  const std::vector<testing::RawRange> ranges = testing::rawDataRanges(file);
  REQUIRE(!ranges.empty());
  std::mt19937_64 rng(7);
  int values = 0, inside = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const testing::RawRange& r = ranges[rng() % ranges.size()];
    const uint64_t offset = r.offset + rng() % r.bytes;
    (r.dataset == "/grid/values" ? values : inside) += 1;
    const fs::path copy = scratch("grid_flip_" + std::to_string(trial) + ".h5");
    copyWithFlippedByte(file, copy, offset);
    CAPTURE(trial, r.dataset, offset);
    auto read = readResampleGrid(copy);
    REQUIRE(!read.ok());
    CAPTURE(read.error());
    CHECK(read.error().find("resample grid '" + copy.string() + "'") != std::string::npos);
    CHECK(read.error().find("dataset " + r.dataset + " ") != std::string::npos);
    CHECK((read.error().find("fails its checksum") != std::string::npos ||
           read.error().find("cannot be read") != std::string::npos));
    CHECK(read.error().find("rebuild it with xiray-precompute --resample") != std::string::npos);
    std::string err;
    CHECK(inspect(copy, err) == 1);
    CAPTURE(err);
    CHECK(err.find("dataset " + r.dataset + " ") != std::string::npos);
    fs::remove(copy);
  }
  CHECK(values > 0);
  CHECK(inside > 0);
}

TEST_CASE("The checksum, not only inflate, catches damage: a rewritten value is refused",
          "[formats]") {
  // Change one value through HDF5 itself (the chunk recompresses cleanly), as a bit flip in
  // memory before the write or a bad copy would: only the checksum can see it.
  for (const char* name : {"/proxies/cluster", "/elements/baseline_spline", "/stats/seconds"}) {
    const fs::path copy = scratch("rewritten.h5");
    fs::copy_file(heartCache(), copy, fs::copy_options::overwrite_existing);
    {
      const hid_t f = H5Fopen(copy.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      REQUIRE(f >= 0);
      const hid_t set = H5Dopen2(f, name, H5P_DEFAULT);
      const hid_t space = H5Dget_space(set);
      const int rank = H5Sget_simple_extent_ndims(space);
      std::vector<hsize_t> start(rank, 0), count(rank, 1);
      REQUIRE(H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                                  nullptr) >= 0);
      const hid_t mem = H5Screate_simple(1, count.data(), nullptr);
      double v = 0.0;
      REQUIRE(H5Dread(set, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &v) >= 0);
      v = v == 1.0 ? 2.0 : 1.0;
      REQUIRE(H5Dwrite(set, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &v) >= 0);
      H5Sclose(mem);
      H5Sclose(space);
      H5Dclose(set);
      H5Fclose(f);
    }
    auto r = readProxyCache(copy);
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("proxy cache '" + copy.string() + "': dataset " + std::string(name) +
                         " fails its checksum (stored crc32 0x") != std::string::npos);
    CHECK(r.error().find("rebuild it with xiray-precompute") != std::string::npos);
    fs::remove(copy);
  }
}

TEST_CASE("Files written before checksums are read unverified; a lone missing one is refused",
          "[formats]") {
  const ProxyTable original = readProxyCache(heartCache()).value();
  SECTION("a cache without any checksum reads as before, and xiray-inspect says so") {
    const fs::path old = scratch("old_cache.h5");
    fs::copy_file(heartCache(), old, fs::copy_options::overwrite_existing);
    stripChecksums(old);
    CHECK(testing::datasetChecksums(old).empty());
    auto r = readProxyCache(old);
    if (!r) FAIL(r.error());
    CHECK(r->cluster == original.cluster);
    CHECK(r->centroids == original.centroids);
    CHECK(r->baselineSpline == original.baselineSpline);
    auto storage = proxyCacheStorage(old);
    REQUIRE(storage.ok());
    for (const auto& d : storage->datasets) CHECK(!d.hasChecksum);
    std::string err;
    CHECK(inspect(old, err) == 0);
    CHECK(err.find("carry no crc32 checksum") != std::string::npos);
    CHECK(err.find("not verified") != std::string::npos);
    // The same tool on the checksummed cache notes nothing.
    CHECK(inspect(heartCache(), err) == 0);
    CHECK(err.find("crc32") == std::string::npos);
  }
  SECTION("a grid without checksums reads, unverified") {
    const fs::path old = scratch("old_grid.h5");
    fs::copy_file(heartGrid(), old, fs::copy_options::overwrite_existing);
    stripChecksums(old);
    bool verified = true;
    auto r = readResampleGrid(old, {}, &verified);
    if (!r) FAIL(r.error());
    CHECK(!verified);
    CHECK(r->values == readResampleGrid(heartGrid()).value().values);
  }
  SECTION("one dataset without its checksum among checksummed ones is damage") {
    const fs::path odd = scratch("odd_cache.h5");
    fs::copy_file(heartCache(), odd, fs::copy_options::overwrite_existing);
    stripChecksums(odd, "/proxies/centroids");
    auto r = readProxyCache(odd);
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("dataset /proxies/centroids has no crc32 attribute") !=
          std::string::npos);
    const fs::path grid = scratch("odd_grid.h5");
    fs::copy_file(heartGrid(), grid, fs::copy_options::overwrite_existing);
    stripChecksums(grid, "/grid/inside");
    auto g = readResampleGrid(grid);
    REQUIRE(!g.ok());
    CHECK(g.error().find("dataset /grid/inside has no crc32 attribute") != std::string::npos);
  }
}

TEST_CASE("xiray-inspect on a broken .h5 says it cannot be read and why, exit 1", "[formats]") {
  REQUIRE(fs::exists(inspectTool()));
  const fs::path empty = scratch("empty.h5");
  { std::ofstream(empty, std::ios::binary | std::ios::trunc); }
  const fs::path truncated = scratch("truncated.h5");
  fs::copy_file(heartCache(), truncated, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  const fs::path noise = scratch("noise.h5");
  {
    std::mt19937 rng(5);
    std::ofstream out(noise, std::ios::binary | std::ios::trunc);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>(rng() & 0xff));
  }
  const fs::path foreign = scratch("foreign.h5");
  {
    const hid_t f = H5Fcreate(foreign.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    REQUIRE(f >= 0);
    H5Fclose(f);
  }
  const struct {
    fs::path file;
    const char* problem;
  } cases[] = {{empty, "file is empty"},
               {truncated, "truncated or damaged: HDF5 cannot open it"},
               {noise, "not an HDF5 file (no signature"}};
  for (const auto& c : cases) {
    CAPTURE(c.file);
    const Hdf5Probe probe = probeHdf5File(c.file);
    CHECK(!probe.readable);
    CHECK(probe.problem.find(c.problem) != std::string::npos);
    std::string err;
    CHECK(inspect(c.file, err) == 1);
    CAPTURE(err);
    CHECK(err.find("'" + c.file.string() + "' looks like an xiray HDF5 file") !=
          std::string::npos);
    CHECK(err.find("cannot be read: " + std::string(c.problem)) != std::string::npos);
    CHECK(err.find("unknown extension") == std::string::npos);
    CHECK(err.find("model file") == std::string::npos);
  }
  // HDF5 says how much of the truncated file is missing.
  CHECK(probeHdf5File(truncated).problem.find("eof") != std::string::npos);
  // A readable HDF5 file of another format.
  const Hdf5Probe probe = probeHdf5File(foreign);
  CHECK(probe.readable);
  CHECK(probe.format.empty());
  std::string err;
  CHECK(inspect(foreign, err) == 1);
  CHECK(err.find("is an HDF5 file but not an xiray one") != std::string::npos);
  // The cache and the grid themselves are inspected.
  CHECK(probeHdf5File(heartCache()).format == kProxyCacheFormat);
  CHECK(inspect(heartCache(), err) == 0);
  CHECK(inspect(heartGrid(), err) == 0);
}

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Load times of `file` (values of `bytes` bytes in memory) with its checksums verified, and
/// of a copy without them (the reader then computes no CRC), alternating, median of 11 each;
/// and the time of the CRC-32 alone over `bytes` bytes, which is what the verification adds.
template <typename Read>
void reportLoadCost(const char* what, const fs::path& file, uint64_t bytes, Read read) {
  const fs::path bare = scratch("bench_bare.h5");
  fs::copy_file(file, bare, fs::copy_options::overwrite_existing);
  stripChecksums(bare);
  REQUIRE(read(file));  // warm the page cache
  REQUIRE(read(bare));
  std::vector<double> with, without, crc;
  const std::vector<unsigned char> buffer(bytes, 0x5a);
  uint32_t sink = 0;
  for (int i = 0; i < 11; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    REQUIRE(read(file));
    with.push_back(msSince(t0));
    t0 = std::chrono::steady_clock::now();
    REQUIRE(read(bare));
    without.push_back(msSince(t0));
    t0 = std::chrono::steady_clock::now();
    sink ^= checksumBytes(buffer.data(), buffer.size());
    crc.push_back(msSince(t0));
  }
  std::printf("%-50s %6.1f MiB file, %6.1f MiB values: load %7.1f ms verified, %7.1f ms "
              "without; CRC-32 alone %6.2f ms (%.1f %% of the load) [%08x]\n",
              what, fs::file_size(file) / 1048576.0, bytes / 1048576.0, median(with),
              median(without), median(crc), 100.0 * median(crc) / median(without), sink);
  fs::remove(bare);
}

uint64_t cacheValueBytes(const fs::path& p) {
  auto storage = proxyCacheStorage(p);
  REQUIRE(storage.ok());
  uint64_t n = 0;
  for (const ProxyCacheDatasetStorage& d : storage->datasets) n += d.logicalBytes;
  return n;
}

/// A table of builtin:tongue's dimensions (64 elements) at the default k = 5, C = 8, clusters
/// none (every valid curve its own centroid, the largest caches): 60 % valid proxies.
ProxyTable tongueSizeTable() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-0.01f, 0.01f);
  ProxyTable t;
  t.modelHash = "fnv1a64:0000000000000000";
  t.generator = "bench";
  t.created = "2026-01-01T00:00:00Z";
  t.facePoints = 5;
  t.controlPoints = 8;
  t.steps = 64;
  t.tolerance = 1e-3;
  t.elementCount = 64;
  const size_t p = t.pointsPerElement(), e = 64;
  t.degenerate.assign(e * 6, 0);
  t.affine.assign(e, 0);
  t.baseline.assign(e, 1);
  t.baselineMatrix.assign(e * 9, 0.5);
  t.stats.assign(e, {1e-4, 5e-4, 0.4, 0.5});
  uint32_t next = 0;
  for (size_t i = 0; i < e * p * p; ++i) t.cluster.push_back(rng() % 10 < 6 ? next++ : kInvalidProxy);
  t.centroids.resize(size_t(next) * 6 * 3);
  for (float& v : t.centroids) v = u(rng);
  REQUIRE(t.consistent());
  return t;
}

}  // namespace

TEST_CASE("Load-time cost of the checksum verification", "[.bench-checksum][slow]") {
  auto readCache = [](const fs::path& p) { return readProxyCache(p).ok(); };
  auto readGrid = [](const fs::path& p) { return readResampleGrid(p).ok(); };
  const Model heart = makeBuiltinModel("heart").value();
  {
    ProxyPrecomputeOptions o;
    o.progress = false;
    o.threads = 2;
    auto table = precomputeProxyTable(heart, o);
    REQUIRE(table.ok());
    const fs::path p = scratch("bench_heart.h5");
    REQUIRE(writeProxyCache(p, *table).ok());
    reportLoadCost("cache builtin:heart (default options)", p, cacheValueBytes(p), readCache);
    o.cluster.mode = ClusterMode::None;
    o.trace.baselineDegree = 0;
    o.trace.baselineSpline = 0;
    auto chord = precomputeProxyTable(heart, o);
    REQUIRE(chord.ok());
    REQUIRE(writeProxyCache(p, *chord).ok());
    reportLoadCost("cache builtin:heart (no baselines, clusters none)", p, cacheValueBytes(p),
                   readCache);
  }
  {
    const fs::path p = scratch("bench_tongue.h5");
    REQUIRE(writeProxyCache(p, tongueSizeTable()).ok());
    reportLoadCost("cache tongue-size (64 el., k = 5, clusters none)", p, cacheValueBytes(p),
                   readCache);
  }
  {
    const fs::path p = scratch("bench_grid.h5");
    ResampleGrid grid = writeHeartGrid(128, p.filename().string());
    reportLoadCost("grid builtin:heart fibre_angle, 128 samples", p, grid.voxelCount() * 9,
                   readGrid);
    // A 256³ grid of random values (incompressible, the largest per voxel).
    ResampleGrid big = std::move(grid);
    big.size = {256, 256, 256};
    big.values.resize(big.voxelCount());
    big.inside.resize(big.voxelCount());
    std::mt19937 rng(3);
    for (size_t i = 0; i < big.voxelCount(); ++i) {
      big.values[i] = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
      big.inside[i] = rng() % 2;
    }
    REQUIRE(writeResampleGrid(p, big).ok());
    reportLoadCost("grid 256^3 random values", p, big.voxelCount() * 9, readGrid);
  }
}
