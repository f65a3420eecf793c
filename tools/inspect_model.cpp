#include "tools/inspect_model.h"

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "core/model_summary.h"
#include "formats/model_io.h"

namespace xiray {

namespace {

nlohmann::json toJson(const ModelSummary& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["source"] = s.source;
  j["elements"] = s.elements;
  j["nodes"] = s.nodes;
  j["bases"] = s.bases;
  j["coordinate_systems"] = s.coordinateSystems;
  j["volume"] = s.volume;
  j["volume_quadrature_points"] = s.quadraturePoints;
  j["bounding_box"] = {{"min", {s.bounds.lo[0], s.bounds.lo[1], s.bounds.lo[2]}},
                       {"max", {s.bounds.hi[0], s.bounds.hi[1], s.bounds.hi[2]}}};
  nlohmann::json fields = nlohmann::json::array();
  for (const FieldSummary& f : s.fields)
    fields.push_back({{"name", f.name},
                      {"representation", f.representation},
                      {"components", f.components},
                      {"component_names", f.componentNames},
                      {"elements_defined", f.elementsDefined},
                      {"min", f.lo},
                      {"max", f.hi}});
  j["fields"] = fields;
  nlohmann::json degenerate = nlohmann::json::array();
  // Elements as people count them: "element" is 1-based (file order, as in the text report),
  // "index" the 0-based position.
  for (auto [e, f] : s.degenerateFaces)
    degenerate.push_back({{"element", e + 1}, {"index", e}, {"face", f}});
  j["degenerate_faces"] = degenerate;
  nlohmann::json nonPositive = nlohmann::json::array();
  for (int e : s.nonPositiveJacobian) nonPositive.push_back(e + 1);
  j["elements_nonpositive_det_j"] = nonPositive;
  return j;
}

void printText(const ModelSummary& s) {
  std::printf("model            %s (%s)\n", s.name.c_str(), s.source.c_str());
  std::printf("elements         %zu\n", s.elements);
  std::printf("nodes            %zu\n", s.nodes);
  for (const auto& [basis, count] : s.bases) std::printf("basis            %s  × %d\n", basis.c_str(), count);
  for (const auto& [cs, count] : s.coordinateSystems)
    std::printf("coordinates      %s  × %d\n", cs.c_str(), count);
  std::printf("volume           %.12g  (Gauss %d³, |det J|)\n", s.volume, s.quadraturePoints);
  std::printf("bounding box     [%.6g, %.6g] × [%.6g, %.6g] × [%.6g, %.6g]\n", s.bounds.lo[0],
              s.bounds.hi[0], s.bounds.lo[1], s.bounds.hi[1], s.bounds.lo[2], s.bounds.hi[2]);
  std::printf("degenerate faces %zu", s.degenerateFaces.size());
  for (size_t i = 0; i < s.degenerateFaces.size() && i < 12; ++i)
    std::printf("%s e%d/f%d", i ? "," : "", s.degenerateFaces[i].first + 1,
                s.degenerateFaces[i].second);
  std::printf("%s\n", s.degenerateFaces.size() > 12 ? ", …" : "");
  std::printf("det J <= 0       %zu element(s)", s.nonPositiveJacobian.size());
  for (size_t i = 0; i < s.nonPositiveJacobian.size() && i < 12; ++i)
    std::printf("%s %d", i ? "," : "", s.nonPositiveJacobian[i] + 1);
  std::printf("\n");
  std::printf("fields           %zu\n", s.fields.size());
  for (const FieldSummary& f : s.fields) {
    std::printf("  %-24s %-9s %d component(s) on %d element(s)\n", f.name.c_str(),
                f.representation.c_str(), f.components, f.elementsDefined);
    for (int c = 0; c < f.components; ++c) {
      const std::string label =
          c < static_cast<int>(f.componentNames.size()) ? f.componentNames[c] : std::to_string(c);
      std::printf("    %-22s [%.6g, %.6g]%s\n", label.c_str(), f.lo[c], f.hi[c],
                  f.representation == "bernstein" ? " (control-value bound)" : "");
    }
  }
  std::printf("(element numbers count from 1 in file order)\n");
}

}  // namespace

int inspectModelMain(const std::string& spec, bool json, int quadraturePoints) {
  Result<Model> model = loadModel(spec);
  if (!model) {
    std::fprintf(stderr, "xiray-inspect: %s\n", model.error().c_str());
    return 1;
  }
  const ModelSummary summary = summarizeModel(*model, quadraturePoints);
  if (json)
    std::cout << toJson(summary).dump(2) << "\n";
  else
    printText(summary);
  return 0;
}

}  // namespace xiray
