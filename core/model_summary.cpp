#include "core/model_summary.h"

#include "core/faces.h"

namespace xiray {

ModelSummary summarizeModel(const Model& model, int quadraturePoints) {
  ModelSummary s;
  s.name = model.name;
  s.source = model.source;
  s.elements = model.elements.size();
  s.nodes = model.nodeCount;
  s.quadraturePoints = quadraturePoints;
  s.bounds = model.bounds();
  for (size_t e = 0; e < model.elements.size(); ++e) {
    const Element& el = model.elements[e];
    ++s.bases[el.basis.empty() ? "bernstein" : el.basis];
    ++s.coordinateSystems[el.coordinates().describe()];
    s.volume += elementVolume(el, quadraturePoints);
    if (minJacobianDeterminant(el, quadraturePoints) <= 0.0)
      s.nonPositiveJacobian.push_back(static_cast<int>(e));
    const uint8_t mask = degenerateFaceMask(el);
    for (int f = 0; f < kFaceCount; ++f)
      if (mask & (1u << f)) s.degenerateFaces.emplace_back(static_cast<int>(e), f);
  }
  for (const Field& f : model.fields) {
    FieldSummary fs;
    fs.name = f.name;
    fs.representation = f.representation == FieldRepresentation::Bernstein ? "bernstein" : "grid";
    fs.components = f.components;
    fs.componentNames = f.componentNames;
    for (size_t e = 0; e < model.elements.size(); ++e)
      if (f.definedOn(static_cast<int>(e))) ++fs.elementsDefined;
    f.range(fs.lo, fs.hi);
    s.fields.push_back(std::move(fs));
  }
  return s;
}

}  // namespace xiray
