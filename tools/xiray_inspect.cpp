// xiray-inspect: summaries of models (elements, bases, fields, volume, bounds, degenerate faces)
// and of proxy caches (tools/inspect_cache.h).
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "formats/model_io.h"
#include "tools/cli_common.h"
#include "tools/inspect_cache.h"
#include "tools/inspect_model.h"

int main(int argc, char** argv) {
  // A proxy cache as the first argument selects the cache report, which has its own options.
  if (argc >= 2 && argv[1][0] != '-' && xiray::isProxyCachePath(argv[1]))
    return xiray::inspectCacheMain(argc, argv);

  CLI::App app{
      "xiray-inspect: print the summary of a finite element model (elements, nodes, bases, "
      "coordinate systems, fields with ranges, volume, bounding box, degenerate faces, elements "
      "with det J <= 0), or of a proxy cache.\n"
      "  xiray-inspect MODEL [--json] [--quadrature N]\n"
      "  xiray-inspect CACHE [--model MODEL --validate N] [--element E --export rays.vtp] "
      "[--plot errors.png] [--json]   (run 'xiray-inspect CACHE --help' for the cache options)"};
  std::string input;
  bool json = false;
  int quadrature = 4;
  app.add_option("MODEL", input, xiray::modelSpecHelp() + ", or a proxy cache (.h5)")->required();
  app.add_flag("--json", json, "print one JSON object instead of text");
  app.add_option("--quadrature", quadrature, "Gauss points per direction for the volume (1..8)")
      ->check(CLI::Range(1, 8));
  if (auto code = xiray::parseCommandLine(app, argc, argv)) return *code;
  return xiray::inspectModelMain(input, json, quadrature);
}
