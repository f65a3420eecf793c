// EX reader: the field headers (see formats/ex_headers.h). One function per block of the
// header: the field declaration line, a node component's value labels, an element
// component's basis line and its node based maps (block by block: local nodes, value labels,
// scale factor indices), grid and element based values. Neighbours: formats/ex_parser.cpp
// calls the two entry points; formats/ex_tokenizer.cpp reads the lines.
#include "formats/ex_headers.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace xiray::ex {

namespace {

using std::string_view;

Modify parseModify(string_view s, bool& ok) {
  ok = true;
  if (s == "no modify") return Modify::None;
  if (s == "increasing in xi1") return Modify::Increasing;
  if (s == "decreasing in xi1") return Modify::Decreasing;
  if (s == "non-increasing in xi1") return Modify::NonIncreasing;
  if (s == "non-decreasing in xi1") return Modify::NonDecreasing;
  if (s == "closest in xi1") return Modify::Closest;
  ok = false;
  return Modify::None;
}

/// "label" or "label(v)" → label index and version; false if malformed or unknown.
bool parseLabelVersion(string_view tok, int& label, int& version) {
  version = 1;
  const size_t p = tok.find('(');
  if (p != string_view::npos) {
    if (tok.back() != ')') return false;
    const std::optional<long> v = parseInt(tok.substr(p + 1, tok.size() - p - 2));
    if (!v || *v < 1 || *v > 100000) return false;
    version = static_cast<int>(*v);
    tok = tok.substr(0, p);
  }
  label = exValueLabelIndex(trim(tok));
  return label >= 0;
}

/// Whether `l` starts a block of a node based element component ("1+2. #Values=2").
bool isBlockLabel(string_view l) {
  const size_t dot = l.find('.');
  if (dot == string_view::npos || dot == 0) return false;
  for (size_t i = 0; i < dot; ++i)
    if (!std::isdigit(static_cast<unsigned char>(l[i])) && l[i] != '+') return false;
  return l.find("#Values=") != string_view::npos;
}

/// "N) NAME, CM TYPE, [COORDINATE SYSTEM,] [VALUE TYPE,] #Components=M" at the current line.
std::optional<Error> parseFieldLine(const ExLineReader& in, FieldInfo& info, int expectedNumber,
                                    bool allowNonReal) {
  const string_view l = in.line();
  const size_t paren = l.find(')');
  const std::optional<long> number =
      paren == string_view::npos ? std::nullopt : parseInt(l.substr(0, paren));
  if (!number || *number != expectedNumber)
    return in.err("expected field declaration " + std::to_string(expectedNumber) +
                  ") NAME, TYPE, ..., #Components=N, found " + quote(l));
  const string_view rest = l.substr(paren + 1);
  const size_t comps = rest.find("#Components=");
  const std::optional<long> n = intAfter(rest, "#Components=");
  if (comps == string_view::npos || !n || *n < 1 || *n > 64)
    return in.err("expected #Components=N (1..64) in field declaration, found " + quote(l));
  info.components = static_cast<int>(*n);
  const std::vector<string_view> parts = split(rest.substr(0, comps), ',');
  if (parts.size() < 2 || parts[0].empty())
    return in.err("expected NAME, CM TYPE before #Components=, found " + quote(l));
  info.name = std::string(parts[0]);
  info.cmType = std::string(parts[1]);
  for (size_t i = 2; i < parts.size(); ++i) {
    const string_view p = parts[i];
    if (p.empty()) continue;
    if (startsWith(p, "focus")) {
      const size_t eq = p.find('=');
      const std::string num(eq == string_view::npos ? string_view() : trim(p.substr(eq + 1)));
      char* endp = nullptr;
      const double f = std::strtod(num.c_str(), &endp);
      if (num.empty() || endp != num.c_str() + num.size() || !std::isfinite(f) || f <= 0)
        return in.err("expected focus=POSITIVE NUMBER, found " + quote(p));
      info.focus = f;
    } else if (p == "real" || p == "integer" || p == "string" || p == "element_xi" || p == "url") {
      info.valueType = std::string(p);
    } else if (p == "rectangular cartesian" || p == "cylindrical polar" ||
               p == "prolate spheroidal" || p == "oblate spheroidal" || p == "spherical polar" ||
               p == "fibre") {
      info.coordinateName = std::string(p);
    } else if (startsWith(p, "host mesh dimension")) {
      const std::optional<long> d = intAfter(p, "=");
      if (!d || *d < 1 || *d > 3)
        return in.err("expected host mesh dimension=1..3, found " + quote(p));
      info.hostDimension = static_cast<int>(*d);
    } else if (p.find('=') == string_view::npos) {
      return in.err("unknown coordinate system or value type " + quote(p) + " in field " +
                    quote(info.name));
    }
  }
  if (!allowNonReal &&
      (info.valueType == "string" || info.valueType == "element_xi" || info.valueType == "url"))
    return in.err("field " + quote(info.name) + " has value type " + info.valueType +
                  "; only real and integer fields are supported");
  return std::nullopt;
}

/// Records the first declaration of a field; a later one must have the same component count.
std::optional<Error> registerField(const ExLineReader& in, ExData& data, const FieldInfo& info) {
  for (const FieldInfo& f : data.fieldOrder)
    if (f.name == info.name) {
      if (f.components != info.components)
        return in.err("field " + quote(info.name) + " declared with " +
                      std::to_string(info.components) + " components here but " +
                      std::to_string(f.components) + " at " + data.fieldWhere[info.name]);
      return std::nullopt;
    }
  data.fieldOrder.push_back(info);
  data.fieldWhere[info.name] = in.here();
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// Node headers.

/// The comma-separated list between the first '(' of `l` and its matching ')'; empty when `l`
/// has no '('.
std::optional<Error> parenthesisedList(const ExLineReader& in, string_view l,
                                       std::vector<string_view>& tokens) {
  const size_t open = l.find('(');
  if (open == string_view::npos) return std::nullopt;
  int depth = 0;
  size_t close = string_view::npos;
  for (size_t k = open; k < l.size(); ++k) {
    if (l[k] == '(') ++depth;
    if (l[k] == ')' && --depth == 0) {
      close = k;
      break;
    }
  }
  if (close == string_view::npos) return in.err("unbalanced parentheses in " + quote(l));
  tokens = splitTopLevel(l.substr(open + 1, close - open - 1));
  return std::nullopt;
}

/// Legacy "x. Value index=1, #Derivatives=3 (d/ds1,d/ds2,d2/ds1ds2), #Versions=2": the value
/// and its derivatives, every one with the same number of versions, versions outermost.
std::optional<Error> parseLegacyValues(const ExLineReader& in, string_view l,
                                       const std::vector<string_view>& labelTokens,
                                       NodeComponent& comp) {
  const std::optional<long> nd = intAfter(l, "#Derivatives=");
  const std::optional<long> nv = intAfter(l, "#Versions=");
  if (!nd || *nd < 0 || *nd > 7 || (nv && (*nv < 1 || *nv > 100000)))
    return in.err("expected #Derivatives=0..7 and #Versions>=1, found " + quote(l));
  comp.labels.push_back(0);
  if (!labelTokens.empty()) {
    if (static_cast<long>(labelTokens.size()) != *nd)
      return in.err("expected " + std::to_string(*nd) + " derivative names, found " +
                    std::to_string(labelTokens.size()) + " in " + quote(l));
    for (string_view t : labelTokens) {
      const int li = exValueLabelIndex(t);
      if (li <= 0) return in.err("unknown derivative label " + quote(t));
      comp.labels.push_back(li);
    }
  } else {
    for (int d = 1; d <= *nd; ++d) comp.labels.push_back(d);
  }
  comp.versions.assign(comp.labels.size(), nv ? static_cast<int>(*nv) : 1);
  comp.legacyOrder = true;
  return std::nullopt;
}

/// EX Version 2/3 "x. #Values=4 (value,d/ds1(2),d/ds2)": labels, each with its versions.
std::optional<Error> parseLabelledValues(const ExLineReader& in, string_view l,
                                         const std::vector<string_view>& labelTokens,
                                         NodeComponent& comp) {
  const std::optional<long> nv = intAfter(l, "#Values=");
  if (!nv || *nv < 0) return in.err("expected #Values=N, found " + quote(l));
  if (*nv > 0 && labelTokens.empty())
    return in.err("expected a list of value labels (value,d/ds1,...) in " + quote(l));
  for (string_view t : labelTokens) {
    int li = 0, v = 1;
    if (!parseLabelVersion(t, li, v)) return in.err("unknown value label " + quote(t));
    comp.labels.push_back(li);
    comp.versions.push_back(v);
  }
  return std::nullopt;
}

/// Component `c` (0-based) of a node field at the current line; its offset is left to the
/// caller.
Result<NodeComponent> parseNodeComponent(const ExLineReader& in, NodeField& field, int c) {
  const string_view l = in.line();
  const size_t dot = l.find('.');
  const bool legacy = l.find("#Derivatives=") != string_view::npos;
  const bool v2 = l.find("#Values=") != string_view::npos;
  if (in.atEnd() || dot == string_view::npos || (!legacy && !v2))
    return in.err("field " + quote(field.info.name) + " declares " +
                  std::to_string(field.info.components) + " components; expected component " +
                  std::to_string(c + 1) + " (NAME. #Values=N (...) or NAME. Value index=.., " +
                  "#Derivatives=..), found " +
                  (in.atEnd() ? std::string("the end of the file") : quote(l)));
  NodeComponent comp;
  field.info.componentNames.emplace_back(trim(l.substr(0, dot)));
  std::vector<string_view> labelTokens;
  if (auto e = parenthesisedList(in, l, labelTokens)) return *e;
  if (auto e = legacy ? parseLegacyValues(in, l, labelTokens, comp)
                      : parseLabelledValues(in, l, labelTokens, comp))
    return *e;
  int count = 0;
  for (size_t k = 0; k < comp.labels.size(); ++k) {
    comp.labelStart.push_back(count);
    count += comp.versions[k];
  }
  if (!legacy) {
    const long declared = *intAfter(l, "#Values=");
    if (declared != count)
      return in.err("#Values=" + std::to_string(declared) + " but the label list holds " +
                    std::to_string(count) + " values in " + quote(l));
  }
  comp.count = count;
  return comp;
}

/// Field `i` (1-based) of a node header: its declaration line and its components. `offset` is
/// the position of its first real value in the node's values, advanced past them.
std::optional<Error> parseNodeField(ExLineReader& in, ExData& data, int i, int& offset,
                                    NodeHeader& header) {
  if (in.atEnd())
    return in.err("expected field declaration " + std::to_string(i) +
                  "), found the end of the file");
  NodeField field;
  if (auto e = parseFieldLine(in, field.info, i, true)) return e;
  const bool real = field.info.valueType == "real" || field.info.valueType == "integer";
  in.next();
  for (int c = 0; c < field.info.components; ++c) {
    Result<NodeComponent> comp = parseNodeComponent(in, field, c);
    if (!comp) return Error{comp.error()};
    comp->offset = real ? offset : -1;  // non-real values are skipped, not stored
    if (real) offset += comp->count;
    field.comps.push_back(std::move(comp.value()));
    in.next();
  }
  if (real)
    if (auto e = registerField(in, data, field.info)) return e;
  header.fields.push_back(std::move(field));
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// Element headers.

/// The maps of one block's functions from its value labels ("d/ds1 + d/ds1", "zero") or, in
/// the legacy dialect, its value indices (1-based positions in the node's values, 0 = zero).
std::optional<Error> parseValueMaps(const ExLineReader& in, const std::vector<std::string>& toks,
                                    bool indices, const std::vector<int>& blockNodes,
                                    string_view block, std::vector<std::vector<Term>>& funcs) {
  for (size_t f = 0; f < toks.size(); ++f) {
    if (indices) {
      const std::optional<long> k = parseInt(toks[f]);
      if (!k || *k < 0) return in.err("expected a value index >= 0, found " + quote(toks[f]));
      if (*k == 0) continue;
      if (blockNodes.size() != 1 || blockNodes[0] == 0)
        return in.err("legacy value indices need a single local node, found block " +
                      quote(block));
      Term t;
      t.localNode = blockNodes[0];
      t.legacyIndex = static_cast<int>(*k);
      funcs[f].push_back(t);
    } else {
      if (toks[f] == "zero") continue;
      const std::vector<string_view> terms = split(toks[f], '+');
      if (terms.size() != blockNodes.size())
        return in.err("value label " + quote(toks[f]) + " has " + std::to_string(terms.size()) +
                      " terms but the block " + quote(block) + " names " +
                      std::to_string(blockNodes.size()) + " nodes");
      for (size_t t = 0; t < terms.size(); ++t) {
        Term term;
        term.localNode = blockNodes[t];
        if (term.localNode == 0)
          return in.err("local node 0 may only map 'zero', found " + quote(toks[f]));
        if (!parseLabelVersion(terms[t], term.label, term.version))
          return in.err("unknown value label " + quote(terms[t]));
        funcs[f].push_back(term);
      }
    }
  }
  return std::nullopt;
}

/// "Scale factor indices: 1*2 3 0 ...": the scale factors multiplying each term of each map.
std::optional<Error> parseScaleFactorIndices(ExLineReader& in, const ElementHeader& header,
                                             size_t count, std::vector<std::vector<Term>>& funcs) {
  in.startDataAfterColon();
  std::vector<std::string> toks;
  if (auto e = in.readTokens(count, toks, "scale factor indices")) return e;
  if (auto e = in.finishLine()) return e;
  for (size_t f = 0; f < toks.size(); ++f) {
    if (funcs[f].empty()) continue;
    const std::vector<string_view> terms = split(toks[f], '+');
    if (terms.size() != funcs[f].size())
      return in.err("scale factor index " + quote(toks[f]) + " has " +
                    std::to_string(terms.size()) + " terms, expected " +
                    std::to_string(funcs[f].size()));
    for (size_t t = 0; t < terms.size(); ++t)
      for (string_view s : split(terms[t], '*')) {
        const std::optional<long> k = parseInt(s);
        if (!k || *k < 0 || *k > header.scaleFactorTotal)
          return in.err("scale factor index " + quote(s) + " out of range 0.." +
                        std::to_string(header.scaleFactorTotal));
        if (*k > 0) funcs[f][t].scaleFactors.push_back(static_cast<int>(*k));
      }
  }
  return std::nullopt;
}

/// One block of a node based component: "2+3. #Values=2", its value labels (or legacy value
/// indices) and its optional scale factor indices. Appends the block's maps to comp.functions.
std::optional<Error> parseNodeMapBlock(ExLineReader& in, const ElementHeader& header,
                                       ComponentTemplate& comp, int version) {
  const string_view bl = in.line();
  const size_t bdot = bl.find('.');
  std::vector<int> blockNodes;
  for (string_view t : split(bl.substr(0, bdot), '+')) {
    const std::optional<long> v = parseInt(t);
    if (!v || *v < 0 || *v > header.nodes)
      return in.err("local node " + quote(t) + " out of range 0.." +
                    std::to_string(header.nodes) + " (#Nodes=" + std::to_string(header.nodes) +
                    ")");
    blockNodes.push_back(static_cast<int>(*v));
  }
  const std::optional<long> nv = intAfter(bl, "#Values=");
  if (!nv || *nv < 1 || *nv > 4096) return in.err("expected #Values=N >= 1, found " + quote(bl));
  in.next();
  const string_view vl = in.line();
  const bool indices = startsWith(vl, "Value indices:");
  const bool labels = startsWith(vl, "Value labels:");
  if (!indices && !labels)
    return in.err("expected 'Value indices:' or 'Value labels:', found " +
                  (in.atEnd() ? std::string("the end of the file") : quote(vl)));
  if (indices && version >= 2)
    return in.err("legacy 'Value indices:' are not allowed in EX Version " +
                  std::to_string(version) + "; expected 'Value labels:'");
  in.startDataAfterColon();
  std::vector<std::string> toks;
  if (auto e = in.readTokens(static_cast<size_t>(*nv), toks, "value labels")) return e;
  if (auto e = in.finishLine()) return e;
  std::vector<std::vector<Term>> funcs(static_cast<size_t>(*nv));
  if (auto e = parseValueMaps(in, toks, indices, blockNodes, bl, funcs)) return e;
  if (startsWith(in.line(), "Scale factor indices:"))
    if (auto e = parseScaleFactorIndices(in, header, static_cast<size_t>(*nv), funcs)) return e;
  for (auto& f : funcs) comp.functions.push_back(std::move(f));
  return std::nullopt;
}

/// The blocks of a node based component, until every one of its `nfun` functions has a map
/// (or, for bases this reader does not evaluate, nfun < 0, while block labels follow).
std::optional<Error> parseNodeBased(ExLineReader& in, const ElementHeader& header,
                                    ComponentTemplate& comp, int nfun, int version) {
  comp.mapping = Mapping::Node;
  if (startsWith(in.line(), "#Nodes=")) in.next();
  // Bounded by the file length: every block consumes its lines.
  while (!in.atEnd() && isBlockLabel(in.line()) &&
         (nfun < 0 || static_cast<int>(comp.functions.size()) < nfun))
    if (auto e = parseNodeMapBlock(in, header, comp, version)) return e;
  if (nfun >= 0 && static_cast<int>(comp.functions.size()) != nfun)
    return in.err("component " + quote(comp.name) + " with basis " + quote(comp.basisString) +
                  " needs " + std::to_string(nfun) + " parameter maps, found " +
                  std::to_string(comp.functions.size()) + " before " +
                  (in.atEnd() ? std::string("the end of the file") : quote(in.line())));
  return std::nullopt;
}

/// "#xi1=N, #xi2=N, #xi3=N" of a grid based component: (N1+1)(N2+1)(N3+1) element values.
std::optional<Error> parseGridBased(ExLineReader& in, ElementHeader& header,
                                    ComponentTemplate& comp) {
  comp.mapping = Mapping::Grid;
  const string_view gl = in.line();
  int count = 1;
  for (int a = 1; a <= header.dimension; ++a) {
    const std::optional<long> d = intAfter(gl, "#xi" + std::to_string(a) + "=");
    if (!d || *d < 0 || *d > 1000)
      return in.err("expected #xi1=N, #xi2=N, ... for a grid based component, found " +
                    quote(gl));
    comp.grid.push_back(static_cast<int>(*d));
    count *= static_cast<int>(*d) + 1;
  }
  in.next();
  comp.valuesOffset = header.valuesTotal;
  comp.valuesCount = count;
  header.valuesTotal += count;
  return std::nullopt;
}

/// An element component: "NAME. BASIS, MODIFY, MAPPING" and what its mapping needs.
std::optional<Error> parseComponent(ExLineReader& in, ElementHeader& header,
                                    ComponentTemplate& comp, int version) {
  const string_view l = in.line();
  const size_t dot = l.find('.');
  if (dot == string_view::npos)
    return in.err("expected component NAME. BASIS, MODIFY, MAPPING, found " + quote(l));
  comp.name = std::string(trim(l.substr(0, dot)));
  const std::vector<string_view> parts = split(l.substr(dot + 1), ',');
  if (parts.size() < 3)
    return in.err("expected component NAME. BASIS, MODIFY, MAPPING, found " + quote(l));
  comp.basisString = std::string(parts[0]);
  comp.basisKnown = parseExBasis(parts[0], comp.bases);
  if (!comp.basisKnown && header.dimension == 3)
    return in.err("unknown basis " + quote(parts[0]) +
                  " (expected a product of constant, l.Lagrange, q.Lagrange, c.Lagrange, "
                  "c.Hermite, LagrangeHermite, HermiteLagrange)");
  if (comp.basisKnown && static_cast<int>(comp.bases.size()) != header.dimension)
    return in.err("basis " + quote(parts[0]) + " has " + std::to_string(comp.bases.size()) +
                  " directions but the shape has dimension " + std::to_string(header.dimension));
  bool modifyOk = false;
  comp.modify = parseModify(parts[1], modifyOk);
  if (!modifyOk) return in.err("unknown modify function " + quote(parts[1]));
  string_view mapping = parts[2];
  const size_t mdot = mapping.find('.');
  if (mdot != string_view::npos) mapping = trim(mapping.substr(0, mdot));
  const int nfun = comp.basisKnown ? exBasisFunctionCount(comp.bases) : -1;
  in.next();
  if (mapping == "standard node based" || mapping == "general node based")
    return parseNodeBased(in, header, comp, nfun, version);
  if (mapping == "grid based") return parseGridBased(in, header, comp);
  if (mapping == "element based") {
    comp.mapping = Mapping::Element;
    if (nfun < 0)
      return in.err("element based component with unsupported basis " + quote(comp.basisString));
    comp.valuesOffset = header.valuesTotal;
    comp.valuesCount = nfun;
    header.valuesTotal += nfun;
    return std::nullopt;
  }
  return in.err("expected 'standard node based', 'element based' or 'grid based', found " +
                quote(parts[2]));
}

/// "#Scale factor sets=N" and its N "NAME, #Scale factors=M" lines.
std::optional<Error> parseScaleFactorSets(ExLineReader& in, ElementHeader& header) {
  const std::optional<long> ns = intAfter(in.line(), "#Scale factor sets=");
  if (!ns || *ns < 0 || *ns > 1000)
    return in.err("expected #Scale factor sets=N, found " + quote(in.line()));
  in.next();
  for (long s = 0; s < *ns; ++s) {
    const std::optional<long> n = intAfter(in.line(), "#Scale factors=");
    if (in.atEnd() || !n || *n < 0 || *n > 100000)
      return in.err("expected scale factor set " + std::to_string(s + 1) + " of " +
                    std::to_string(*ns) + " (NAME, #Scale factors=N), found " +
                    (in.atEnd() ? std::string("the end of the file") : quote(in.line())));
    header.scaleFactorTotal += static_cast<int>(*n);
    in.next();
  }
  return std::nullopt;
}

/// Field `i` (1-based) of an element header: its declaration line and its components.
std::optional<Error> parseElementField(ExLineReader& in, ExData& data, int i,
                                       ElementHeader& header, int version) {
  if (in.atEnd())
    return in.err("expected field declaration " + std::to_string(i) +
                  "), found the end of the file");
  ElementFieldTemplate field;
  field.where = in.here();
  if (auto e = parseFieldLine(in, field.info, i, false)) return e;
  in.next();
  for (int c = 0; c < field.info.components; ++c) {
    const string_view l = in.line();
    if (in.atEnd() || isBlockLabel(l) || l.find("#Components=") != string_view::npos ||
        startsWith(l, "Element:") || l.find(',') == string_view::npos)
      return in.err("field " + quote(field.info.name) + " declares " +
                    std::to_string(field.info.components) + " components; expected component " +
                    std::to_string(c + 1) + " (NAME. BASIS, MODIFY, MAPPING), found " +
                    (in.atEnd() ? std::string("the end of the file") : quote(l)));
    ComponentTemplate comp;
    if (auto e = parseComponent(in, header, comp, version)) return e;
    field.info.componentNames.push_back(comp.name);
    field.comps.push_back(std::move(comp));
  }
  if (auto e = registerField(in, data, field.info)) return e;
  header.fields.push_back(std::move(field));
  return std::nullopt;
}

}  // namespace

Result<std::shared_ptr<const NodeHeader>> parseNodeHeader(ExLineReader& in, ExData& data) {
  const std::optional<long> nf = intAfter(in.line(), "#Fields=");
  if (!nf || *nf < 0 || *nf > 1000) return in.err("expected #Fields=N, found " + quote(in.line()));
  in.next();
  auto header = std::make_shared<NodeHeader>();
  int offset = 0;
  for (int i = 1; i <= *nf; ++i)
    if (auto e = parseNodeField(in, data, i, offset, *header)) return *e;
  header->valueCount = offset;
  return std::shared_ptr<const NodeHeader>(std::move(header));
}

Result<std::shared_ptr<const ElementHeader>> parseElementHeader(ExLineReader& in, ExData& data,
                                                                int dimension, int version) {
  auto header = std::make_shared<ElementHeader>();
  header->dimension = dimension;
  if (startsWith(in.line(), "#Scale factor sets="))
    if (auto e = parseScaleFactorSets(in, *header)) return *e;
  if (startsWith(in.line(), "#Nodes=")) {
    const std::optional<long> n = intAfter(in.line(), "#Nodes=");
    if (!n || *n < 0 || *n > 100000) return in.err("expected #Nodes=N, found " + quote(in.line()));
    header->nodes = static_cast<int>(*n);
    in.next();
  }
  const std::optional<long> nf = intAfter(in.line(), "#Fields=");
  if (!startsWith(in.line(), "#Fields=") || !nf || *nf < 0 || *nf > 1000)
    return in.err("expected #Fields=N in the element header, found " +
                  (in.atEnd() ? std::string("the end of the file") : quote(in.line())));
  in.next();
  for (int i = 1; i <= *nf; ++i)
    if (auto e = parseElementField(in, data, i, *header, version)) return *e;
  return std::shared_ptr<const ElementHeader>(std::move(header));
}

}  // namespace xiray::ex
