// Proxy cache file (docs/design.md §8): bit-exact round trips and refusals that name the problem.
#include <catch2/catch.hpp>

#include <hdf5.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "formats/proxy_cache.h"

using namespace xiray;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(XIRAY_BINARY_DIR) / "test_proxy_cache";
  fs::create_directories(dir);
  return dir / name;
}

ProxyTable randomTable(size_t clusters, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ProxyTable t;
  t.modelHash = "fnv1a64:0123456789abcdef";
  t.generator = "test";
  t.created = "2026-12-13T00:00:00Z";
  t.facePoints = 3;
  t.controlPoints = 6;
  t.steps = 17;
  t.tolerance = 2.5e-4;
  t.elementCount = 5;
  t.baselineDegree = 2;
  t.baselineSplineSize = 4;
  const size_t p = t.pointsPerElement();
  const size_t terms = proxyPolynomialTerms(t.baselineDegree), points = 4 * 4 * 4;
  // Element 2 has the coordinate baseline, element 3 the polynomial one, element 4 the spline.
  for (int e = 0; e < 5; ++e) {
    for (int f = 0; f < 6; ++f) t.degenerate.push_back((e + f) % 5 == 0);
    t.affine.push_back(e == 1);
    t.baseline.push_back(static_cast<uint8_t>(e < 2 ? 0 : e - 1));
    for (int i = 0; i < 9; ++i) t.baselineMatrix.push_back(e == 2 ? u(rng) : 0.0);
    for (int i = 0; i < 6; ++i)
      t.baselineDomain.push_back(e >= 3 ? (i < 3 ? u(rng) : 2.0 + u(rng)) : 0.0);
    for (size_t i = 0; i < terms * 3; ++i) t.baselinePolynomial.push_back(e == 3 ? u(rng) : 0.0);
    for (size_t i = 0; i < points * 3; ++i) t.baselineSpline.push_back(e == 4 ? u(rng) : 0.0);
    t.stats.push_back({u(rng), u(rng), u(rng), u(rng) + 2.0});
    t.stations.push_back(static_cast<uint8_t>(e == 0 ? 0 : 1 + e));
  }
  for (size_t i = 0; i < 5 * p * p; ++i)
    t.cluster.push_back(i % 7 == 3 ? kInvalidProxy : static_cast<uint32_t>(rng() % clusters));
  for (size_t i = 0; i < clusters * 4 * 3; ++i) t.centroids.push_back(static_cast<float>(u(rng)));
  REQUIRE(t.consistent());
  return t;
}

void requireSame(const ProxyTable& a, const ProxyTable& b) {
  CHECK(a.modelHash == b.modelHash);
  CHECK(a.generator == b.generator);
  CHECK(a.created == b.created);
  CHECK(a.facePoints == b.facePoints);
  CHECK(a.controlPoints == b.controlPoints);
  CHECK(a.steps == b.steps);
  CHECK(std::memcmp(&a.tolerance, &b.tolerance, sizeof(double)) == 0);
  CHECK(a.elementCount == b.elementCount);
  CHECK(a.degenerate == b.degenerate);
  CHECK(a.affine == b.affine);
  CHECK(a.baseline == b.baseline);
  CHECK(a.baselineMatrix == b.baselineMatrix);
  CHECK(a.baselineDegree == b.baselineDegree);
  CHECK(a.baselineDomain == b.baselineDomain);
  CHECK(a.baselinePolynomial == b.baselinePolynomial);
  CHECK(a.baselineSplineSize == b.baselineSplineSize);
  CHECK(a.baselineSpline == b.baselineSpline);
  CHECK(a.cluster == b.cluster);
  REQUIRE(a.centroids.size() == b.centroids.size());
  CHECK(std::memcmp(a.centroids.data(), b.centroids.data(), a.centroids.size() * 4) == 0);
  CHECK(a.stations == b.stations);
  REQUIRE(a.stats.size() == b.stats.size());
  CHECK(std::memcmp(a.stats.data(), b.stats.data(), a.stats.size() * sizeof(ProxyElementStats)) ==
        0);
}

