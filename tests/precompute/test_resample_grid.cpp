// The resampling grid (precompute/resample_grid.h) on an analytic model, and its HDF5 file
// (formats/resample_grid_io.h): round trip and refusals.
#include <catch2/catch.hpp>

#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/bernstein.h"
#include "core/model.h"
#include "core/model_hash.h"
#include "formats/resample_grid_io.h"
#include "precompute/resample_grid.h"

using namespace xiray;

namespace {

double linearField(const Eigen::Vector3d& x) { return 0.1 + 0.3 * x[0] - 0.2 * x[1] + 0.5 * x[2]; }

/// Two unit cubes meeting along an edge: [0,1]³ and [1,2]×[0,1]×[1,2] (identity maps), so the
/// box [0,2]×[0,1]×[0,2] is half empty. The field is linearField, exact in degree 1.
Model lShapedCubes() {
  Model m;
  m.name = "two-cubes";
  Field f;
  f.name = "linear";
  for (const Eigen::Vector3d& lo : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 1)}) {
    BernsteinVolume geometry({1, 1, 1}, 3), values({1, 1, 1}, 1);
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          const Eigen::Vector3d x = lo + Eigen::Vector3d(i, j, k);
          for (int c = 0; c < 3; ++c) geometry.at(i, j, k, c) = x[c];
          values.at(i, j, k, 0) = linearField(x);
        }
    m.elements.emplace_back(CoordinateSystem{}, geometry);
    f.bernstein.push_back(values);
  }
  m.fields.push_back(f);
  return m;
}

bool insideLShape(const Eigen::Vector3d& x) {
  const double t = 1e-12;
  if (x[1] < -t || x[1] > 1 + t || x[0] < -t || x[0] > 2 + t || x[2] < -t || x[2] > 2 + t)
    return false;
  return (x[0] <= 1 + t && x[2] <= 1 + t) || (x[0] >= 1 - t && x[2] >= 1 - t);
}

std::filesystem::path tempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("xiray_resample_" + name);
}

ResampleGrid buildTestGrid(const Model& model) {
  Result<ScalarFieldRef> field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  ResampleOptions options;
  options.samples = 10;  // spacing 2/9: no sample on the planes x = 1 or z = 1
  options.generator = "test";
  Result<ResampleGrid> grid = buildResampleGrid(model, *field, options);
  REQUIRE(grid.ok());
  return std::move(*grid);
}

}  // namespace

TEST_CASE("Resample grid: linear field on two cubes is exact, mask matches the shape",
          "[precompute]") {
  const Model model = lShapedCubes();
  Result<ScalarFieldRef> field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  ResampleOptions options;
  options.samples = 10;
  ResampleReport report;
  Result<ResampleGrid> built = buildResampleGrid(model, *field, options, &report);
  REQUIRE(built.ok());
  const ResampleGrid& g = *built;
  // N = 10 on the longest axis (x; z ties), cubic voxels: y gets ceil(1 / (2/9)) + 1 = 6.
  REQUIRE(g.size == std::array<int, 3>{10, 6, 10});
  REQUIRE(g.spacing == Approx(2.0 / 9.0).epsilon(1e-15));
  REQUIRE(g.modelHash == modelGeometryHashString(model));
  REQUIRE(g.consistent());
  size_t inside = 0;
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i) {
        const Eigen::Vector3d x = g.position(i, j, k);
        const size_t v = g.index(i, j, k);
        CAPTURE(i, j, k, x.transpose(), g.values[v]);
        REQUIRE(bool(g.inside[v]) == insideLShape(x));
        if (g.inside[v]) {
          ++inside;
          REQUIRE(std::abs(g.values[v] - linearField(x)) <= 1e-12);
        }
      }
  // y ∈ {0, 2/9, 4/9, 6/9, 8/9} inside (5 rows); x, z ∈ {0..4}·2/9 or {5..9}·2/9: 25 + 25.
  REQUIRE(inside == 5 * 50);
  REQUIRE(report.insideVoxels == inside);
  REQUIRE(report.voxels == 600);
  // Outside voxels next to the shape hold the mean of their inside 26-neighbours.
  const int i = 5, j = 2, k = 4;  // x = 10/9, z = 8/9: outside, next to both cubes
  REQUIRE(!g.inside[g.index(i, j, k)]);
  double sum = 0.0;
  int count = 0;
  for (int c = k - 1; c <= k + 1; ++c)
    for (int b = j - 1; b <= j + 1; ++b)
      for (int a = i - 1; a <= i + 1; ++a)
        if (insideLShape(g.position(a, b, c))) {
          sum += linearField(g.position(a, b, c));
          ++count;
        }
  REQUIRE(count > 0);
  REQUIRE(std::abs(g.values[g.index(i, j, k)] - sum / count) <= 1e-12);
  // Far outside (y = 10/9 row is next to the shape; nothing is farther here): value range.
  REQUIRE(g.valueMin == Approx(linearField({0, 8.0 / 9.0, 0})).margin(1e-12));
  REQUIRE(g.valueMax == Approx(linearField({2, 0, 2})).margin(1e-12));
}

