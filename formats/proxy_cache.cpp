#include "formats/proxy_cache.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <utility>

#include "formats/atomic_file.h"
#include "formats/hdf5_integrity.h"
#ifdef XIRAY_MPI
#include "formats/proxy_cache_mpi.h"
#endif

namespace xiray {

namespace {

/// Owns an HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = -1;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

void quietHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string str(const std::filesystem::path& p) { return p.string(); }

// ---- writing -------------------------------------------------------------------------------

bool writeStringAttr(hid_t loc, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<size_t>(value.size(), 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) return false;
  std::string padded = value;
  if (padded.empty()) padded.push_back('\0');
  return H5Awrite(attr.get(), type.get(), padded.data()) >= 0;
}

template <typename T>
bool writeScalarAttr(hid_t loc, const char* name, hid_t fileType, hid_t memType, T value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(loc, name, fileType, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  return attr.valid() && H5Awrite(attr.get(), memType, &value) >= 0;
}

/// Creates a dataset (chunked, shuffled and deflated when `chunk` is given). Collective in a
/// parallel file (every rank passes the same arguments).
Handle createDataset(hid_t loc, const char* name, hid_t fileType, const std::vector<hsize_t>& dims,
                     const std::vector<hsize_t>& chunk = {}) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!chunk.empty()) {
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), 6);
  }
  return Handle(H5Dcreate2(loc, name, fileType, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                H5Dclose);
}

/// Where one writer's part of a cache lies: `table` holds element rows [firstRow, firstRow +
/// table.elementCount) of totalRows and centroids [firstCentroid, firstCentroid +
/// table.clusterCount()) of totalCentroids. A serial write holds all of both.
struct CachePart {
  hsize_t firstRow = 0, totalRows = 0;
  hsize_t firstCentroid = 0, totalCentroids = 0;
  hid_t transfer = H5P_DEFAULT;  ///< dataset transfer properties (collective MPI-IO when parallel)
  /// The CRC-32 of a whole dataset from this writer's part of it: its CRC, its byte count and
  /// its first row (formats/hdf5_integrity.h). Collective in a parallel write; empty (the part
  /// is the whole) in a serial one.
  std::function<uint32_t(uint32_t crc, uint64_t bytes, hsize_t first)> wholeChecksum;
};

/// Writes rows [first, first + rows) (along the first dimension) of a dataset of shape `dims`
/// from `data`, through the part's transfer property list (collective in a parallel file:
/// every rank calls it, a rank with no rows too), then the dataset's `crc32` attribute over all
/// its rows. A dataset with no values gets the CRC of no bytes.
bool writeRows(const Handle& set, hid_t memType, const std::vector<hsize_t>& dims, hsize_t first,
               hsize_t rows, const void* data, const CachePart& part) {
  if (!set.valid()) return false;
  hsize_t total = 1, rowValues = 1;
  for (hsize_t d : dims) total *= d;
  for (size_t i = 1; i < dims.size(); ++i) rowValues *= dims[i];
  const uint64_t bytes = total == 0 ? 0 : rows * rowValues * H5Tget_size(memType);
  uint32_t crc = checksumBytes(data, bytes);
  if (part.wholeChecksum) crc = part.wholeChecksum(crc, bytes, first);
  if (total == 0) return writeDatasetChecksum(set.get(), crc);
  Handle fileSpace(H5Dget_space(set.get()), H5Sclose);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = first;
  count[0] = rows;
  const unsigned char none = 0;
  Handle memSpace;
  if (rows == 0) {
    const hsize_t one = 1;
    memSpace = Handle(H5Screate_simple(1, &one, nullptr), H5Sclose);
    if (H5Sselect_none(memSpace.get()) < 0 || H5Sselect_none(fileSpace.get()) < 0) return false;
    data = &none;
  } else {
    memSpace = Handle(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                      H5Sclose);
    if (H5Sselect_hyperslab(fileSpace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr) < 0)
      return false;
  }
  return H5Dwrite(set.get(), memType, memSpace.get(), fileSpace.get(), part.transfer, data) >= 0 &&
         writeDatasetChecksum(set.get(), crc);
}

