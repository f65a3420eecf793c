#include "formats/ex_writer.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>

#include "core/basis_conversion.h"
#include "formats/atomic_file.h"
#include "formats/ex_basis.h"

namespace xiray {

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

/// EX names may not hold the separators of the header syntax.
std::string sanitize(const std::string& s) {
  std::string out = s.empty() ? std::string("unnamed") : s;
  for (char& c : out)
    if (c == ',' || c == '.' || c == ')' || c == '(' || c == '\n' || c == '\r' || c == '=') c = '_';
  return out;
}

std::string coordinateText(const CoordinateSystem& cs) {
  switch (cs.type) {
    case CoordinateSystemType::RectangularCartesian:
      return "rectangular cartesian";
    case CoordinateSystemType::CylindricalPolar:
      return "cylindrical polar";
    case CoordinateSystemType::ProlateSpheroidal:
      return "prolate spheroidal, focus=" + num(cs.focus);
  }
  return "rectangular cartesian";
}

/// (dofs × (p+1)) matrix from Bernstein coefficients to the 1-D dofs of basis b.
Eigen::MatrixXd dofsFromBernstein(ExBasis1D b, int p) {
  if (b == ExBasis1D::CubicHermite) {
    // p0 = b0, d0 = 3(b1 − b0), p1 = b3, d1 = 3(b3 − b2).
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(4, 4);
    m(0, 0) = 1;
    m(1, 0) = -3;
    m(1, 1) = 3;
    m(2, 3) = 1;
    m(3, 2) = -3;
    m(3, 3) = 3;
    return m;
  }
  // Lagrange nodes m/p: the Bernstein values there.
  Eigen::MatrixXd m(p + 1, p + 1);
  double bv[kMaxDegree + 1];
  for (int r = 0; r <= p; ++r) {
    bernstein(p, static_cast<double>(r) / p, bv);
    for (int i = 0; i <= p; ++i) m(r, i) = bv[i];
  }
  return m;
}

ExBasis1D basisFor(int degree, bool hermite) {
  if (degree == 3 && hermite) return ExBasis1D::CubicHermite;
  switch (degree) {
    case 1:
      return ExBasis1D::LinearLagrange;
    case 2:
      return ExBasis1D::QuadraticLagrange;
    default:
      return ExBasis1D::CubicLagrange;
  }
}

bool isDerivativeDof(ExBasis1D b, int dof) {
  return b == ExBasis1D::CubicHermite && (dof == 1 || dof == 3);
}

/// What is written for one field: its header line pieces.
struct FieldOut {
  std::string name;
  std::string cmType;
  std::string coordinates;
  int components = 0;
  std::vector<std::string> componentNames;
};

struct Writer {
  std::ostringstream nodes;
  std::ostringstream elements;
  std::map<std::string, std::string> nodeTemplates;     // signature → name
  std::map<std::string, std::string> elementTemplates;  // signature → name
  std::map<std::pair<std::string, std::vector<double>>, int> nodeIds;
  std::string currentNodeTemplate, currentElementTemplate;
  int nextNode = 1;

  static std::string fieldLine(int index, const FieldOut& f) {
    return std::to_string(index) + ") " + f.name + ", " + f.cmType + ", " + f.coordinates +
           ", real, #Components=" + std::to_string(f.components) + "\n";
  }

  /// One node carrying one field with the given labels; values[c*labels + l].
  int node(const FieldOut& f, const std::vector<int>& labels, const std::vector<double>& values) {
    std::string sig = f.name + "|";
    for (int l : labels) sig += std::to_string(l) + ",";
    const auto key = std::make_pair(sig, values);
    const auto found = nodeIds.find(key);
    if (found != nodeIds.end()) return found->second;
    auto t = nodeTemplates.find(sig);
    if (t == nodeTemplates.end()) {
      const std::string name = "node" + std::to_string(nodeTemplates.size() + 1);
      t = nodeTemplates.emplace(sig, name).first;
      nodes << "Define node template: " << name << "\nShape. Dimension=0\n#Fields=1\n"
            << fieldLine(1, f);
      std::string list;
      for (size_t l = 0; l < labels.size(); ++l)
        list += (l ? "," : "") + std::string(exValueLabelName(labels[l]));
      for (int c = 0; c < f.components; ++c)
        nodes << " " << f.componentNames[c] << ". #Values=" << labels.size() << " (" << list
              << ")\n";
    }
    if (currentNodeTemplate != t->second) {
      nodes << "Node template: " << t->second << "\n";
      currentNodeTemplate = t->second;
    }
    const int id = nextNode++;
    nodes << "Node: " << id << "\n";
    for (int c = 0; c < f.components; ++c) {
      for (size_t l = 0; l < labels.size(); ++l)
        nodes << (l ? " " : " ") << num(values[c * labels.size() + l]);
      nodes << "\n";
    }
    nodeIds.emplace(key, id);
    return id;
  }
};

}  // namespace