TEST_CASE("Resample grid: bad options are refused", "[precompute]") {
  const Model model = lShapedCubes();
  Result<ScalarFieldRef> field = resolveScalarField(model, "linear");
  REQUIRE(field.ok());
  ResampleOptions options;
  options.samples = 1;
  Result<ResampleGrid> g = buildResampleGrid(model, *field, options);
  REQUIRE(!g.ok());
  CAPTURE(g.error());
  REQUIRE(g.error().find("found 1") != std::string::npos);
}

TEST_CASE("Resample grid file: round trip and refusals", "[formats]") {
  const Model model = lShapedCubes();
  const ResampleGrid g = buildTestGrid(model);
  const auto path = tempPath("roundtrip.h5");
  REQUIRE(writeResampleGrid(path, g).ok());

  SECTION("round trip is exact") {
    Result<ResampleGrid> r = readResampleGrid(path, modelGeometryHashString(model));
    if (!r) FAIL(r.error());
    REQUIRE(r->size == g.size);
    REQUIRE(r->origin == g.origin);
    REQUIRE(r->spacing == g.spacing);
    REQUIRE(r->values == g.values);
    REQUIRE(r->inside == g.inside);
    REQUIRE(r->valueMin == g.valueMin);
    REQUIRE(r->valueMax == g.valueMax);
    REQUIRE(r->modelHash == g.modelHash);
    REQUIRE(r->field == "linear");
    REQUIRE(r->generator == "test");
    REQUIRE(r->created == g.created);
  }
  SECTION("a grid of other geometry is refused") {
    Result<ResampleGrid> r = readResampleGrid(path, "fnv1a64:0123456789abcdef");
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    REQUIRE(r.error().find(path.string()) != std::string::npos);
    REQUIRE(r.error().find("model_hash") != std::string::npos);
    REQUIRE(r.error().find("fnv1a64:0123456789abcdef") != std::string::npos);
    REQUIRE(r.error().find(g.modelHash) != std::string::npos);
  }
  SECTION("a wrong version is refused") {
    {
      hid_t f = H5Fopen(path.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      REQUIRE(f >= 0);
      hid_t a = H5Aopen(f, "version", H5P_DEFAULT);
      const int32_t two = 2;
      REQUIRE(H5Awrite(a, H5T_NATIVE_INT32, &two) >= 0);
      H5Aclose(a);
      H5Fclose(f);
    }
    Result<ResampleGrid> r = readResampleGrid(path);
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    REQUIRE(r.error().find("/version: expected 1, found 2") != std::string::npos);
  }
  SECTION("a truncated file is refused") {
    const auto bytes = std::filesystem::file_size(path);
    std::filesystem::resize_file(path, bytes / 2);
    Result<ResampleGrid> r = readResampleGrid(path);
    REQUIRE(!r.ok());
    CAPTURE(r.error());
    REQUIRE(r.error().find(path.string()) != std::string::npos);
  }
  SECTION("a missing file is refused") {
    Result<ResampleGrid> r = readResampleGrid(tempPath("missing.h5"));
    REQUIRE(!r.ok());
    REQUIRE(r.error().find("file not found") != std::string::npos);
  }
  std::filesystem::remove(path);
  // The atomic write left no temporary file behind.
  for (const auto& entry : std::filesystem::directory_iterator(path.parent_path()))
    REQUIRE(entry.path().filename().string().find("xiray_resample_roundtrip.h5.tmp") ==
            std::string::npos);
}
