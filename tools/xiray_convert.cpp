// xiray-convert: converts models between EX (Version 3) and VTU Lagrange hexahedra, and reports
// how far the written model is from the original (conversion to VTU interpolates curvilinear
// elements in world space, so it is exact only for rectangular cartesian elements of degree <=
// the chosen order).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/model.h"
#include "core/refine.h"
#include "formats/ex_writer.h"
#include "formats/model_io.h"
#include "formats/vtu.h"
#include "tools/cli_common.h"

namespace {

using namespace xiray;

enum class OutputKind { Vtu, Ex };

std::optional<OutputKind> outputKind(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".vtu") return OutputKind::Vtu;
  if (ext == ".exf" || ext == ".ex3" || ext == ".exfile") return OutputKind::Ex;
  return std::nullopt;
}

struct ConversionError {
  double maxDistance = 0.0;  ///< world units, over the sampled ξ
  double diagonal = 0.0;
  double volumeBefore = 0.0, volumeAfter = 0.0;
};

/// Compares the geometry of two models with the same element order at `samples` random ξ per
/// element (seeded, so reruns agree).
Result<ConversionError> compareGeometry(const Model& a, const Model& b, int samples) {
  if (a.elements.size() != b.elements.size())
    return Error{"the written model has " + std::to_string(b.elements.size()) +
                 " elements, expected " + std::to_string(a.elements.size())};
  ConversionError r;
  r.diagonal = a.bounds().diagonal();
  r.volumeBefore = modelVolume(a);
  r.volumeAfter = modelVolume(b);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (size_t e = 0; e < a.elements.size(); ++e)
    for (int s = 0; s < samples; ++s) {
      const Eigen::Vector3d xi{unit(rng), unit(rng), unit(rng)};
      r.maxDistance = std::max(
          r.maxDistance, (a.elements[e].worldFromXi(xi) - b.elements[e].worldFromXi(xi)).norm());
    }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "xiray-convert: convert a model to EX Version 3 (.exf) or VTU Lagrange hexahedra (.vtu), "
      "then read the written file back and report the geometric difference."};
  std::string input, output;
  int order = 3, samples = 64;
  bool binary = false, legacyVtu = false, verify = true;
  std::string refine;
  app.add_option("IN", input, modelSpecHelp())->required();
  app.add_option("OUT", output, "output file: .exf/.ex3/.exfile (EX Version 3) or .vtu")->required();
  app.add_option("--order", order, "VTU Lagrange order 1..3 in every direction")
      ->check(CLI::Range(1, 3))
      ->capture_default_str();
  app.add_flag("--binary", binary, "VTU: base64 + zlib data arrays instead of ASCII");
  app.add_flag("--legacy-vtu", legacyVtu,
               "VTU: version 1.0 with the VTK 8 node numbering (for readers before VTK 9.1)");
  app.add_flag("!--no-verify", verify, "do not read the written file back");
  app.add_option("--samples", samples, "random ξ per element for the verification")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--refine", refine,
                 "split every element exactly into N×N×N (or N1×N2×N3) sub-elements of the same "
                 "degrees and basis before writing: N or N1,N2,N3, each 1..16");
  bool elevate = false;
  app.add_flag("--elevate", elevate,
               "raise the geometry to degree 3 (cubic) in every direction where it is lower "
               "(exact; such directions become c.Lagrange)");
  std::optional<OutputKind> kind;
  std::array<int, 3> splits{1, 1, 1};
  if (auto code = parseCommandLine(app, argc, argv, [&] {
        if (!refine.empty()) {
          Result<std::array<int, 3>> parsed = parseRefineSplits(refine);
          if (!parsed) throw CLI::ValidationError("--refine", parsed.error());
          splits = *parsed;
        }
        kind = outputKind(output);
        if (!kind)
          throw CLI::ValidationError("OUT", "unknown output extension '" +
                                                std::filesystem::path(output).extension().string() +
                                                "' (expected .exf, .ex3, .exfile or .vtu)");
      }))
    return *code;
  // Before the model is read: OUT can be written.
  if (auto code = checkOutputs("xiray-convert", {{"OUT", output}})) return *code;

  Result<Model> model = loadModel(input);
  if (!model) {
    std::fprintf(stderr, "xiray-convert: %s\n", model.error().c_str());
    return kExitFailure;
  }
  if (splits != std::array<int, 3>{1, 1, 1} || elevate) {
    Result<Model> refined = refineModel(*model, splits, elevate ? 3 : 0);
    if (!refined) {
      std::fprintf(stderr, "xiray-convert: %s\n", refined.error().c_str());
      return kExitFailure;
    }
    std::printf("refined %zu elements into %zu (%d×%d×%d each%s)\n", model->elements.size(),
                refined->elements.size(), splits[0], splits[1], splits[2],
                elevate ? ", geometry raised to cubic" : "");
    model = std::move(refined);
  }
  Status written = Ok{};
  if (*kind == OutputKind::Vtu) {
    VtuWriteOptions options;
    options.encoding =
        binary ? VtuWriteOptions::Encoding::BinaryZlib : VtuWriteOptions::Encoding::Ascii;
    options.legacyNodeOrdering = legacyVtu;
    written = writeVtuModel(*model, output, order, options);
  } else {
    std::vector<std::string> skipped;
    written = writeExModel(*model, output, &skipped);
    for (const std::string& name : skipped)
      std::fprintf(stderr,
                   "xiray-convert: warning: grid field '%s' cannot be expressed in EX and was "
                   "not written\n",
                   name.c_str());
  }
  if (!written) {
    std::fprintf(stderr, "xiray-convert: %s\n", written.error().c_str());
    return kExitFailure;
  }
  std::printf("wrote %s (%zu elements, %zu fields)\n", output.c_str(), model->elements.size(),
              model->fields.size());
  if (!verify) return kExitOk;

  Result<Model> back = loadModel(output);
  if (!back) {
    std::fprintf(stderr, "xiray-convert: reading the written file back failed: %s\n",
                 back.error().c_str());
    return kExitFailure;
  }
  Result<ConversionError> error = compareGeometry(*model, *back, samples);
  if (!error) {
    std::fprintf(stderr, "xiray-convert: %s: %s\n", output.c_str(), error.error().c_str());
    return kExitFailure;
  }
  std::printf("geometry difference: max %.3g (%.3g of the bounding-box diagonal) over %d ξ per "
              "element\n",
              error->maxDistance, error->maxDistance / error->diagonal, samples);
  std::printf("volume: %.12g -> %.12g (relative change %.3g)\n", error->volumeBefore,
              error->volumeAfter, (error->volumeAfter - error->volumeBefore) / error->volumeBefore);
  return kExitOk;
}
