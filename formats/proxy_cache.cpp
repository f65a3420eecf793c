#include "formats/proxy_cache.h"

#include <hdf5.h>

#include <algorithm>
#include <cstring>

#include "formats/atomic_file.h"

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

bool writeDataset(hid_t loc, const char* name, hid_t fileType, hid_t memType,
                  const std::vector<hsize_t>& dims, const void* data,
                  const std::vector<hsize_t>& chunk = {}) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!chunk.empty()) {
    H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), 6);
  }
  Handle set(H5Dcreate2(loc, name, fileType, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
             H5Dclose);
  if (!set.valid()) return false;
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total == 0) return true;
  return H5Dwrite(set.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0;
}

// ---- reading -------------------------------------------------------------------------------

struct Reader {
  std::filesystem::path path;
  hid_t file = -1;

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

  Status read(const Handle& set, const char* name, hid_t memType, void* data) const {
    Handle space(H5Dget_space(set.get()), H5Sclose);
    if (H5Sget_simple_extent_npoints(space.get()) == 0) return Ok{};
    if (H5Dread(set.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
      return fail("dataset " + std::string(name) +
                  " cannot be read (truncated or corrupted file)");
    return Ok{};
  }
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
    const hid_t f = file.get();
    if (!writeStringAttr(f, "format", kProxyCacheFormat) ||
        !writeScalarAttr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT32,
                         static_cast<int32_t>(kProxyCacheVersion)) ||
        !writeStringAttr(f, "model_hash", table.modelHash) ||
        !writeStringAttr(f, "generator", table.generator) ||
        !writeStringAttr(f, "created", table.created))
      return failed("root attributes");

    const uint64_t k = table.clusterCount();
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
                           static_cast<int32_t>(table.steps)))
        return failed("/params");
    }
    const hsize_t e = table.elementCount, p = table.pointsPerElement();
    {
      Handle elements(H5Gcreate2(f, "elements", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      if (!writeDataset(elements.get(), "degenerate", H5T_STD_U8LE, H5T_NATIVE_UINT8, {e, 6},
                        table.degenerate.data()) ||
          !writeDataset(elements.get(), "affine", H5T_STD_U8LE, H5T_NATIVE_UINT8, {e},
                        table.affine.data()))
        return failed("/elements");
    }
    {
      Handle proxies(H5Gcreate2(f, "proxies", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      bool ok;
      if (k <= 0xffff) {
        std::vector<uint16_t> narrow(table.cluster.size());
        for (size_t i = 0; i < narrow.size(); ++i)
          narrow[i] = table.cluster[i] == kInvalidProxy ? uint16_t{0xffff}
                                                        : static_cast<uint16_t>(table.cluster[i]);
        ok = writeDataset(proxies.get(), "cluster", H5T_STD_U16LE, H5T_NATIVE_UINT16, {e, p, p},
                          narrow.data(), {1, p, p});
      } else {
        ok = writeDataset(proxies.get(), "cluster", H5T_STD_U32LE, H5T_NATIVE_UINT32, {e, p, p},
                          table.cluster.data(), {1, p, p});
      }
      const hsize_t interior = table.interiorControlPoints();
      std::vector<hsize_t> chunk;
      if (k > 0) chunk = {std::min<hsize_t>(k, 4096), interior, 3};
      ok = ok && writeDataset(proxies.get(), "centroids", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                              {k, interior, 3}, table.centroids.data(), chunk);
      if (!ok) return failed("/proxies");
    }
    {
      Handle stats(H5Gcreate2(f, "stats", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      std::vector<double> column(e);
      auto put = [&](const char* name, double ProxyElementStats::*member) {
        for (hsize_t i = 0; i < e; ++i) column[i] = table.stats[i].*member;
        return writeDataset(stats.get(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {e},
                            column.data());
      };
      if (!put("fit_error", &ProxyElementStats::fitError) ||
          !put("cluster_error", &ProxyElementStats::clusterError) ||
          !put("invalid_fraction", &ProxyElementStats::invalidFraction) ||
          !put("seconds", &ProxyElementStats::seconds))
        return failed("/stats");
    }
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) return failed("file (flush)");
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
  if (*version != kProxyCacheVersion)
    return rd.fail("attribute /version: expected " + std::to_string(kProxyCacheVersion) +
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
       {"/elements/degenerate", "/elements/affine", "/proxies/cluster", "/proxies/centroids",
        "/stats/fit_error", "/stats/cluster_error", "/stats/invalid_fraction", "/stats/seconds"}) {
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
    out.datasets.push_back(d);
  }
  return out;
}

}  // namespace xiray
