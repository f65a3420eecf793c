// EX reader: the parser of one file (see formats/ex_parser.h). run() walks the lines and
// hands each keyword to the function for that block of the format. Neighbours:
// formats/ex_headers.cpp (the #Fields= headers), formats/ex_tokenizer.cpp (lines, numbers).
#include "formats/ex_parser.h"

#include <cmath>
#include <string_view>
#include <utility>
#include <vector>

#include "core/check.h"
#include "formats/ex_headers.h"

namespace xiray::ex {

using std::string_view;

ExParser::ExParser(std::string fileName, const std::string& text, ExData& data,
                   std::string defaultNodeset)
    : in_(std::move(fileName), text),
      data_(data),
      nodeset_(defaultNodeset),
      defaultNodeset_(std::move(defaultNodeset)) {}

Status ExParser::run() {
  bool any = false;
  // Bounded: every step advances the line (directly or through a parse function) or returns.
  while (true) {
    if (auto e = in_.finishLine()) return *e;
    if (in_.atEnd()) break;
    const string_view l = in_.line();
    if (l.empty()) {
      in_.next();
      continue;
    }
    any = true;
    const size_t before = in_.lineIndex();
    if (auto e = parseLine(l)) return *e;
    XIRAY_CHECK(in_.lineIndex() > before || in_.inDataBlock());
  }
  if (!any) return Error{in_.file() + ":1: empty file, expected EX text"};
  return Ok{};
}

std::optional<Error> ExParser::parseLine(string_view l) {
  if (startsWith(l, "EX Version:")) return parseVersion(l);
  if (startsWith(l, "Region:")) {
    beginRegion(l);
    return std::nullopt;
  }
  if (startsWith(l, "Group name:")) {
    nodesMode_ = true;
    dimension_ = 0;
    in_.next();
    return std::nullopt;
  }
  if (startsWith(l, "!#nodeset")) {
    nodesMode_ = true;
    nodeset_ = std::string(trim(l.substr(9)));
    in_.next();
    return std::nullopt;
  }
  if (startsWith(l, "!#mesh")) return beginMesh(l);
  if (l[0] == '!') {  // a comment
    in_.next();
    return std::nullopt;
  }
  if (startsWith(l, "Define node template:")) return defineNodeTemplate(l);
  if (startsWith(l, "Node template:")) return useNodeTemplate(l);
  if (startsWith(l, "Define element template:")) return defineElementTemplate(l);
  if (startsWith(l, "Element template:")) return useElementTemplate(l);
  if (startsWith(l, "Shape.")) return parseShape(l);
  if (startsWith(l, "#Fields=") || startsWith(l, "#Scale factor sets=") ||
      startsWith(l, "#Nodes="))
    return parseFieldHeader(l);
  if (startsWith(l, "Node:")) return parseNode();
  if (startsWith(l, "Element:")) return parseElement();
  if (startsWith(l, "Node group:") || startsWith(l, "Element group:")) {
    skipGroupList();
    return std::nullopt;
  }
  return in_.err(
      "expected an EX keyword (Region:, Group name:, Shape., #Fields=, Node:, "
      "Element:, ...), found " +
      quote(l));
}

// ---------------------------------------------------------------------------------------
// Sections, templates and shapes.

namespace {

/// The template `name` of `templates`; `kind` ("node", "element") names it in the error.
template <typename Header>
Result<Header> namedTemplate(const ExLineReader& in, const std::map<std::string, Header>& templates,
                             const char* kind, string_view name) {
  const auto it = templates.find(std::string(name));
  if (it == templates.end())
    return in.err(std::string(kind) + " template " + quote(name) + " is not defined");
  return it->second;
}

}  // namespace

std::optional<Error> ExParser::parseVersion(string_view l) {
  const std::optional<long> v = parseInt(l.substr(11));
  if (!v || *v < 1 || *v > 3) return in_.err("expected EX Version: 1, 2 or 3, found " + quote(l));
  version_ = static_cast<int>(*v);
  in_.next();
  return std::nullopt;
}

void ExParser::beginRegion(string_view l) {
  region_ = std::string(trim(l.substr(7)));
  nodesMode_ = true;
  nodeset_ = defaultNodeset_;
  dimension_ = 0;
  in_.next();
}

std::optional<Error> ExParser::beginMesh(string_view l) {
  const std::optional<long> d = intAfter(l, "dimension=");
  if (!d || *d < 1 || *d > 3)
    return in_.err("expected !#mesh NAME, dimension=1..3, found " + quote(l));
  nodesMode_ = false;
  dimension_ = static_cast<int>(*d);
  elementHeader_.reset();
  in_.next();
  return std::nullopt;
}

std::optional<Error> ExParser::defineNodeTemplate(string_view l) {
  const std::string name(trim(l.substr(21)));
  in_.next();
  if (startsWith(in_.line(), "Shape.")) in_.next();
  Result<std::shared_ptr<const NodeHeader>> h = parseNodeHeader(in_, data_);
  if (!h) return Error{h.error()};
  nodeTemplates_[name] = h.value();
  return std::nullopt;
}

std::optional<Error> ExParser::useNodeTemplate(string_view l) {
  Result<std::shared_ptr<const NodeHeader>> h =
      namedTemplate(in_, nodeTemplates_, "node", trim(l.substr(14)));
  if (!h) return Error{h.error()};
  nodeHeader_ = h.value();
  nodesMode_ = true;
  in_.next();
  return std::nullopt;
}

std::optional<Error> ExParser::defineElementTemplate(string_view l) {
  const std::string name(trim(l.substr(24)));
  in_.next();
  const std::optional<long> d = intAfter(in_.line(), "Dimension=");
  if (!startsWith(in_.line(), "Shape.") || !d || *d < 1 || *d > 3)
    return in_.err("expected Shape. Dimension=1..3 after Define element template, found " +
                   quote(in_.line()));
  in_.next();
  Result<std::shared_ptr<const ElementHeader>> h =
      parseElementHeader(in_, data_, static_cast<int>(*d), version_);
  if (!h) return Error{h.error()};
  elementTemplates_[name] = h.value();
  return std::nullopt;
}

std::optional<Error> ExParser::useElementTemplate(string_view l) {
  Result<std::shared_ptr<const ElementHeader>> h =
      namedTemplate(in_, elementTemplates_, "element", trim(l.substr(17)));
  if (!h) return Error{h.error()};
  elementHeader_ = h.value();
  nodesMode_ = false;
  dimension_ = elementHeader_->dimension;
  in_.next();
  return std::nullopt;
}

std::optional<Error> ExParser::parseShape(string_view l) {
  const std::optional<long> d = intAfter(l, "Dimension=");
  if (!d || *d < 0 || *d > 3) return in_.err("expected Shape. Dimension=0..3, found " + quote(l));
  dimension_ = static_cast<int>(*d);
  nodesMode_ = dimension_ == 0;
  auto empty = std::make_shared<ElementHeader>();
  empty->dimension = dimension_;
  elementHeader_ = nodesMode_ ? nullptr : empty;
  in_.next();
  return std::nullopt;
}

std::optional<Error> ExParser::parseFieldHeader(string_view l) {
  if (nodesMode_) {
    if (!startsWith(l, "#Fields="))
      return in_.err("element header line " + quote(l) +
                     " in a node section (missing Shape. Dimension=N?)");
    Result<std::shared_ptr<const NodeHeader>> h = parseNodeHeader(in_, data_);
    if (!h) return Error{h.error()};
    nodeHeader_ = h.value();
  } else {
    Result<std::shared_ptr<const ElementHeader>> h =
        parseElementHeader(in_, data_, dimension_, version_);
    if (!h) return Error{h.error()};
    elementHeader_ = h.value();
  }
  return std::nullopt;
}

void ExParser::skipGroupList() {
  in_.next();
  while (!in_.atEnd() && !in_.line().empty() &&
         in_.line().find_first_not_of("0123456789., \t") == string_view::npos)
    in_.next();
}

// ---------------------------------------------------------------------------------------
// Node records.

std::optional<Error> ExParser::parseNode() {
  const std::optional<long> id = parseInt(in_.line().substr(5));
  if (!id || *id < 0) return in_.err("expected Node: ID, found " + quote(in_.line()));
  if (!nodeHeader_)
    return in_.err("node " + std::to_string(*id) +
                   " comes before any node field header (#Fields=)");
  in_.next();
  NodeDefinition node;
  node.header = nodeHeader_;
  std::vector<double> part;
  for (const NodeField& f : nodeHeader_->fields) {
    if (!f.comps.empty() && f.comps[0].offset < 0) {
      if (auto e = skipNonRealValues(f, *id)) return e;
      continue;
    }
    size_t count = 0;
    for (const NodeComponent& c : f.comps) count += static_cast<size_t>(c.count);
    if (auto e = in_.readNumbers(
            count, part, "values for node " + std::to_string(*id) + " field " + quote(f.info.name)))
      return e;
    node.values.insert(node.values.end(), part.begin(), part.end());
  }
  if (auto e = in_.finishLine()) return e;
  // Only the mesh nodeset "nodes" feeds elements; data points and other nodesets are skipped.
  if (nodeset_ == "nodes")
    data_.regions[region_].nodes[*id].definitions.push_back(std::move(node));
  return std::nullopt;
}

std::optional<Error> ExParser::skipNonRealValues(const NodeField& field, long node) {
  const std::string what =
      "values of field " + quote(field.info.name) + " at node " + std::to_string(node);
  std::vector<std::string> toks;
  std::vector<double> xi;
  for (const NodeComponent& c : field.comps)
    for (int v = 0; v < c.count; ++v) {
      if (auto e = in_.readTokens(1, toks, what)) return e;
      if (field.info.valueType == "element_xi") {
        // Legacy "E|F|L ID DIM xi..."; v2/v3 "ID xi..." with the host mesh dimension.
        int dim = field.info.hostDimension;
        if (toks[0] == "E" || toks[0] == "F" || toks[0] == "L") {
          if (auto e = in_.readTokens(2, toks, what)) return e;
          const std::optional<long> d = parseInt(toks[1]);
          if (!d || *d < 1 || *d > 3)
            return in_.err("expected an element dimension 1..3 in " + what + ", found " +
                           quote(toks[1]));
          dim = static_cast<int>(*d);
        }
        if (auto e = in_.readNumbers(static_cast<size_t>(dim), xi, what)) return e;
      } else if (!toks[0].empty() && toks[0][0] == '"') {
        // A quoted string may hold spaces: read on to the closing quote (bounded by the file).
        std::string t = toks[0];
        while (t.size() < 2 || t.back() != '"') {
          if (auto e = in_.readTokens(1, toks, what)) return e;
          t = toks[0];
        }
      }
    }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// Element records.

std::optional<Error> ExParser::parseElement() {
  const string_view l = in_.line();
  if (nodesMode_ || !elementHeader_)
    return in_.err("element record before any element shape or header, found " + quote(l));
  long id = 0;
  for (string_view t : split(trim(l.substr(8)), ' ')) {
    if (t.empty()) continue;
    const std::optional<long> v = parseInt(t);
    if (!v || *v < 0) return in_.err("expected Element: ID, found " + quote(l));
    if (id == 0) id = *v;
  }
  ElementDefinition def;
  def.header = elementHeader_;
  def.where = in_.here();
  in_.next();
  const ElementHeader& h = *elementHeader_;
  if (auto e = parseElementLists(h, "element " + std::to_string(id), def)) return e;
  if (h.dimension != 3 || h.fields.empty()) return std::nullopt;
  const auto key = std::make_pair(region_, id);
  auto it = data_.elementIndex.find(key);
  if (it == data_.elementIndex.end()) {
    it = data_.elementIndex.emplace(key, data_.elements.size()).first;
    data_.elements.push_back({region_, id, {}});
  }
  data_.elements[it->second].definitions.push_back(std::move(def));
  return std::nullopt;
}

std::optional<Error> ExParser::parseElementLists(const ElementHeader& h, const std::string& name,
                                                 ElementDefinition& def) {
  bool haveNodes = false, haveScale = false, haveValues = false;
  // Bounded: every branch consumes at least one line.
  while (!in_.atEnd()) {
    const string_view s = in_.line();
    if (startsWith(s, "Faces:")) {
      in_.next();
      while (!in_.atEnd() && !in_.line().empty() &&
             in_.line().find_first_not_of("0123456789-+ \t") == string_view::npos)
        in_.next();
    } else if (startsWith(s, "Values:")) {
      in_.startDataAfterColon();
      if (auto e = in_.readNumbers(static_cast<size_t>(h.valuesTotal), def.values,
                                   "values of " + name))
        return e;
      if (auto e = in_.finishLine()) return e;
      haveValues = true;
    } else if (startsWith(s, "Nodes:")) {
      in_.startDataAfterColon();
      std::vector<double> v;
      if (auto e =
              in_.readNumbers(static_cast<size_t>(h.nodes), v, "node identifiers of " + name))
        return e;
      for (double x : v)
        if (x != std::floor(x) || x < 0 || x > 2e9)
          return in_.err("expected integer node identifiers for " + name);
      def.nodes.assign(v.begin(), v.end());
      if (auto e = in_.finishLine()) return e;
      haveNodes = true;
    } else if (startsWith(s, "Scale factors:")) {
      in_.startDataAfterColon();
      if (auto e = in_.readNumbers(static_cast<size_t>(h.scaleFactorTotal), def.scaleFactors,
                                   "scale factors of " + name))
        return e;
      if (auto e = in_.finishLine()) return e;
      haveScale = true;
    } else {
      break;
    }
  }
  auto found = [&] { return in_.atEnd() ? std::string("the end of the file") : quote(in_.line()); };
  if (h.nodes > 0 && !haveNodes)
    return in_.err("expected 'Nodes:' with " + std::to_string(h.nodes) + " identifiers for " +
                   name + ", found " + found());
  if (h.scaleFactorTotal > 0 && !haveScale)
    return in_.err("expected 'Scale factors:' for " + name + ", found " + found());
  if (h.valuesTotal > 0 && !haveValues)
    return in_.err("expected 'Values:' for " + name + ", found " + found());
  return std::nullopt;
}

}  // namespace xiray::ex