/// Writes the attributes, groups and datasets of docs/design.md §8 into an open file; returns the
/// name of what could not be written, or an empty string. Every rank of a parallel write calls
/// it with the same header and totals.
std::string writeCacheContents(hid_t f, const ProxyTable& table, const CachePart& part) {
  if (!writeStringAttr(f, "format", kProxyCacheFormat) ||
      !writeScalarAttr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT32,
                       static_cast<int32_t>(kProxyCacheVersion)) ||
      !writeStringAttr(f, "model_hash", table.modelHash) ||
      !writeStringAttr(f, "generator", table.generator) ||
      !writeStringAttr(f, "created", table.created))
    return "root attributes";

  const uint64_t k = part.totalCentroids;
  {
    Handle params(H5Gcreate2(f, "params", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    const hid_t g = params.get();
    if (!params.valid() ||
        !writeScalarAttr(g, "face_points", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(table.facePoints)) ||
        !writeScalarAttr(g, "control_points", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(table.controlPoints)) ||
        !writeScalarAttr(g, "clusters", H5T_STD_U64LE, H5T_NATIVE_UINT64, k) ||
        !writeScalarAttr(g, "tolerance", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, table.tolerance) ||
        !writeScalarAttr(g, "steps", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(table.steps)) ||
        !writeScalarAttr(g, "baseline_degree", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(table.baselineDegree)) ||
        !writeScalarAttr(g, "baseline_spline", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(table.baselineSplineSize)))
      return "/params";
  }
  const hsize_t e = part.totalRows, p = table.pointsPerElement();
  const hsize_t first = part.firstRow, rows = table.elementCount;
  {
    Handle elements(H5Gcreate2(f, "elements", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    Handle degenerate = createDataset(elements.get(), "degenerate", H5T_STD_U8LE, {e, 6});
    Handle affine = createDataset(elements.get(), "affine", H5T_STD_U8LE, {e});
    Handle baseline = createDataset(elements.get(), "baseline", H5T_STD_U8LE, {e});
    Handle matrix = createDataset(elements.get(), "baseline_matrix", H5T_IEEE_F64LE, {e, 3, 3});
    if (!writeRows(degenerate, H5T_NATIVE_UINT8, {e, 6}, first, rows, table.degenerate.data(),
                   part) ||
        !writeRows(affine, H5T_NATIVE_UINT8, {e}, first, rows, table.affine.data(), part) ||
        !writeRows(baseline, H5T_NATIVE_UINT8, {e}, first, rows, table.baseline.data(), part) ||
        !writeRows(matrix, H5T_NATIVE_DOUBLE, {e, 3, 3}, first, rows,
                   table.baselineMatrix.data(), part))
      return "/elements";
    // Version 4: the run-time stations per element (a table built without them gets the
    // count that readers of older caches assume).
    std::vector<uint8_t> stations(table.stations);
    if (stations.empty()) stations.assign(rows, static_cast<uint8_t>(kProxyDefaultStations));
    Handle stationSet = createDataset(elements.get(), "stations", H5T_STD_U8LE, {e});
    if (!writeRows(stationSet, H5T_NATIVE_UINT8, {e}, first, rows, stations.data(), part))
      return "/elements";
    if (table.baselineDegree > 0 || table.baselineSplineSize > 0) {
      Handle domain = createDataset(elements.get(), "baseline_domain", H5T_IEEE_F64LE, {e, 6});
      if (!writeRows(domain, H5T_NATIVE_DOUBLE, {e, 6}, first, rows, table.baselineDomain.data(),
                     part))
        return "/elements";
    }
    if (table.baselineDegree > 0) {
      const hsize_t terms = proxyPolynomialTerms(table.baselineDegree);
      Handle poly =
          createDataset(elements.get(), "baseline_polynomial", H5T_IEEE_F64LE, {e, terms, 3});
      if (!writeRows(poly, H5T_NATIVE_DOUBLE, {e, terms, 3}, first, rows,
                     table.baselinePolynomial.data(), part))
        return "/elements";
    }
    if (table.baselineSplineSize > 0) {
      const hsize_t n = table.baselineSplineSize, points = n * n * n;
      Handle spline =
          createDataset(elements.get(), "baseline_spline", H5T_IEEE_F64LE, {e, points, 3});
      if (!writeRows(spline, H5T_NATIVE_DOUBLE, {e, points, 3}, first, rows,
                     table.baselineSpline.data(), part))
        return "/elements";
    }
  }
  {
    Handle proxies(H5Gcreate2(f, "proxies", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    bool ok;
    if (k <= 0xffff) {
      std::vector<uint16_t> narrow(table.cluster.size());
      for (size_t i = 0; i < narrow.size(); ++i)
        narrow[i] = table.cluster[i] == kInvalidProxy ? uint16_t{0xffff}
                                                      : static_cast<uint16_t>(table.cluster[i]);
      Handle set = createDataset(proxies.get(), "cluster", H5T_STD_U16LE, {e, p, p}, {1, p, p});
      ok = writeRows(set, H5T_NATIVE_UINT16, {e, p, p}, first, rows, narrow.data(), part);
    } else {
      Handle set = createDataset(proxies.get(), "cluster", H5T_STD_U32LE, {e, p, p}, {1, p, p});
      ok = writeRows(set, H5T_NATIVE_UINT32, {e, p, p}, first, rows, table.cluster.data(), part);
    }
    const hsize_t interior = table.interiorControlPoints();
    std::vector<hsize_t> chunk;
    if (k > 0) chunk = {std::min<hsize_t>(k, 4096), interior, 3};
    Handle centroids = createDataset(proxies.get(), "centroids", H5T_IEEE_F32LE, {k, interior, 3},
                                     chunk);
    ok = ok && writeRows(centroids, H5T_NATIVE_FLOAT, {k, interior, 3}, part.firstCentroid,
                         table.clusterCount(), table.centroids.data(), part);
    if (!ok) return "/proxies";
  }
  {
    Handle stats(H5Gcreate2(f, "stats", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    std::vector<double> column(rows);
    auto put = [&](const char* name, double ProxyElementStats::*member) {
      for (hsize_t i = 0; i < rows; ++i) column[i] = table.stats[i].*member;
      Handle set = createDataset(stats.get(), name, H5T_IEEE_F64LE, {e});
      return writeRows(set, H5T_NATIVE_DOUBLE, {e}, first, rows, column.data(), part);
    };
    if (!put("fit_error", &ProxyElementStats::fitError) ||
        !put("cluster_error", &ProxyElementStats::clusterError) ||
        !put("invalid_fraction", &ProxyElementStats::invalidFraction) ||
        !put("seconds", &ProxyElementStats::seconds))
      return "/stats";
  }
  if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) return "file (flush)";
  return {};
}

// ---- reading -------------------------------------------------------------------------------

struct Reader {
  Reader(std::filesystem::path p, hid_t f = -1) : path(std::move(p)), file(f) {}

  std::filesystem::path path;
  hid_t file = -1;

  /// Fails on the first non-finite value of a dataset read per element (`perElement` values
  /// each), naming the value and its element.
  Status requireFinite(const char* dataset, const std::vector<double>& values,
                       size_t perElement) const {
    for (size_t i = 0; i < values.size(); ++i)
      if (!std::isfinite(values[i]))
        return fail(std::string("dataset ") + dataset + ": expected finite values, found " +
                    std::to_string(values[i]) + " in element " + std::to_string(i / perElement + 1));
    return Ok{};
  }
  Error fail(const std::string& what) const {
    return Error{"proxy cache '" + str(path) + "': " + what};
  }

  bool hasAttr(hid_t loc, const char* name) const { return H5Aexists(loc, name) > 0; }

  Result<std::string> stringAttr(hid_t loc, const char* where, const char* name) const {
    const std::string full = std::string(where) + name;
    if (!hasAttr(loc, name)) return fail("attribute " + full + " missing");
    Handle attr(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
    Handle type(H5Aget_type(attr.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_STRING)
      return fail("attribute " + full + ": expected a string");
    if (H5Tis_variable_str(type.get()) > 0) {
      Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem.get(), H5T_VARIABLE);
      char* text = nullptr;
      if (H5Aread(attr.get(), mem.get(), &text) < 0 || !text)
        return fail("attribute " + full + ": unreadable");
      std::string value(text);
      H5free_memory(text);
      return value;
    }
    const size_t size = H5Tget_size(type.get());
    std::string value(size, '\0');
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), size);
    H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
    if (H5Aread(attr.get(), mem.get(), value.data()) < 0)
      return fail("attribute " + full + ": unreadable");
    value.resize(std::strlen(value.c_str()));
    return value;
  }

  template <typename T>
  Result<T> scalarAttr(hid_t loc, const char* where, const char* name, hid_t memType) const {
    const std::string full = std::string(where) + name;
    if (!hasAttr(loc, name)) return fail("attribute " + full + " missing");
    Handle attr(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
    Handle space(H5Aget_space(attr.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) != 1)
      return fail("attribute " + full + ": expected a scalar");
    Handle type(H5Aget_type(attr.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT)
      return fail("attribute " + full + ": expected a number");
    T value{};
    if (H5Aread(attr.get(), memType, &value) < 0)
      return fail("attribute " + full + ": unreadable");
    return value;
  }

  /// Opens a dataset and checks its shape.
  Result<Handle> dataset(const char* name, const std::vector<hsize_t>& expected) const {
    if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return fail("dataset " + std::string(name) + " missing");
    Handle set(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
    if (!set.valid()) return fail("dataset " + std::string(name) + " cannot be opened");
    Handle space(H5Dget_space(set.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(std::max(rank, 0));
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    if (dims != expected) {
      auto fmt = [](const std::vector<hsize_t>& d) {
        std::string s = "[";
        for (size_t i = 0; i < d.size(); ++i) {
          if (i > 0) s += ",";
          s += std::to_string(d[i]);
        }
        return s + "]";
      };
      return fail("dataset " + std::string(name) + ": expected shape " + fmt(expected) +
                  ", found " + fmt(dims));
    }
    return set;
  }

  /// Reads a whole dataset in `memType` and verifies its checksum (formats/hdf5_integrity.h).
  Status read(const Handle& set, const char* name, hid_t memType, void* data) {
    Handle space(H5Dget_space(set.get()), H5Sclose);
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    if (n > 0 && H5Dread(set.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
      return fail(unreadableDataset(name, checksums.rebuild()));
    const size_t bytes = static_cast<size_t>(std::max<hssize_t>(n, 0)) * H5Tget_size(memType);
    if (Status s = checksums.check(set.get(), name, data, bytes); !s) return fail(s.error());
    return Ok{};
  }

  Status requireConsistentChecksums() const {
    if (Status s = checksums.requireConsistent(); !s) return fail(s.error());
    return Ok{};
  }

  ChecksumTally checksums{"rebuild it with xiray-precompute"};
};

}  // namespace

Status writeProxyCache(const std::filesystem::path& path, const ProxyTable& table) {
  XIRAY_CHECK(table.consistent());
  quietHdf5();
  AtomicFile atomic(path);
  const std::string tmp = atomic.temporaryPath().string();
  auto failed = [&](const std::string& what) {
    return Error{"proxy cache '" + str(path) + "': cannot write " + what + " (temporary '" +
                 tmp + "')"};
  };
  {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) return failed("file");
    CachePart all;
    all.totalRows = static_cast<hsize_t>(table.elementCount);
    all.totalCentroids = table.clusterCount();
    if (const std::string what = writeCacheContents(file.get(), table, all); !what.empty())
      return failed(what);
  }
  return atomic.commit();
}

Result<ProxyTable> readProxyCache(const std::filesystem::path& path,
                                  const std::string& expectedModelHash) {
  quietHdf5();
  Reader rd{path};
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return rd.fail("file not found");
  Handle file(H5Fopen(str(path).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid())
    return rd.fail("cannot be opened as HDF5 (not an HDF5 file, or truncated or corrupted)");
  rd.file = file.get();
  const hid_t f = file.get();

  ProxyTable t;
  auto format = rd.stringAttr(f, "/", "format");
  if (!format) return Error{format.error()};
  if (*format != kProxyCacheFormat)
    return rd.fail("attribute /format: expected \"" + std::string(kProxyCacheFormat) +
                   "\", found \"" + *format + "\"");
  auto version = rd.scalarAttr<int32_t>(f, "/", "version", H5T_NATIVE_INT32);
  if (!version) return Error{version.error()};
  if (*version < 1 || *version > kProxyCacheVersion)
    return rd.fail("attribute /version: expected 1 to " + std::to_string(kProxyCacheVersion) +
                   ", found " + std::to_string(*version));
  auto hash = rd.stringAttr(f, "/", "model_hash");
  if (!hash) return Error{hash.error()};
  if (!expectedModelHash.empty() && *hash != expectedModelHash)
    return rd.fail("attribute /model_hash: expected \"" + expectedModelHash + "\" (the model's "
                   "geometry), found \"" + *hash + "\": the cache belongs to other geometry");
  t.modelHash = *hash;
  auto generator = rd.stringAttr(f, "/", "generator");
  if (!generator) return Error{generator.error()};
  t.generator = *generator;
  auto created = rd.stringAttr(f, "/", "created");
  if (!created) return Error{created.error()};
  t.created = *created;

  if (H5Lexists(f, "params", H5P_DEFAULT) <= 0) return rd.fail("group /params missing");
  Handle params(H5Gopen2(f, "params", H5P_DEFAULT), H5Gclose);
  const hid_t g = params.get();
  auto kFace = rd.scalarAttr<int32_t>(g, "/params/", "face_points", H5T_NATIVE_INT32);
  auto cPoints = rd.scalarAttr<int32_t>(g, "/params/", "control_points", H5T_NATIVE_INT32);
  auto clusters = rd.scalarAttr<uint64_t>(g, "/params/", "clusters", H5T_NATIVE_UINT64);
  auto tolerance = rd.scalarAttr<double>(g, "/params/", "tolerance", H5T_NATIVE_DOUBLE);
  auto steps = rd.scalarAttr<int32_t>(g, "/params/", "steps", H5T_NATIVE_INT32);
  for (const std::string* err :
       {kFace ? nullptr : &kFace.error(), cPoints ? nullptr : &cPoints.error(),
        clusters ? nullptr : &clusters.error(), tolerance ? nullptr : &tolerance.error(),
        steps ? nullptr : &steps.error()})
    if (err) return Error{*err};
  if (*kFace < 2 || *kFace > 64)
    return rd.fail("attribute /params/face_points: expected 2..64, found " +
                   std::to_string(*kFace));
  if (*cPoints < 3 || *cPoints > kMaxControlPoints)
    return rd.fail("attribute /params/control_points: expected 3.." +
                   std::to_string(kMaxControlPoints) + ", found " + std::to_string(*cPoints));
  t.facePoints = *kFace;
  t.controlPoints = *cPoints;
  t.tolerance = *tolerance;
  t.steps = *steps;
  if (*version >= 3) {
    auto degree = rd.scalarAttr<int32_t>(g, "/params/", "baseline_degree", H5T_NATIVE_INT32);
    if (!degree) return Error{degree.error()};
    if (*degree < 0 || *degree > kProxyMaxBaselineDegree)
      return rd.fail("attribute /params/baseline_degree: expected 0.." +
                     std::to_string(kProxyMaxBaselineDegree) + ", found " +
                     std::to_string(*degree));
    t.baselineDegree = *degree;
    // Written by every version 3 writer but the first of this version's development builds.
    if (H5Aexists(g, "baseline_spline") > 0) {
      auto spline = rd.scalarAttr<int32_t>(g, "/params/", "baseline_spline", H5T_NATIVE_INT32);
      if (!spline) return Error{spline.error()};
      if (*spline != 0 && (*spline < kProxyMinBaselineSpline || *spline > kProxyMaxBaselineSpline))
        return rd.fail("attribute /params/baseline_spline: expected 0 or " +
                       std::to_string(kProxyMinBaselineSpline) + ".." +
                       std::to_string(kProxyMaxBaselineSpline) + ", found " +
                       std::to_string(*spline));
      t.baselineSplineSize = *spline;
    }
  }
  const uint64_t k = *clusters;

  // Element count from /elements/affine.
  if (H5Lexists(f, "elements", H5P_DEFAULT) <= 0 ||
      H5Lexists(f, "elements/affine", H5P_DEFAULT) <= 0)
    return rd.fail("dataset /elements/affine missing");
  hsize_t e = 0;
  {
    Handle set(H5Dopen2(f, "elements/affine", H5P_DEFAULT), H5Dclose);
    Handle space(H5Dget_space(set.get()), H5Sclose);
    if (H5Sget_simple_extent_ndims(space.get()) != 1)
      return rd.fail("dataset /elements/affine: expected rank 1");
    H5Sget_simple_extent_dims(space.get(), &e, nullptr);
  }
  if (e == 0) return rd.fail("dataset /elements/affine: expected at least one element, found 0");
  t.elementCount = static_cast<int>(e);
  const hsize_t p = t.pointsPerElement(), interior = t.interiorControlPoints();

  t.affine.resize(e);
  t.degenerate.resize(e * 6);
  {
    auto set = rd.dataset("/elements/affine", {e});
    if (!set) return Error{set.error()};
    if (auto s = rd.read(*set, "/elements/affine", H5T_NATIVE_UINT8, t.affine.data()); !s)
      return Error{s.error()};
  }
  {
    auto set = rd.dataset("/elements/degenerate", {e, 6});
    if (!set) return Error{set.error()};
    if (auto s = rd.read(*set, "/elements/degenerate", H5T_NATIVE_UINT8, t.degenerate.data()); !s)
      return Error{s.error()};
  }
  t.formatVersion = *version;
  t.baseline.assign(e, 0);
  t.baselineMatrix.assign(e * 9, 0.0);
  if (*version >= 2) {
    {
      auto set = rd.dataset("/elements/baseline", {e});
      if (!set) return Error{set.error()};
      if (auto s = rd.read(*set, "/elements/baseline", H5T_NATIVE_UINT8, t.baseline.data()); !s)
        return Error{s.error()};
      const auto last = *version >= 3 ? ProxyBaseline::Spline : ProxyBaseline::Coordinates;
      for (hsize_t i = 0; i < e; ++i) {
        if (t.baseline[i] > static_cast<uint8_t>(last))
          return rd.fail(std::string("dataset /elements/baseline: expected 0 (xi-chord), 1 "
                                     "(coordinates)") +
                         (*version >= 3 ? ", 2 (polynomial) or 3 (spline)" : "") + " at [" +
                         std::to_string(i) + "], found " + std::to_string(int(t.baseline[i])));
        if (t.baseline[i] == static_cast<uint8_t>(ProxyBaseline::Polynomial) &&
            t.baselineDegree == 0)
          return rd.fail("dataset /elements/baseline: element " + std::to_string(i + 1) +
                         " has the polynomial baseline, but /params/baseline_degree is 0");
        if (t.baseline[i] == static_cast<uint8_t>(ProxyBaseline::Spline) &&
            t.baselineSplineSize == 0)
          return rd.fail("dataset /elements/baseline: element " + std::to_string(i + 1) +
                         " has the spline baseline, but /params/baseline_spline is 0");
      }
    }
    if (*version >= 4) {
      t.stations.resize(e);
      auto set = rd.dataset("/elements/stations", {e});
      if (!set) return Error{set.error()};
      if (auto s = rd.read(*set, "/elements/stations", H5T_NATIVE_UINT8, t.stations.data()); !s)
        return Error{s.error()};
      for (hsize_t i = 0; i < e; ++i)
        if (t.stations[i] == 1 || t.stations[i] > kProxyMaxStations)
          return rd.fail("dataset /elements/stations: expected 0 or 2.." +
                         std::to_string(kProxyMaxStations) + " at [" + std::to_string(i) +
                         "], found " + std::to_string(int(t.stations[i])));
    }
    if (t.baselineDegree > 0 || t.baselineSplineSize > 0) {
      t.baselineDomain.resize(e * 6);
      auto domain = rd.dataset("/elements/baseline_domain", {e, 6});
      if (!domain) return Error{domain.error()};
      if (auto s = rd.read(*domain, "/elements/baseline_domain", H5T_NATIVE_DOUBLE,
                           t.baselineDomain.data());
          !s)
        return Error{s.error()};
      for (size_t i = 0; i < t.baselineDomain.size(); ++i) {
        const double v = t.baselineDomain[i];
        const uint8_t kind = t.baseline[i / 6];
        const bool fitted = kind == static_cast<uint8_t>(ProxyBaseline::Polynomial) ||
                            kind == static_cast<uint8_t>(ProxyBaseline::Spline);
        if (!std::isfinite(v) || (fitted && i % 6 >= 3 && !(v > 0.0)))
          return rd.fail("dataset /elements/baseline_domain: expected finite centres and "
                         "positive half widths, found " + std::to_string(v) + " in element " +
                         std::to_string(i / 6 + 1));
      }
    }
    if (t.baselineSplineSize > 0) {
      const hsize_t n = t.baselineSplineSize, points = n * n * n;
      t.baselineSpline.resize(e * points * 3);
      auto spline = rd.dataset("/elements/baseline_spline", {e, points, 3});
      if (!spline) return Error{spline.error()};
      if (auto s = rd.read(*spline, "/elements/baseline_spline", H5T_NATIVE_DOUBLE,
                           t.baselineSpline.data());
          !s)
        return Error{s.error()};
      if (auto s = rd.requireFinite("/elements/baseline_spline", t.baselineSpline, points * 3);
          !s)
        return Error{s.error()};
    }
    if (t.baselineDegree > 0) {
      const hsize_t terms = proxyPolynomialTerms(t.baselineDegree);
      t.baselinePolynomial.resize(e * terms * 3);
      auto poly = rd.dataset("/elements/baseline_polynomial", {e, terms, 3});
      if (!poly) return Error{poly.error()};
      if (auto s = rd.read(*poly, "/elements/baseline_polynomial", H5T_NATIVE_DOUBLE,
                           t.baselinePolynomial.data());
          !s)
        return Error{s.error()};
      if (auto s = rd.requireFinite("/elements/baseline_polynomial", t.baselinePolynomial,
                                    terms * 3);
          !s)
        return Error{s.error()};
    }
    auto set = rd.dataset("/elements/baseline_matrix", {e, 3, 3});
    if (!set) return Error{set.error()};
    if (auto s = rd.read(*set, "/elements/baseline_matrix", H5T_NATIVE_DOUBLE,
                         t.baselineMatrix.data());
        !s)
      return Error{s.error()};
    if (auto s = rd.requireFinite("/elements/baseline_matrix", t.baselineMatrix, 9); !s)
      return Error{s.error()};
  }
  {
    auto set = rd.dataset("/proxies/cluster", {e, p, p});
    if (!set) return Error{set.error()};
    Handle type(H5Dget_type(set->get()), H5Tclose);
    const size_t size = H5Tget_size(type.get());
    if (H5Tget_class(type.get()) != H5T_INTEGER || H5Tget_sign(type.get()) != H5T_SGN_NONE ||
        (size != 2 && size != 4))
      return rd.fail("dataset /proxies/cluster: expected uint16 or uint32 values, found another "
                     "type (" + std::to_string(size) + " bytes)");
    t.cluster.resize(e * p * p);
    if (size == 2) {
      std::vector<uint16_t> narrow(t.cluster.size());
      if (auto s = rd.read(*set, "/proxies/cluster", H5T_NATIVE_UINT16, narrow.data()); !s)
        return Error{s.error()};
      for (size_t i = 0; i < narrow.size(); ++i)
        t.cluster[i] = narrow[i] == 0xffff ? kInvalidProxy : narrow[i];
    } else if (auto s = rd.read(*set, "/proxies/cluster", H5T_NATIVE_UINT32, t.cluster.data());
               !s) {
      return Error{s.error()};
    }
    for (size_t i = 0; i < t.cluster.size(); ++i) {
      const uint32_t c = t.cluster[i];
      if (c != kInvalidProxy && c >= k) {
        const size_t el = i / (p * p), rest = i % (p * p);
        return rd.fail("dataset /proxies/cluster: index " + std::to_string(c) +
                       " out of range at [" + std::to_string(el) + "," +
                       std::to_string(rest / p) + "," + std::to_string(rest % p) +
                       "]: expected < K = " + std::to_string(k) + " or the invalid value");
      }
    }
  }
  {
    auto set = rd.dataset("/proxies/centroids", {k, interior, 3});
    if (!set) return Error{set.error()};
    t.centroids.resize(k * interior * 3);
    if (auto s = rd.read(*set, "/proxies/centroids", H5T_NATIVE_FLOAT, t.centroids.data()); !s)
      return Error{s.error()};
  }
  t.stats.resize(e);
  std::vector<double> column(e);
  const std::pair<const char*, double ProxyElementStats::*> columns[] = {
      {"/stats/fit_error", &ProxyElementStats::fitError},
      {"/stats/cluster_error", &ProxyElementStats::clusterError},
      {"/stats/invalid_fraction", &ProxyElementStats::invalidFraction},
      {"/stats/seconds", &ProxyElementStats::seconds}};
  for (const auto& [name, member] : columns) {
    auto set = rd.dataset(name, {e});
    if (!set) return Error{set.error()};
    if (auto s = rd.read(*set, name, H5T_NATIVE_DOUBLE, column.data()); !s) return Error{s.error()};
    for (hsize_t i = 0; i < e; ++i) t.stats[i].*member = column[i];
  }
  if (auto s = rd.requireConsistentChecksums(); !s) return Error{s.error()};
  XIRAY_CHECK(t.consistent());
  return t;
}

bool isProxyCacheFile(const std::filesystem::path& path) {
  quietHdf5();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  if (H5Fis_hdf5(str(path).c_str()) <= 0) return false;
  Handle file(H5Fopen(str(path).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return false;
  Reader rd{path, file.get()};
  auto format = rd.stringAttr(file.get(), "/", "format");
  return format && *format == kProxyCacheFormat;
}

Result<ProxyCacheStorage> proxyCacheStorage(const std::filesystem::path& path) {
  quietHdf5();
  Reader rd{path};
  Handle file(H5Fopen(str(path).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return rd.fail("cannot be opened as HDF5");
  ProxyCacheStorage out;
  std::error_code ec;
  out.fileBytes = std::filesystem::file_size(path, ec);
  for (const char* name :
       {"/elements/degenerate", "/elements/affine", "/elements/baseline",
        "/elements/baseline_matrix", "/elements/baseline_domain", "/elements/baseline_polynomial",
        "/elements/baseline_spline", "/elements/stations", "/proxies/cluster", "/proxies/centroids", "/stats/fit_error", "/stats/cluster_error", "/stats/invalid_fraction", "/stats/seconds"}) {
    if (H5Lexists(file.get(), name + 1, H5P_DEFAULT) <= 0) continue;
    Handle set(H5Dopen2(file.get(), name, H5P_DEFAULT), H5Dclose);
    if (!set.valid()) continue;
    ProxyCacheDatasetStorage d;
    d.name = name;
    Handle space(H5Dget_space(set.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(std::max(rank, 0));
    if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    Handle type(H5Dget_type(set.get()), H5Tclose);
    const size_t size = H5Tget_size(type.get());
    const bool isFloat = H5Tget_class(type.get()) == H5T_FLOAT;
    d.type = (isFloat ? "float" : "uint") + std::to_string(size * 8);
    uint64_t n = 1;
    for (hsize_t v : dims) {
      d.shape.push_back(v);
      n *= v;
    }
    d.logicalBytes = n * size;
    d.storedBytes = H5Dget_storage_size(set.get());
    d.hasChecksum = H5Aexists(set.get(), kDatasetChecksumAttribute) > 0;
    out.datasets.push_back(d);
  }
  return out;
}

}  // namespace xiray

#ifdef XIRAY_MPI
#ifndef H5_HAVE_PARALLEL
#error "XIRAY_MPI needs the parallel HDF5 library (libhdf5-openmpi-dev)"
#endif

namespace xiray {

namespace {

/// Broadcasts a string from `root`.
void broadcastString(MPI_Comm comm, std::string& text, int root) {
  uint64_t size = text.size();
  MPI_Bcast(&size, 1, MPI_UINT64_T, root, comm);
  text.resize(size);
  if (size > 0) MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, root, comm);
}

/// Collective: the CRC-32 of a dataset whose parts (their CRC, byte count and first row) the
/// ranks hold, combined in row order (crc32_combine), so that it equals the serial writer's.
uint32_t wholeChecksum(MPI_Comm comm, uint32_t crc, uint64_t bytes, hsize_t firstRow) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  const uint64_t mine[3] = {static_cast<uint64_t>(firstRow), bytes, crc};
  std::vector<uint64_t> all(3 * static_cast<size_t>(ranks));
  MPI_Allgather(mine, 3, MPI_UINT64_T, all.data(), 3, MPI_UINT64_T, comm);
  std::vector<int> order(ranks);
  for (int r = 0; r < ranks; ++r) order[r] = r;
  // Empty parts add nothing; the others are disjoint, so their first rows order them.
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return all[3 * a] < all[3 * b]; });
  uint32_t whole = checksumBytes(nullptr, 0);
  for (int r : order)
    whole = combineChecksums(whole, static_cast<uint32_t>(all[3 * r + 2]), all[3 * r + 1]);
  return whole;
}

}  // namespace

Status writeProxyCacheParallel(MPI_Comm comm, const std::filesystem::path& path,
                               const ProxyTable& part, const ProxyCacheSlice& slice) {
  XIRAY_CHECK(part.consistent());
  XIRAY_CHECK(slice.firstElement >= 0 &&
              slice.firstElement + part.elementCount <= slice.totalElements);
  XIRAY_CHECK(slice.firstCentroid + part.clusterCount() <= slice.totalCentroids);
  quietHdf5();
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  // Rank 0 owns the temporary file (beside the final one) and the rename.
  std::unique_ptr<AtomicFile> atomic;
  std::string tmp;
  if (rank == 0) {
    atomic = std::make_unique<AtomicFile>(path);
    tmp = atomic->temporaryPath().string();
  }
  broadcastString(comm, tmp, 0);
  auto failed = [&](int where, const std::string& what) {
    return Error{"proxy cache '" + str(path) + "': rank " + std::to_string(where) + " of " +
                 std::to_string(ranks) + " cannot write " + what + " (temporary '" + tmp + "')"};
  };

  std::string what;
  {
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    H5Pset_fapl_mpio(fapl.get(), comm, MPI_INFO_NULL);
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
    if (!file.valid()) {
      what = "file";
    } else {
      Handle transfer(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
      // Filtered (deflated) datasets are written collectively only.
      H5Pset_dxpl_mpio(transfer.get(), H5FD_MPIO_COLLECTIVE);
      CachePart mine;
      mine.firstRow = static_cast<hsize_t>(slice.firstElement);
      mine.totalRows = static_cast<hsize_t>(slice.totalElements);
      mine.firstCentroid = slice.firstCentroid;
      mine.totalCentroids = slice.totalCentroids;
      mine.transfer = transfer.get();
      mine.wholeChecksum = [&](uint32_t crc, uint64_t bytes, hsize_t firstRow) {
        return wholeChecksum(comm, crc, bytes, firstRow);
      };
      what = writeCacheContents(file.get(), part, mine);
    }
  }  // the collective close

  // The first rank that failed names the failure; every rank returns it.
  int failing = what.empty() ? ranks : rank, first = ranks;
  MPI_Allreduce(&failing, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first < ranks) {
    broadcastString(comm, what, first);
    return failed(first, what);
  }
  std::string renamed;
  if (rank == 0)
    if (auto s = atomic->commit(); !s) renamed = s.error();
  broadcastString(comm, renamed, 0);
  if (!renamed.empty()) return Error{"proxy cache '" + str(path) + "': " + renamed};
  return Ok{};
}

}  // namespace xiray
#endif  // XIRAY_MPI