Result<std::string> exModelText(const Model& model, std::vector<std::string>* skippedFields) {
  if (model.elements.empty()) return Error{"EX writer: model " + model.name + " has no elements"};
  const CoordinateSystem cs = model.elements[0].coordinates();
  for (size_t e = 1; e < model.elements.size(); ++e)
    if (!(model.elements[e].coordinates() == cs))
      return Error{"EX writer: element " + std::to_string(e + 1) + " has coordinate system " +
                   model.elements[e].coordinates().describe() + ", expected " + cs.describe() +
                   " like element 1 (one EX coordinate field has one system)"};

  FieldOut geometry;
  geometry.name = "coordinates";
  geometry.cmType = "coordinate";
  geometry.coordinates = coordinateText(cs);
  geometry.components = 3;
  switch (cs.type) {
    case CoordinateSystemType::RectangularCartesian:
      geometry.componentNames = {"x", "y", "z"};
      break;
    case CoordinateSystemType::CylindricalPolar:
      geometry.componentNames = {"r", "theta", "z"};
      break;
    case CoordinateSystemType::ProlateSpheroidal:
      geometry.componentNames = {"lambda", "mu", "theta"};
      break;
  }

  std::vector<const Field*> fields;
  std::vector<FieldOut> fieldOuts;
  for (const Field& f : model.fields) {
    if (f.representation != FieldRepresentation::Bernstein) {
      if (skippedFields) skippedFields->push_back(f.name);
      continue;
    }
    FieldOut o;
    o.name = sanitize(f.name);
    if (o.name == "coordinates") o.name = "coordinates_field";
    o.cmType = "field";
    o.coordinates = "rectangular cartesian";
    o.components = f.components;
    for (int c = 0; c < f.components; ++c)
      o.componentNames.push_back(c < static_cast<int>(f.componentNames.size()) &&
                                         !f.componentNames[c].empty()
                                     ? sanitize(f.componentNames[c])
                                     : std::to_string(c + 1));
    fields.push_back(&f);
    fieldOuts.push_back(std::move(o));
  }

  Writer w;
  for (size_t e = 0; e < model.elements.size(); ++e) {
    const Element& element = model.elements[e];
    // Per-direction Hermite flags from the element's basis string ("c.Hermite*...").
    std::array<bool, 3> hermite{false, false, false};
    {
      std::vector<ExBasis1D> b;
      if (parseExBasis(element.basis, b) && b.size() == 3)
        for (int a = 0; a < 3; ++a) hermite[a] = b[a] == ExBasis1D::CubicHermite;
    }
    struct Slot {
      const FieldOut* out;
      const BernsteinVolume* volume;
      std::array<ExBasis1D, 3> bases;
      std::vector<int> localNodes;
    };
    std::vector<Slot> slots;
    slots.push_back({&geometry, &element.geometry(), {}, {}});
    for (size_t f = 0; f < fields.size(); ++f) {
      if (e >= fields[f]->bernstein.size() || fields[f]->bernstein[e].components() == 0) continue;
      slots.push_back({&fieldOuts[f], &fields[f]->bernstein[e], {}, {}});
    }
    std::vector<int> elementNodes;
    std::string signature;
    for (size_t s = 0; s < slots.size(); ++s) {
      Slot& slot = slots[s];
      const BernsteinVolume& v = *slot.volume;
      if (v.components() != slot.out->components)
        return Error{"EX writer: field " + slot.out->name + " has " +
                     std::to_string(v.components()) + " components on element " +
                     std::to_string(e + 1) + ", expected " + std::to_string(slot.out->components)};
      std::array<Eigen::MatrixXd, 3> m;
      for (int a = 0; a < 3; ++a) {
        // Degree 0 is raised to linear (exact), since zinc maps nodes only for bases with nodes.
        const int p = v.degrees()[a], q = std::max(p, 1);
        slot.bases[a] = basisFor(q, s == 0 && hermite[a]);
        m[a] = dofsFromBernstein(slot.bases[a], q) * degreeElevation(p, q);
      }
      // The same separable transform that builds Bernstein from dofs gives dofs here.
      const BernsteinVolume dofs = toBernstein(m, v.components(), v.coeffs());
      const int n1 = exBasisDofCount(slot.bases[0]), n2 = exBasisDofCount(slot.bases[1]);
      for (int m3 = 0; m3 < exBasisNodeCount(slot.bases[2]); ++m3)
        for (int m2 = 0; m2 < exBasisNodeCount(slot.bases[1]); ++m2)
          for (int m1 = 0; m1 < exBasisNodeCount(slot.bases[0]); ++m1) {
            std::vector<int> labels, dofIndex;
            for (int k3 : exBasisNodeDofs(slot.bases[2], m3))
              for (int k2 : exBasisNodeDofs(slot.bases[1], m2))
                for (int k1 : exBasisNodeDofs(slot.bases[0], m1)) {
                  labels.push_back((isDerivativeDof(slot.bases[0], k1) ? 1 : 0) |
                                   (isDerivativeDof(slot.bases[1], k2) ? 2 : 0) |
                                   (isDerivativeDof(slot.bases[2], k3) ? 4 : 0));
                  dofIndex.push_back((k3 * n2 + k2) * n1 + k1);
                }
            std::vector<double> values;
            for (int c = 0; c < v.components(); ++c)
              for (int d : dofIndex) values.push_back(dofs.coeffs()[d * v.components() + c]);
            slot.localNodes.push_back(static_cast<int>(elementNodes.size()) + 1);
            elementNodes.push_back(w.node(*slot.out, labels, values));
          }
      signature += slot.out->name + ":";
      for (int a = 0; a < 3; ++a) signature += std::string(exBasisName(slot.bases[a])) + "*";
      signature += ";";
    }

    auto t = w.elementTemplates.find(signature);
    if (t == w.elementTemplates.end()) {
      const std::string name = "element" + std::to_string(w.elementTemplates.size() + 1);
      t = w.elementTemplates.emplace(signature, name).first;
      std::ostringstream& o = w.elements;
      o << "Define element template: " << name << "\nShape. Dimension=3, line*line*line\n"
        << "#Scale factor sets=0\n#Nodes=" << elementNodes.size() << "\n#Fields=" << slots.size()
        << "\n";
      for (size_t s = 0; s < slots.size(); ++s) {
        const Slot& slot = slots[s];
        o << Writer::fieldLine(static_cast<int>(s + 1), *slot.out);
        const std::string basis = std::string(exBasisName(slot.bases[0])) + "*" +
                                  std::string(exBasisName(slot.bases[1])) + "*" +
                                  std::string(exBasisName(slot.bases[2]));
        for (int c = 0; c < slot.out->components; ++c) {
          o << " " << slot.out->componentNames[c] << ". " << basis
            << ", no modify, standard node based.\n  #Nodes=" << slot.localNodes.size() << "\n";
          size_t n = 0;
          for (int m3 = 0; m3 < exBasisNodeCount(slot.bases[2]); ++m3)
            for (int m2 = 0; m2 < exBasisNodeCount(slot.bases[1]); ++m2)
              for (int m1 = 0; m1 < exBasisNodeCount(slot.bases[0]); ++m1, ++n) {
                std::string labels;
                int count = 0;
                for (int k3 : exBasisNodeDofs(slot.bases[2], m3))
                  for (int k2 : exBasisNodeDofs(slot.bases[1], m2))
                    for (int k1 : exBasisNodeDofs(slot.bases[0], m1)) {
                      const int l = (isDerivativeDof(slot.bases[0], k1) ? 1 : 0) |
                                    (isDerivativeDof(slot.bases[1], k2) ? 2 : 0) |
                                    (isDerivativeDof(slot.bases[2], k3) ? 4 : 0);
                      labels += (count++ ? " " : "") + std::string(exValueLabelName(l));
                    }
                o << "  " << slot.localNodes[n] << ". #Values=" << count
                  << "\n   Value labels: " << labels << "\n";
              }
        }
      }
    }
    if (w.currentElementTemplate != t->second) {
      w.elements << "Element template: " << t->second << "\n";
      w.currentElementTemplate = t->second;
    }
    w.elements << "Element: " << e + 1 << "\n Nodes:\n";
    for (size_t n = 0; n < elementNodes.size(); ++n)
      w.elements << (n % 16 == 0 ? (n ? "\n " : " ") : " ") << elementNodes[n];
    w.elements << "\n";
  }

  std::string text = "EX Version: 3\nRegion: /\n!#nodeset nodes\n";
  text += w.nodes.str();
  text += "!#mesh mesh3d, dimension=3, nodeset=nodes\n";
  text += w.elements.str();
  return text;
}

Status writeExModel(const Model& model, const std::filesystem::path& file,
                    std::vector<std::string>* skippedFields) {
  Result<std::string> text = exModelText(model, skippedFields);
  if (!text) return Error{file.string() + ": " + text.error()};
  return writeFileAtomically(file, text.value());
}

}  // namespace xiray