/// Rewrites a scalar int attribute of an existing file.
void setIntAttribute(const fs::path& path, const char* object, const char* name, int32_t value) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t o = H5Oopen(f, object, H5P_DEFAULT);
  const hid_t a = H5Aopen(o, name, H5P_DEFAULT);
  REQUIRE(H5Awrite(a, H5T_NATIVE_INT32, &value) >= 0);
  H5Aclose(a);
  H5Oclose(o);
  H5Fclose(f);
}

}  // namespace

TEST_CASE("Proxy cache round-trips bit-exactly (uint16 and uint32 indices)", "[formats]") {
  for (size_t clusters : {size_t{37}, size_t{70000}}) {
    const ProxyTable t = randomTable(clusters, 1 + static_cast<unsigned>(clusters));
    const fs::path path = scratch("roundtrip.h5");
    REQUIRE(writeProxyCache(path, t).ok());
    CHECK(isProxyCacheFile(path));
    auto back = readProxyCache(path, t.modelHash);
    if (!back) FAIL(back.error());
    CAPTURE(clusters);
    requireSame(t, *back);
    auto storage = proxyCacheStorage(path);
    REQUIRE(storage.ok());
    bool sawCluster = false;
    for (const auto& d : storage->datasets)
      if (d.name == "/proxies/cluster") {
        sawCluster = true;
        CHECK(d.type == (clusters <= 65535 ? "uint16" : "uint32"));
        CHECK(d.shape == std::vector<uint64_t>{5, 54, 54});
      }
    CHECK(sawCluster);
    // No temporary file left beside it.
    int files = 0;
    for (const auto& entry : fs::directory_iterator(path.parent_path()))
      files += entry.path().filename().string().rfind("roundtrip.h5", 0) == 0;
    CHECK(files == 1);
  }
}

