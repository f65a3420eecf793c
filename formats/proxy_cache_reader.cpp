// Reading a proxy cache, versions 1 to 4 (readProxyCache, formats/proxy_cache.h; docs/formats.md
// has what each version adds): the checked attribute and dataset reads (Reader), the reading in
// named steps, one per group of datasets and per version's additions, and the two looks at a
// cache that do not read it whole (isProxyCacheFile, proxyCacheStorage). Neighbours:
// formats/proxy_cache_writer.cpp (the writer), formats/proxy_cache_mpi.cpp (the parallel
// writer), formats/hdf5_util.h (the HDF5 handle), formats/hdf5_integrity.h (the checksums).
#include "formats/proxy_cache.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "formats/hdf5_integrity.h"
#include "formats/hdf5_util.h"

namespace xiray {

namespace {

using hdf5::Handle;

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
                    std::to_string(values[i]) + " in element " +
                    std::to_string(i / perElement + 1));
    return Ok{};
  }
  Error fail(const std::string& what) const {
    return Error{"proxy cache '" + path.string() + "': " + what};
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
    std::string value;
    if (!hdf5::readFixedStringAttr(attr.get(), type.get(), value))
      return fail("attribute " + full + ": unreadable");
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
    if (H5Lexists(file, name, H5P_DEFAULT) <= 0)
      return fail("dataset " + std::string(name) + " missing");
    Handle set(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
    if (!set.valid()) return fail("dataset " + std::string(name) + " cannot be opened");
    const std::vector<hsize_t> dims = hdf5::datasetDims(set.get());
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

  /// Opens a dataset, checks its shape, reads it whole and verifies its checksum.
  Status readDataset(const char* name, const std::vector<hsize_t>& expected, hid_t memType,
                     void* data) {
    auto set = dataset(name, expected);
    if (!set) return Error{set.error()};
    return read(*set, name, memType, data);
  }

  Status requireConsistentChecksums() const {
    if (Status s = checksums.requireConsistent(); !s) return fail(s.error());
    return Ok{};
  }

  ChecksumTally checksums{"rebuild it with xiray-precompute"};
};

// ---- the steps of readProxyCache, in file order -------------------------------------------

/// The root attributes: format, version (1 to kProxyCacheVersion, into t.formatVersion), the
/// model hash (refused when it is not `expectedModelHash`, unless that is empty), generator and
/// creation date.
Status readRootAttributes(const Reader& rd, const std::string& expectedModelHash,
                          ProxyTable& t) {
  const hid_t f = rd.file;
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
  t.formatVersion = *version;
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
  return Ok{};
}

/// Version 3's /params attributes: the polynomial baseline's degree and (written by every
/// version 3 writer but the first of this version's development builds) the spline's size.
Status readVersion3Params(const Reader& rd, hid_t g, ProxyTable& t) {
  auto degree = rd.scalarAttr<int32_t>(g, "/params/", "baseline_degree", H5T_NATIVE_INT32);
  if (!degree) return Error{degree.error()};
  if (*degree < 0 || *degree > kProxyMaxBaselineDegree)
    return rd.fail("attribute /params/baseline_degree: expected 0.." +
                   std::to_string(kProxyMaxBaselineDegree) + ", found " +
                   std::to_string(*degree));
  t.baselineDegree = *degree;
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
  return Ok{};
}

/// /params: face points, control points, K (into `clusterCount`), tolerance and steps, and
/// version 3's additions.
Status readParams(const Reader& rd, ProxyTable& t, uint64_t& clusterCount) {
  const hid_t f = rd.file;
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
  if (t.formatVersion >= 3)
    if (Status s = readVersion3Params(rd, g, t); !s) return s;
  clusterCount = *clusters;
  return Ok{};
}

/// The element count E, from the shape of /elements/affine (at least one).
Result<hsize_t> readElementCount(const Reader& rd) {
  const hid_t f = rd.file;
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
  return e;
}

/// /elements/affine and /elements/degenerate (every version).
Status readElementFlags(Reader& rd, ProxyTable& t, hsize_t e) {
  t.affine.resize(e);
  t.degenerate.resize(e * 6);
  if (Status s = rd.readDataset("/elements/affine", {e}, H5T_NATIVE_UINT8, t.affine.data()); !s)
    return s;
  return rd.readDataset("/elements/degenerate", {e, 6}, H5T_NATIVE_UINT8, t.degenerate.data());
}

/// Version 2's /elements/baseline: each element's baseline kind (polynomial and spline from
/// version 3, each needing its /params attribute).
Status readBaselineKinds(Reader& rd, ProxyTable& t, hsize_t e) {
  if (Status s = rd.readDataset("/elements/baseline", {e}, H5T_NATIVE_UINT8, t.baseline.data());
      !s)
    return s;
  const int version = t.formatVersion;
  const auto last = version >= 3 ? ProxyBaseline::Spline : ProxyBaseline::Coordinates;
  for (hsize_t i = 0; i < e; ++i) {
    if (t.baseline[i] > static_cast<uint8_t>(last))
      return rd.fail(std::string("dataset /elements/baseline: expected 0 (xi-chord), 1 "
                                 "(coordinates)") +
                     (version >= 3 ? ", 2 (polynomial) or 3 (spline)" : "") + " at [" +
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
  return Ok{};
}

/// Version 4's /elements/stations: 0 (the default) or 2..kProxyMaxStations per element.
Status readVersion4Stations(Reader& rd, ProxyTable& t, hsize_t e) {
  t.stations.resize(e);
  if (Status s = rd.readDataset("/elements/stations", {e}, H5T_NATIVE_UINT8, t.stations.data());
      !s)
    return s;
  for (hsize_t i = 0; i < e; ++i)
    if (t.stations[i] == 1 || t.stations[i] > kProxyMaxStations)
      return rd.fail("dataset /elements/stations: expected 0 or 2.." +
                     std::to_string(kProxyMaxStations) + " at [" + std::to_string(i) +
                     "], found " + std::to_string(int(t.stations[i])));
  return Ok{};
}

/// Version 3's /elements/baseline_domain (with a polynomial or spline baseline): finite centres
/// and, for the fitted elements, positive half widths.
Status readBaselineDomain(Reader& rd, ProxyTable& t, hsize_t e) {
  t.baselineDomain.resize(e * 6);
  if (Status s = rd.readDataset("/elements/baseline_domain", {e, 6}, H5T_NATIVE_DOUBLE,
                                t.baselineDomain.data());
      !s)
    return s;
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
  return Ok{};
}

/// A float64 dataset of shape `dims` (E first) whose values must all be finite, into `values`
/// (`perElement` values per element).
Status readFiniteRows(Reader& rd, const char* name, const std::vector<hsize_t>& dims,
                      hsize_t perElement, std::vector<double>& values) {
  values.resize(dims[0] * perElement);
  if (Status s = rd.readDataset(name, dims, H5T_NATIVE_DOUBLE, values.data()); !s) return s;
  return rd.requireFinite(name, values, perElement);
}

/// Version 2's baselines: the kinds, version 4's stations, version 3's domain, spline and
/// polynomial fits, and the coordinate baseline's matrices.
Status readVersion2Baselines(Reader& rd, ProxyTable& t, hsize_t e) {
  if (Status s = readBaselineKinds(rd, t, e); !s) return s;
  if (t.formatVersion >= 4)
    if (Status s = readVersion4Stations(rd, t, e); !s) return s;
  if (t.baselineDegree > 0 || t.baselineSplineSize > 0)
    if (Status s = readBaselineDomain(rd, t, e); !s) return s;
  if (t.baselineSplineSize > 0) {
    const hsize_t n = t.baselineSplineSize, points = n * n * n;
    if (Status s = readFiniteRows(rd, "/elements/baseline_spline", {e, points, 3}, points * 3,
                                  t.baselineSpline);
        !s)
      return s;
  }
  if (t.baselineDegree > 0) {
    const hsize_t terms = proxyPolynomialTerms(t.baselineDegree);
    if (Status s = readFiniteRows(rd, "/elements/baseline_polynomial", {e, terms, 3}, terms * 3,
                                  t.baselinePolynomial);
        !s)
      return s;
  }
  return readFiniteRows(rd, "/elements/baseline_matrix", {e, 3, 3}, 9, t.baselineMatrix);
}

/// /proxies/cluster: uint16 (all ones = invalid) or uint32, every index < K or invalid.
Status readClusters(Reader& rd, ProxyTable& t, hsize_t e, uint64_t k) {
  const hsize_t p = t.pointsPerElement();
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
    if (Status s = rd.read(*set, "/proxies/cluster", H5T_NATIVE_UINT16, narrow.data()); !s)
      return s;
    for (size_t i = 0; i < narrow.size(); ++i)
      t.cluster[i] = narrow[i] == 0xffff ? kInvalidProxy : narrow[i];
  } else if (Status s = rd.read(*set, "/proxies/cluster", H5T_NATIVE_UINT32, t.cluster.data());
             !s) {
    return s;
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
  return Ok{};
}

/// /stats: the four float64 columns per element.
Status readStats(Reader& rd, ProxyTable& t, hsize_t e) {
  t.stats.resize(e);
  std::vector<double> column(e);
  const std::pair<const char*, double ProxyElementStats::*> columns[] = {
      {"/stats/fit_error", &ProxyElementStats::fitError},
      {"/stats/cluster_error", &ProxyElementStats::clusterError},
      {"/stats/invalid_fraction", &ProxyElementStats::invalidFraction},
      {"/stats/seconds", &ProxyElementStats::seconds}};
  for (const auto& [name, member] : columns) {
    if (Status s = rd.readDataset(name, {e}, H5T_NATIVE_DOUBLE, column.data()); !s) return s;
    for (hsize_t i = 0; i < e; ++i) t.stats[i].*member = column[i];
  }
  return Ok{};
}

}  // namespace

Result<ProxyTable> readProxyCache(const std::filesystem::path& path,
                                  const std::string& expectedModelHash) {
  Reader rd{path};
  Result<Handle> file = hdf5::openReadOnly(path);
  if (!file) return rd.fail(file.error());
  rd.file = file->get();

  ProxyTable t;
  if (Status s = readRootAttributes(rd, expectedModelHash, t); !s) return Error{s.error()};
  uint64_t k = 0;
  if (Status s = readParams(rd, t, k); !s) return Error{s.error()};
  auto e = readElementCount(rd);
  if (!e) return Error{e.error()};
  t.elementCount = static_cast<int>(*e);
  if (Status s = readElementFlags(rd, t, *e); !s) return Error{s.error()};
  // Version 1 has no baselines: every element is xi-chord, with a zero matrix.
  t.baseline.assign(*e, 0);
  t.baselineMatrix.assign(*e * 9, 0.0);
  if (t.formatVersion >= 2)
    if (Status s = readVersion2Baselines(rd, t, *e); !s) return Error{s.error()};
  if (Status s = readClusters(rd, t, *e, k); !s) return Error{s.error()};
  const hsize_t interior = t.interiorControlPoints();
  t.centroids.resize(k * interior * 3);
  if (Status s = rd.readDataset("/proxies/centroids", {k, interior, 3}, H5T_NATIVE_FLOAT,
                                t.centroids.data());
      !s)
    return Error{s.error()};
  if (Status s = readStats(rd, t, *e); !s) return Error{s.error()};
  if (Status s = rd.requireConsistentChecksums(); !s) return Error{s.error()};
  XIRAY_CHECK(t.consistent());
  return t;
}

bool isProxyCacheFile(const std::filesystem::path& path) {
  hdf5::quiet();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  if (H5Fis_hdf5(path.string().c_str()) <= 0) return false;
  Handle file(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) return false;
  Reader rd{path, file.get()};
  auto format = rd.stringAttr(file.get(), "/", "format");
  return format && *format == kProxyCacheFormat;
}

Result<ProxyCacheStorage> proxyCacheStorage(const std::filesystem::path& path) {
  Reader rd{path};
  Result<Handle> file = hdf5::openReadOnly(path);
  if (!file) return rd.fail(file.error());
  ProxyCacheStorage out;
  std::error_code ec;
  out.fileBytes = std::filesystem::file_size(path, ec);
  for (const char* name :
       {"/elements/degenerate", "/elements/affine", "/elements/baseline",
        "/elements/baseline_matrix", "/elements/baseline_domain", "/elements/baseline_polynomial",
        "/elements/baseline_spline", "/elements/stations", "/proxies/cluster", "/proxies/centroids",
        "/stats/fit_error", "/stats/cluster_error", "/stats/invalid_fraction", "/stats/seconds"}) {
    if (H5Lexists(file->get(), name + 1, H5P_DEFAULT) <= 0) continue;
    Handle set(H5Dopen2(file->get(), name, H5P_DEFAULT), H5Dclose);
    if (!set.valid()) continue;
    ProxyCacheDatasetStorage d;
    d.name = name;
    const std::vector<hsize_t> dims = hdf5::datasetDims(set.get());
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
