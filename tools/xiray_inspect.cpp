// xiray-inspect: summaries of models (elements, bases, fields, volume, bounds, degenerate faces),
// of proxy caches (tools/inspect_cache.h) and of resample grids. An .h5 file that is none of
// these readably (empty, truncated, not HDF5, another format) is refused with the reason.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "formats/hdf5_probe.h"
#include "formats/model_io.h"
#include "formats/proxy_cache.h"
#include "formats/resample_grid_io.h"
#include "tools/cli_common.h"
#include "tools/inspect_cache.h"
#include "tools/inspect_model.h"

namespace {

namespace fs = std::filesystem;

/// An HDF5 file by its name (.h5, .hdf5, .he5) or by its signature.
bool looksLikeHdf5(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".h5" || ext == ".hdf5" || ext == ".he5") return true;
  return xiray::hasHdf5Signature(path);
}

/// Says on stderr (so that --json output stays one object) when a cache was written before
/// dataset checksums: its values are read unverified.
void noteUnverifiedCache(const fs::path& path) {
  auto storage = xiray::proxyCacheStorage(path);
  if (!storage) return;  // the cache report names the problem
  int without = 0;
  for (const auto& d : storage->datasets) without += d.hasChecksum ? 0 : 1;
  if (without > 0)
    std::fprintf(stderr,
                 "xiray-inspect: note: proxy cache '%s': %d of %zu datasets carry no crc32 "
                 "checksum (written before checksums): their values are not verified\n",
                 path.string().c_str(), without, storage->datasets.size());
}

/// The resample grid branch: header, grid, value range, inside fraction, checksum state.
int inspectGridMain(int argc, char** argv) {
  CLI::App app{"xiray-inspect GRID: print the summary of a resample grid (xiray-precompute "
               "--resample)"};
  std::string input;
  bool json = false;
  app.add_option("GRID", input, "resample grid (.h5)")->required();
  app.add_flag("--json", json, "print one JSON object instead of text");
  if (auto code = xiray::parseCommandLine(app, argc, argv)) return *code;
  bool verified = false;
  auto grid = xiray::readResampleGrid(input, {}, &verified);
  if (!grid) {
    std::fprintf(stderr, "xiray-inspect: %s\n", grid.error().c_str());
    return xiray::kExitFailure;
  }
  size_t inside = 0;
  for (uint8_t v : grid->inside) inside += v;
  const double fraction = static_cast<double>(inside) / static_cast<double>(grid->voxelCount());
  const char* checksums = verified ? "verified" : "absent (written before checksums), not verified";
  if (json) {
    const nlohmann::json out = {
        {"file", input},
        {"format", xiray::kResampleGridFormat},
        {"model_hash", grid->modelHash},
        {"field", grid->field},
        {"field_hash", grid->fieldHash},
        {"generator", grid->generator},
        {"created", grid->created},
        {"size", {grid->size[0], grid->size[1], grid->size[2]}},
        {"origin", {grid->origin[0], grid->origin[1], grid->origin[2]}},
        {"spacing", grid->spacing},
        {"value_range", {grid->valueMin, grid->valueMax}},
        {"inside_fraction", fraction},
        {"checksums_verified", verified}};
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("resample grid '%s'\n", input.c_str());
    std::printf("  model hash   %s\n  field        %s (values %s)\n  generator    %s\n"
                "  created      %s\n",
                grid->modelHash.c_str(), grid->field.c_str(),
                grid->fieldHash.empty() ? "not recorded" : grid->fieldHash.c_str(),
                grid->generator.c_str(), grid->created.c_str());
    std::printf("  size         %d x %d x %d (%zu voxels), spacing %.6g, origin (%.6g, %.6g, "
                "%.6g)\n",
                grid->size[0], grid->size[1], grid->size[2], grid->voxelCount(), grid->spacing,
                grid->origin[0], grid->origin[1], grid->origin[2]);
    std::printf("  values       %.6g .. %.6g over the inside voxels (%.2f %% inside)\n",
                grid->valueMin, grid->valueMax, 100.0 * fraction);
    std::printf("  checksums    %s\n", checksums);
  }
  return xiray::kExitOk;
}

/// An HDF5-looking file that is not a readable proxy cache: a grid, or a refusal with the
/// reason.
int inspectHdf5Main(int argc, char** argv) {
  const fs::path path = argv[1];
  const xiray::Hdf5Probe probe = xiray::probeHdf5File(path);
  if (!probe.readable) {
    std::fprintf(stderr,
                 "xiray-inspect: '%s' looks like an xiray HDF5 file (a proxy cache or a resample "
                 "grid) that cannot be read: %s\n",
                 path.string().c_str(), probe.problem.c_str());
    return xiray::kExitFailure;
  }
  if (probe.format == xiray::kResampleGridFormat) return inspectGridMain(argc, argv);
  if (probe.format == xiray::kProxyCacheFormat) return xiray::inspectCacheMain(argc, argv);
  std::fprintf(stderr,
               "xiray-inspect: '%s' is an HDF5 file but not an xiray one: root attribute "
               "/format expected \"%s\" or \"%s\", found %s\n",
               path.string().c_str(), xiray::kProxyCacheFormat, xiray::kResampleGridFormat,
               probe.format.empty() ? "none" : ("\"" + probe.format + "\"").c_str());
  return xiray::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) {
  // A proxy cache as the first argument selects the cache report, which has its own options;
  // any other HDF5 file (by name or signature) a grid report or a refusal saying why.
  if (argc >= 2 && argv[1][0] != '-') {
    if (xiray::isProxyCachePath(argv[1])) {
      noteUnverifiedCache(argv[1]);
      return xiray::inspectCacheMain(argc, argv);
    }
    if (looksLikeHdf5(argv[1])) return inspectHdf5Main(argc, argv);
  }

  CLI::App app{
      "xiray-inspect: print the summary of a finite element model (elements, nodes, bases, "
      "coordinate systems, fields with ranges, volume, bounding box, degenerate faces, elements "
      "with det J <= 0), of a proxy cache or of a resample grid.\n"
      "  xiray-inspect MODEL [--json] [--quadrature N]\n"
      "  xiray-inspect CACHE [--model MODEL --validate N] [--element E --export rays.vtp] "
      "[--plot errors.png] [--json]   (run 'xiray-inspect CACHE --help' for the cache options)\n"
      "  xiray-inspect GRID [--json]"};
  std::string input;
  bool json = false;
  int quadrature = 4;
  app.add_option("MODEL", input,
                 xiray::modelSpecHelp() + ", or a proxy cache or resample grid (.h5)")
      ->required();
  app.add_flag("--json", json, "print one JSON object instead of text");
  app.add_option("--quadrature", quadrature, "Gauss points per direction for the volume (1..8)")
      ->check(CLI::Range(1, 8));
  if (auto code = xiray::parseCommandLine(app, argc, argv)) return *code;
  return xiray::inspectModelMain(input, json, quadrature);
}
