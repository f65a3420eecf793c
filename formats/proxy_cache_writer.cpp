// Writing a proxy cache (docs/design.md §8, docs/formats.md): the datasets row by row with
// their CRC-32s, the whole file's contents (formats/proxy_cache_writer.h) and the serial,
// atomic writeProxyCache (formats/proxy_cache.h). Neighbours: formats/proxy_cache_reader.cpp
// (the reader), formats/proxy_cache_mpi.cpp (the parallel writer), formats/hdf5_util.h (the
// HDF5 handle and attribute helpers).
#include "formats/proxy_cache_writer.h"

#include <hdf5.h>

#include <algorithm>
#include <vector>

#include "formats/atomic_file.h"
#include "formats/hdf5_integrity.h"
#include "formats/hdf5_util.h"
#include "formats/proxy_cache.h"

namespace xiray {

namespace {

using hdf5::Handle;

template <typename T>
bool writeScalarAttr(hid_t loc, const char* name, hid_t fileType, hid_t memType, T value) {
  return hdf5::writeNumberAttr(loc, name, fileType, memType, 0, &value);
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

/// Writes rows [first, first + rows) (along the first dimension) of a dataset of shape `dims`
/// from `data`, through the part's transfer property list (collective in a parallel file:
/// every rank calls it, a rank with no rows too), then the dataset's `crc32` attribute over all
/// its rows. A dataset with no values gets the CRC of no bytes.
bool writeRows(const Handle& set, hid_t memType, const std::vector<hsize_t>& dims, hsize_t first,
               hsize_t rows, const void* data, const ProxyCachePart& part) {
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

}  // namespace

std::string writeProxyCacheContents(hid_t f, const ProxyTable& table,
                                    const ProxyCachePart& part) {
  if (!hdf5::writeStringAttr(f, "format", kProxyCacheFormat) ||
      !writeScalarAttr(f, "version", H5T_STD_I32LE, H5T_NATIVE_INT32,
                       static_cast<int32_t>(kProxyCacheVersion)) ||
      !hdf5::writeStringAttr(f, "model_hash", table.modelHash) ||
      !hdf5::writeStringAttr(f, "generator", table.generator) ||
      !hdf5::writeStringAttr(f, "created", table.created))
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

Status writeProxyCache(const std::filesystem::path& path, const ProxyTable& table) {
  XIRAY_CHECK(table.consistent());
  hdf5::quiet();
  AtomicFile atomic(path);
  const std::string tmp = atomic.temporaryPath().string();
  auto failed = [&](const std::string& what) {
    return Error{"proxy cache '" + path.string() + "': cannot write " + what + " (temporary '" +
                 tmp + "')"};
  };
  {
    Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) return failed("file");
    ProxyCachePart all;
    all.totalRows = static_cast<hsize_t>(table.elementCount);
    all.totalCentroids = table.clusterCount();
    if (const std::string what = writeProxyCacheContents(file.get(), table, all); !what.empty())
      return failed(what);
  }
  return atomic.commit();
}

}  // namespace xiray
