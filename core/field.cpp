#include "core/field.h"

#include <algorithm>
#include <cmath>

#include "core/model.h"

namespace xiray {

void evaluateGrid(const GridSamples& g, int components, const Eigen::Vector3d& xi, double* value,
                  double* gradient) {
  int i0[3];
  double f[3], scale[3];
  for (int a = 0; a < 3; ++a) {
    const int cells = g.n[a] - 1;
    const double t = std::clamp(xi[a], 0.0, 1.0) * cells;
    i0[a] = std::min(static_cast<int>(t), cells - 1);
    f[a] = t - i0[a];
    scale[a] = cells;
  }
  for (int c = 0; c < components; ++c) {
    value[c] = 0.0;
    if (gradient) gradient[3 * c] = gradient[3 * c + 1] = gradient[3 * c + 2] = 0.0;
  }
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) {
        const double wi = di ? f[0] : 1 - f[0], wj = dj ? f[1] : 1 - f[1],
                     wk = dk ? f[2] : 1 - f[2];
        const double* v =
            &g.values[(((i0[2] + dk) * g.n[1] + (i0[1] + dj)) * g.n[0] + (i0[0] + di)) *
                      components];
        const double w = wi * wj * wk;
        const double gi = (di ? 1 : -1) * scale[0] * wj * wk;
        const double gj = (dj ? 1 : -1) * scale[1] * wi * wk;
        const double gk = (dk ? 1 : -1) * scale[2] * wi * wj;
        for (int c = 0; c < components; ++c) {
          value[c] += w * v[c];
          if (gradient) {
            gradient[3 * c] += gi * v[c];
            gradient[3 * c + 1] += gj * v[c];
            gradient[3 * c + 2] += gk * v[c];
          }
        }
      }
}

bool Field::definedOn(int element) const {
  if (representation == FieldRepresentation::Bernstein)
    return element >= 0 && element < static_cast<int>(bernstein.size()) &&
           bernstein[element].components() == components;
  return element >= 0 && element < static_cast<int>(grid.size()) && !grid[element].values.empty();
}

bool Field::evaluate(int element, const Eigen::Vector3d& xi, double* value) const {
  if (!definedOn(element)) return false;
  if (representation == FieldRepresentation::Bernstein)
    bernstein[element].evaluate(xi, value);
  else
    evaluateGrid(grid[element], components, xi, value, nullptr);
  return true;
}

bool Field::evaluateWithGradient(int element, const Eigen::Vector3d& xi, double* value,
                                 double* gradient) const {
  if (!definedOn(element)) return false;
  if (representation == FieldRepresentation::Bernstein)
    bernstein[element].evaluateWithGradient(xi, value, gradient);
  else
    evaluateGrid(grid[element], components, xi, value, gradient);
  return true;
}

void Field::range(std::vector<double>& lo, std::vector<double>& hi) const {
  lo.assign(components, 1e300);
  hi.assign(components, -1e300);
  const size_t count =
      representation == FieldRepresentation::Bernstein ? bernstein.size() : grid.size();
  for (size_t e = 0; e < count; ++e) {
    if (!definedOn(static_cast<int>(e))) continue;
    std::span<const double> v = representation == FieldRepresentation::Bernstein
                                    ? bernstein[e].coeffs()
                                    : std::span<const double>(grid[e].values);
    for (size_t n = 0; n < v.size(); n += components)
      for (int c = 0; c < components; ++c) {
        lo[c] = std::min(lo[c], v[n + c]);
        hi[c] = std::max(hi[c], v[n + c]);
      }
  }
}

Result<ScalarFieldRef> resolveScalarField(const Model& model, const std::string& spec) {
  ScalarFieldRef ref;
  ref.label = spec;
  if (spec == "xi1" || spec == "xi2" || spec == "xi3") {
    ref.kind = ScalarFieldRef::Kind::Xi;
    ref.component = spec[2] - '1';
    return ref;
  }
  if (spec == "detJ") {
    ref.kind = ScalarFieldRef::Kind::JacobianDeterminant;
    return ref;
  }
  std::string name = spec, selector;
  enum { None, Index, Named, Magnitude } mode = None;
  if (auto p = spec.find(':'); p != std::string::npos) {
    name = spec.substr(0, p);
    selector = spec.substr(p + 1);
    if (selector != "magnitude" && selector != "mag")
      return Error{"field '" + spec + "': expected ':magnitude' after the name, found ':" +
                   selector + "'"};
    mode = Magnitude;
  } else if (auto b = spec.find('['); b != std::string::npos && spec.back() == ']') {
    name = spec.substr(0, b);
    selector = spec.substr(b + 1, spec.size() - b - 2);
    mode = Index;
  } else if (model.findField(spec) == nullptr) {
    if (auto d = spec.rfind('.'); d != std::string::npos) {
      name = spec.substr(0, d);
      selector = spec.substr(d + 1);
      mode = Named;
    }
  }
  const Field* field = model.findField(name);
  if (!field) {
    std::string known = "xi1, xi2, xi3, detJ";
    for (const Field& f : model.fields) known += ", " + f.name;
    return Error{"field '" + name + "' not found in model '" + model.name + "'; available: " +
                 known};
  }
  ref.field = static_cast<int>(field - model.fields.data());
  switch (mode) {
    case None:
      ref.kind = field->components == 1 ? ScalarFieldRef::Kind::FieldComponent
                                        : ScalarFieldRef::Kind::FieldMagnitude;
      break;
    case Magnitude:
      ref.kind = ScalarFieldRef::Kind::FieldMagnitude;
      break;
    case Index: {
      char* end = nullptr;
      const long i = std::strtol(selector.c_str(), &end, 10);
      if (selector.empty() || *end != '\0' || i < 0 || i >= field->components)
        return Error{"field '" + spec + "': component index must be 0.." +
                     std::to_string(field->components - 1) + ", found '" + selector + "'"};
      ref.component = static_cast<int>(i);
      break;
    }
    case Named: {
      auto it = std::find(field->componentNames.begin(), field->componentNames.end(), selector);
      if (it == field->componentNames.end())
        return Error{"field '" + name + "' has no component named '" + selector + "'"};
      ref.component = static_cast<int>(it - field->componentNames.begin());
      break;
    }
  }
  return ref;
}

bool evaluateScalar(const Model& model, const ScalarFieldRef& ref, int element,
                    const Eigen::Vector3d& xi, double& value) {
  switch (ref.kind) {
    case ScalarFieldRef::Kind::Xi:
      value = xi[ref.component];
      return true;
    case ScalarFieldRef::Kind::JacobianDeterminant:
      value = model.elements[element].jacobianDeterminant(xi);
      return true;
    case ScalarFieldRef::Kind::FieldComponent:
    case ScalarFieldRef::Kind::FieldMagnitude: {
      const Field& f = model.fields[ref.field];
      double v[kMaxComponents];
      if (!f.evaluate(element, xi, v)) return false;
      if (ref.kind == ScalarFieldRef::Kind::FieldComponent) {
        value = v[ref.component];
      } else {
        double s = 0.0;
        for (int c = 0; c < f.components; ++c) s += v[c] * v[c];
        value = std::sqrt(s);
      }
      return true;
    }
  }
  return false;
}

}  // namespace xiray