TEST_CASE("Proxy cache reader refuses wrong version, hash, truncation and indices", "[formats]") {
  const ProxyTable t = randomTable(20, 3);
  const fs::path good = scratch("good.h5");
  REQUIRE(writeProxyCache(good, t).ok());

  SECTION("wrong version") {
    const fs::path p = scratch("version.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/", "version", kProxyCacheVersion + 1);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(p.string()) != std::string::npos);
    CHECK(r.error().find("version") != std::string::npos);
    CHECK(r.error().find("expected 1 to " + std::to_string(kProxyCacheVersion) + ", found " +
                         std::to_string(kProxyCacheVersion + 1)) != std::string::npos);
  }
  SECTION("version 2 (no polynomial baselines) refuses a polynomial element") {
    // A version 2 writer never wrote baseline 2; a file that claims version 2 and has one
    // is refused rather than read with a baseline it cannot hold.
    const fs::path p = scratch("version2.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/", "version", 2);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("/elements/baseline: expected 0 (xi-chord), 1 (coordinates) at [3], "
                         "found 2") != std::string::npos);
  }
  SECTION("version 3 reads with the default stations (exact per sample)") {
    const fs::path p = scratch("version3.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/", "version", 3);
    auto r = readProxyCache(p);
    if (!r) FAIL(r.error());
    CHECK(r->formatVersion == 3);
    CHECK(r->stations.empty());
    CHECK(r->stationsOf(2) == 0);
    CHECK(r->consistent());
  }
  SECTION("a station count out of range") {
    const fs::path p = scratch("stations.h5");
    ProxyTable bad = t;
    bad.stations[3] = 1;  // a spline needs two stations
    REQUIRE(writeProxyCache(p, bad).ok());
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("/elements/stations") != std::string::npos);
    CHECK(r.error().find("expected 0 or 2..8 at [3], found 1") != std::string::npos);
  }
  SECTION("version 2 reads without polynomials") {
    ProxyTable v2 = t;
    v2.baseline[3] = v2.baseline[4] = 0;
    v2.baselineDegree = v2.baselineSplineSize = 0;
    v2.baselineDomain.clear();
    v2.baselinePolynomial.clear();
    v2.baselineSpline.clear();
    const fs::path p = scratch("version2ok.h5");
    REQUIRE(writeProxyCache(p, v2).ok());
    setIntAttribute(p, "/", "version", 2);
    auto r = readProxyCache(p);
    if (!r) FAIL(r.error());
    CHECK(r->formatVersion == 2);
    CHECK(r->baselineDegree == 0);
    CHECK(r->baseline == v2.baseline);
    CHECK(r->baselineMatrix == v2.baselineMatrix);
    CHECK(r->consistent());
  }
  SECTION("polynomial baseline without a degree") {
    const fs::path p = scratch("nodegree.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/params", "baseline_degree", 0);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(p.string()) != std::string::npos);
    // Messages number elements from 1: index 3 is element 4.
    CHECK(r.error().find("element 4 has the polynomial baseline, but /params/baseline_degree is "
                         "0") != std::string::npos);
  }
  SECTION("spline baseline without a size") {
    const fs::path p = scratch("nospline.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/params", "baseline_spline", 0);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("element 5 has the spline baseline, but /params/baseline_spline is 0") !=
          std::string::npos);
  }
  SECTION("spline size out of range") {
    const fs::path p = scratch("splinesize.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/params", "baseline_spline", 3);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("attribute /params/baseline_spline: expected 0 or 4..16, found 3") !=
          std::string::npos);
  }
  SECTION("baseline degree out of range") {
    const fs::path p = scratch("degree.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/params", "baseline_degree", 9);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("attribute /params/baseline_degree: expected 0..6, found 9") !=
          std::string::npos);
  }
  SECTION("version 1 (no baselines) reads as all ξ-chord") {
    const fs::path p = scratch("version1.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    setIntAttribute(p, "/", "version", 1);
    auto r = readProxyCache(p);
    REQUIRE(r.ok());
    REQUIRE(t.baseline[2] == 1);  // the written table has a coordinate baseline
    CHECK(r->formatVersion == 1);
    CHECK(r->baseline == std::vector<uint8_t>(5, 0));
    CHECK(r->baselineMatrix == std::vector<double>(45, 0.0));
    CHECK(r->baselineDegree == 0);
    CHECK(r->consistent());
    CHECK(r->cluster == t.cluster);
  }
  SECTION("unknown baseline") {
    ProxyTable bad = t;
    bad.baseline[1] = 7;
    const fs::path p = scratch("baseline.h5");
    REQUIRE(writeProxyCache(p, bad).ok());
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(p.string()) != std::string::npos);
    CHECK(r.error().find("/elements/baseline: expected 0 (xi-chord), 1 (coordinates), 2 "
                         "(polynomial) or 3 (spline) at [1], found 7") != std::string::npos);
  }
  SECTION("wrong model hash") {
    auto r = readProxyCache(good, "fnv1a64:ffffffffffffffff");
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(good.string()) != std::string::npos);
    CHECK(r.error().find("model_hash") != std::string::npos);
    CHECK(r.error().find("fnv1a64:ffffffffffffffff") != std::string::npos);
    CHECK(r.error().find(t.modelHash) != std::string::npos);
  }
  SECTION("truncated file") {
    const fs::path p = scratch("truncated.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    fs::resize_file(p, fs::file_size(p) / 2);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(p.string()) != std::string::npos);
    CHECK(r.error().find("truncated") != std::string::npos);
    CHECK_FALSE(isProxyCacheFile(p));
  }
  SECTION("not a cache") {
    const fs::path p = scratch("text.h5");
    std::ofstream(p) << "hello";
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CHECK(r.error().find(p.string()) != std::string::npos);
  }
  SECTION("out-of-range index") {
    ProxyTable bad = t;
    bad.cluster[bad.proxyIndex(2, 5, 9)] = 20;  // K = 20
    const fs::path p = scratch("range.h5");
    REQUIRE(writeProxyCache(p, bad).ok());
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find(p.string()) != std::string::npos);
    CHECK(r.error().find("/proxies/cluster") != std::string::npos);
    CHECK(r.error().find("index 20 out of range at [2,5,9]") != std::string::npos);
  }
  SECTION("wrong dataset shape") {
    const fs::path p = scratch("shape.h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    REQUIRE(H5Ldelete(f, "/stats/seconds", H5P_DEFAULT) >= 0);
    const hsize_t dims[1] = {2};
    const hid_t space = H5Screate_simple(1, dims, nullptr);
    const hid_t set = H5Dcreate2(f, "/stats/seconds", H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                 H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(set);
    H5Sclose(space);
    H5Fclose(f);
    auto r = readProxyCache(p);
    REQUIRE_FALSE(r.ok());
    CAPTURE(r.error());
    CHECK(r.error().find("/stats/seconds: expected shape [5], found [2]") != std::string::npos);
  }
}
