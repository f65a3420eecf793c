// EX reader: the assembler (see formats/ex_assembler.h). In order: the parameters of one
// element field component (termValue, elementParameters), their Bernstein form
// (bernsteinOf), the geometry (coordinateSystemOf, assembleGeometry), the other fields
// (assembleField, gridSamplesOf, addFields) and the orientation check. Neighbours:
// formats/ex_reader.cpp calls assembleExModel; formats/ex_theta.cpp wraps the angles.
#include "formats/ex_assembler.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <utility>
#include <vector>

#include "core/basis_conversion.h"
#include "formats/ex_basis.h"
#include "formats/ex_theta.h"
#include "formats/ex_tokenizer.h"

namespace xiray::ex {

namespace {

/// Position in the node's values of the value a term names: by label and version, or by the
/// legacy value index (labels fastest, then versions).
Result<int> valuePosition(const NodeComponent& nc, const Term& t, long nodeId,
                          const std::string& where) {
  int li = -1, v = 0;
  if (t.legacyIndex > 0) {
    const int L = static_cast<int>(nc.labels.size());
    if (L == 0 || t.legacyIndex > nc.count)
      return Error{where + ": value index " + std::to_string(t.legacyIndex) + " exceeds the " +
                   std::to_string(nc.count) + " values of node " + std::to_string(nodeId)};
    li = (t.legacyIndex - 1) % L;
    v = (t.legacyIndex - 1) / L;
    if (v >= nc.versions[li])
      return Error{where + ": value index " + std::to_string(t.legacyIndex) + " names version " +
                   std::to_string(v + 1) + " of " + std::string(exValueLabelName(nc.labels[li])) +
                   " but node " + std::to_string(nodeId) + " stores " +
                   std::to_string(nc.versions[li])};
  } else {
    for (size_t k = 0; k < nc.labels.size(); ++k)
      if (nc.labels[k] == t.label) li = static_cast<int>(k);
    v = t.version - 1;
    if (li < 0 || v >= nc.versions[li])
      return Error{where + ": node " + std::to_string(nodeId) + " has no value " +
                   std::string(exValueLabelName(t.label)) + " version " +
                   std::to_string(t.version)};
  }
  return nc.index(li, v);
}

/// One term of a parameter map: the value it names at the element's local node (in the node's
/// latest definition of the field) times its scale factors. `region` may be null (no nodes).
Result<double> termValue(const Region* region, const ElementRecord& rec,
                         const ElementDefinition& def, const ElementFieldTemplate& field, int c,
                         const Term& t, const std::string& where) {
  if (t.localNode < 1 || t.localNode > static_cast<int>(def.nodes.size()))
    return Error{where + ": local node " + std::to_string(t.localNode) +
                 " is outside the element's " + std::to_string(def.nodes.size()) + " nodes"};
  const long nodeId = def.nodes[t.localNode - 1];
  const Node* node = nullptr;
  if (region) {
    const auto it = region->nodes.find(nodeId);
    if (it != region->nodes.end()) node = &it->second;
  }
  if (!node)
    return Error{where + ": node " + std::to_string(nodeId) + " (local node " +
                 std::to_string(t.localNode) + ") is not defined in region " +
                 quote(rec.region)};
  const NodeDefinition* nd = node->definitionOf(field.info.name);
  const NodeField* nf = nd ? nd->header->find(field.info.name) : nullptr;
  if (!nf || c >= static_cast<int>(nf->comps.size()))
    return Error{where + ": node " + std::to_string(nodeId) + " has no field " +
                 quote(field.info.name) + " component " + std::to_string(c + 1)};
  Result<int> position = valuePosition(nf->comps[c], t, nodeId, where);
  if (!position) return Error{position.error()};
  double value = nd->values[*position];
  for (int s : t.scaleFactors) value *= def.scaleFactors[s - 1];
  return value;
}

/// The parameters of component `c` of `field` on one element, in EX function order: element
/// based values, or each function's map summed over its terms; θ-wrapped if it has a Modify.
Result<std::vector<double>> elementParameters(const ExData& data, const ElementRecord& rec,
                                              const ElementDefinition& def,
                                              const ElementFieldTemplate& field, int c) {
  const ComponentTemplate& comp = field.comps[c];
  const std::string where = def.where + ": element " + std::to_string(rec.id) + " field " +
                            quote(field.info.name) + " component " + quote(comp.name);
  std::vector<double> params;
  if (comp.mapping == Mapping::Element) {
    params.assign(def.values.begin() + comp.valuesOffset,
                  def.values.begin() + comp.valuesOffset + comp.valuesCount);
  } else {
    const auto regionIt = data.regions.find(rec.region);
    const Region* region = regionIt == data.regions.end() ? nullptr : &regionIt->second;
    params.assign(comp.functions.size(), 0.0);
    for (size_t f = 0; f < comp.functions.size(); ++f) {
      double sum = 0.0;
      for (const Term& t : comp.functions[f]) {
        Result<double> value = termValue(region, rec, def, field, c, t, where);
        if (!value) return Error{value.error()};
        sum += *value;
      }
      params[f] = sum;
    }
  }
  if (comp.modify != Modify::None) modifyTheta(comp.bases, comp.modify, params);
  return params;
}

/// Bernstein form of several components (possibly of different bases) of one element field,
/// raised to a common per-direction degree.
Result<BernsteinVolume> bernsteinOf(const std::vector<const ComponentTemplate*>& comps,
                                    const std::vector<std::vector<double>>& params) {
  Degrees q{0, 0, 0};
  for (const ComponentTemplate* c : comps)
    for (int a = 0; a < 3; ++a) q[a] = std::max(q[a], exBasisDegree(c->bases[a]));
  const int nc = static_cast<int>(comps.size());
  BernsteinVolume out(q, nc);
  for (int c = 0; c < nc; ++c) {
    const std::vector<ExBasis1D>& b = comps[c]->bases;
    std::array<Eigen::MatrixXd, 3> m;
    for (int a = 0; a < 3; ++a)
      m[a] = degreeElevation(exBasisDegree(b[a]), q[a]) * exBasisBernsteinMatrix(b[a]);
    const std::vector<int> toDof = exFunctionToDof(b);
    std::vector<double> dofs(toDof.size(), 0.0);
    for (size_t f = 0; f < toDof.size(); ++f) dofs[toDof[f]] = params[c][f];
    const BernsteinVolume v = toBernstein(m, 1, dofs);
    for (int k = 0; k <= q[2]; ++k)
      for (int j = 0; j <= q[1]; ++j)
        for (int i = 0; i <= q[0]; ++i) out.at(i, j, k, c) = v.at(i, j, k, 0);
  }
  return out;
}

Result<CoordinateSystem> coordinateSystemOf(const FieldInfo& info, const std::string& where) {
  CoordinateSystem cs;
  if (info.coordinateName == "rectangular cartesian") {
    cs.type = CoordinateSystemType::RectangularCartesian;
  } else if (info.coordinateName == "cylindrical polar") {
    cs.type = CoordinateSystemType::CylindricalPolar;
  } else if (info.coordinateName == "prolate spheroidal") {
    cs.type = CoordinateSystemType::ProlateSpheroidal;
    cs.focus = info.focus;
  } else {
    return Error{where + ": geometry field " + quote(info.name) + " has coordinate system " +
                 quote(info.coordinateName) +
                 "; expected rectangular cartesian, cylindrical polar or prolate spheroidal"};
  }
  return cs;
}

/// The field used as the geometry: the one the options name, else "coordinates", else the
/// first coordinate field with 3 components; empty if there is none.
std::string geometryFieldName(const ExData& data, const ExReadOptions& options) {
  std::string geometry = options.geometryField;
  if (geometry.empty()) {
    for (const FieldInfo& f : data.fieldOrder)
      if (f.name == "coordinates") geometry = f.name;
    if (geometry.empty())
      for (const FieldInfo& f : data.fieldOrder)
        if (f.cmType == "coordinate" && f.components == 3) {
          geometry = f.name;
          break;
        }
  }
  return geometry;
}

/// Per field name, the element's latest definition that lists it and its field template
/// (later definitions of a field on the same element replace earlier ones).
using FieldDefinitions =
    std::map<std::string, std::pair<const ElementDefinition*, const ElementFieldTemplate*>>;

FieldDefinitions latestDefinitions(const ElementRecord& rec) {
  FieldDefinitions defs;
  for (const ElementDefinition& d : rec.definitions)
    for (const ElementFieldTemplate& f : d.header->fields) defs[f.info.name] = {&d, &f};
  return defs;
}

/// The Bernstein form of the first `components` components of `ft` on one element. Only the
/// geometry can reach here with a grid based component (assembleField samples grid based
/// fields with gridSamplesOf), and that is an error.
Result<BernsteinVolume> fieldVolume(const ExData& data, const ElementRecord& rec,
                                    const ElementDefinition& def, const ElementFieldTemplate& ft,
                                    int components) {
  std::vector<const ComponentTemplate*> comps;
  std::vector<std::vector<double>> params;
  for (int c = 0; c < components; ++c) {
    if (ft.comps[c].mapping == Mapping::Grid)
      return Error{ft.where + ": geometry component " + quote(ft.comps[c].name) +
                   " is grid based; expected node or element based"};
    Result<std::vector<double>> p = elementParameters(data, rec, def, ft, c);
    if (!p) return Error{p.error()};
    comps.push_back(&ft.comps[c]);
    params.push_back(std::move(p.value()));
  }
  return bernsteinOf(comps, params);
}

/// The Element of one record: the geometry field's coordinate system and Bernstein volume,
/// and the basis of its highest-degree component.
Result<Element> assembleGeometry(const ExData& data, const ElementRecord& rec,
                                 const FieldDefinitions& defs, const std::string& geometry) {
  const std::string where = rec.definitions.front().where + ": element " + std::to_string(rec.id);
  const auto g = defs.find(geometry);
  if (g == defs.end())
    return Error{where + ": expected geometry field " + quote(geometry) + ", found fields " +
                 [&] {
                   std::string s;
                   for (const auto& [n, _] : defs) s += (s.empty() ? "" : ", ") + quote(n);
                   return s;
                 }()};
  const ElementFieldTemplate& gf = *g->second.second;
  if (gf.info.components != 3)
    return Error{where + ": geometry field " + quote(geometry) + " has " +
                 std::to_string(gf.info.components) + " components, expected 3"};
  Result<CoordinateSystem> cs = coordinateSystemOf(gf.info, gf.where);
  if (!cs) return Error{cs.error()};
  Result<BernsteinVolume> vol = fieldVolume(data, rec, *g->second.first, gf, 3);
  if (!vol) return Error{vol.error()};
  Element element(cs.value(), std::move(vol.value()));
  // The basis of the highest-degree component (λ of a bicubic-linear heart).
  int best = -1;
  for (int c = 0; c < 3; ++c) {
    int deg = 0;
    for (ExBasis1D b : gf.comps[c].bases) deg += exBasisDegree(b);
    if (deg > best) {
      best = deg;
      element.basis = gf.comps[c].basisString;
    }
  }
  return element;
}

/// A field of the Model other than the geometry, with what the elements gave it.
struct ModelField {
  Field field;
  bool used = false;       ///< defined on at least one 3-D element
  bool grid = false;       ///< grid based on some element
  bool bernstein = false;  ///< node or element based on some element
};

/// The grid samples of a grid based field on one element (a grid of 1 division in a
/// direction is sampled twice there: GridSamples needs 2 points per direction).
Result<GridSamples> gridSamplesOf(const ElementFieldTemplate& ft, const ElementDefinition& d,
                                  const std::string& fwhere) {
  const std::vector<int>& div = ft.comps[0].grid;
  GridSamples gs;
  for (int a = 0; a < 3; ++a) gs.n[a] = std::max(2, div[a] + 1);
  for (const ComponentTemplate& c : ft.comps)
    if (c.grid != div) return Error{fwhere + ": components have different grids"};
  gs.values.assign(static_cast<size_t>(gs.n[0]) * gs.n[1] * gs.n[2] * ft.info.components, 0.0);
  for (int c = 0; c < ft.info.components; ++c)
    for (int k = 0; k < gs.n[2]; ++k)
      for (int j = 0; j < gs.n[1]; ++j)
        for (int i = 0; i < gs.n[0]; ++i) {
          const int si = std::min(i, div[0]), sj = std::min(j, div[1]), sk = std::min(k, div[2]);
          const size_t src = ft.comps[c].valuesOffset +
                             (static_cast<size_t>(sk) * (div[1] + 1) + sj) * (div[0] + 1) + si;
          gs.values[((static_cast<size_t>(k) * gs.n[1] + j) * gs.n[0] + i) * ft.info.components +
                    c] = d.values[src];
        }
  return gs;
}

/// Appends the field's value on one element (empty where the element does not define it).
Status assembleField(const ExData& data, const ElementRecord& rec, const FieldDefinitions& defs,
                     ModelField& mf) {
  Field& field = mf.field;
  field.bernstein.emplace_back();
  field.grid.emplace_back();
  const auto it = defs.find(field.name);
  if (it == defs.end()) return Ok{};
  const ElementFieldTemplate& ft = *it->second.second;
  const ElementDefinition& d = *it->second.first;
  const std::string fwhere = ft.where + ": field " + quote(ft.info.name);
  bool grid = false, nonGrid = false;
  for (const ComponentTemplate& c : ft.comps) (c.mapping == Mapping::Grid ? grid : nonGrid) = true;
  if (grid && nonGrid)
    return Error{fwhere + ": mixes grid based and node/element based components"};
  if (ft.info.components > kMaxComponents)
    return Error{fwhere + ": has " + std::to_string(ft.info.components) +
                 " components, at most " + std::to_string(kMaxComponents) + " are supported"};
  mf.used = true;
  if (grid) {
    mf.grid = true;
    Result<GridSamples> gs = gridSamplesOf(ft, d, fwhere);
    if (!gs) return Error{gs.error()};
    field.grid.back() = std::move(gs.value());
  } else {
    mf.bernstein = true;
    Result<BernsteinVolume> fv = fieldVolume(data, rec, d, ft, ft.info.components);
    if (!fv) return Error{fv.error()};
    field.bernstein.back() = std::move(fv.value());
  }
  return Ok{};
}

/// Adds the fields that some element defines to the model, each as grid or Bernstein.
Status addFields(Model& model, std::vector<ModelField>& fields, const std::string& endOfInput) {
  for (ModelField& mf : fields) {
    if (!mf.used) continue;  // declared on nodes or lower-dimensional meshes only
    if (mf.grid && mf.bernstein)
      return Error{endOfInput + ": field " + quote(mf.field.name) +
                   " is grid based on some elements and node based on others"};
    Field& f = mf.field;
    if (mf.grid) {
      f.representation = FieldRepresentation::Grid;
      f.bernstein.clear();
    } else {
      f.representation = FieldRepresentation::Bernstein;
      f.grid.clear();
    }
    model.fields.push_back(std::move(f));
  }
  return Ok{};
}

/// Orientation check (core/model.h minJacobianDeterminant): det J > 0 at every 4³ Gauss point.
Status checkOrientation(const Model& model, const ExData& data) {
  for (size_t e = 0; e < model.elements.size(); ++e) {
    const double lo = minJacobianDeterminant(model.elements[e], 4);
    if (lo > 0) continue;
    const ElementRecord& rec = data.elements[e];
    char value[32];
    std::snprintf(value, sizeof(value), "%.6g", lo);
    return Error{rec.definitions.front().where + ": element " + std::to_string(rec.id) +
                 " is inverted or folded: expected det J > 0 at all 4x4x4 Gauss points, "
                 "found a minimum of " +
                 value + " (ExReadOptions::allowInvertedElements accepts such elements)"};
  }
  return Ok{};
}

}  // namespace

Result<Model> assembleExModel(const ExData& data, const ExReadOptions& options,
                              const ExInput& input) {
  if (data.elements.empty())
    return Error{input.endOfInput + ": expected at least one 3-D element with fields in " +
                 input.fileList + ", found none by the end of the input"};
  const std::string geometry = geometryFieldName(data, options);
  if (geometry.empty())
    return Error{input.endOfInput +
                 ": expected a geometry field (\"coordinates\" or a coordinate "
                 "field with 3 components) in " +
                 input.fileList + ", found none"};

  Model model;
  model.name = input.modelName;
  model.source = input.fileList;
  for (const auto& [name, region] : data.regions) model.nodeCount += region.nodes.size();

  std::vector<ModelField> fields;
  for (const FieldInfo& f : data.fieldOrder) {
    if (f.name == geometry) continue;
    ModelField& mf = fields.emplace_back();
    mf.field.name = f.name;
    mf.field.components = f.components;
    mf.field.componentNames = f.componentNames;
  }
  for (const ElementRecord& rec : data.elements) {
    const FieldDefinitions defs = latestDefinitions(rec);
    Result<Element> element = assembleGeometry(data, rec, defs, geometry);
    if (!element) return Error{element.error()};
    model.elements.push_back(std::move(element.value()));
    for (ModelField& mf : fields)
      if (Status s = assembleField(data, rec, defs, mf); !s) return Error{s.error()};
  }
  if (Status s = addFields(model, fields, input.endOfInput); !s) return Error{s.error()};
  // Inverted, folded and left-handed elements are errors unless the caller allows them.
  if (!options.allowInvertedElements)
    if (Status s = checkOrientation(model, data); !s) return Error{s.error()};
  return model;
}

}  // namespace xiray::ex
