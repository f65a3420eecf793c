#include "formats/ex_reader.h"

#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "core/basis_conversion.h"
#include "formats/atomic_file.h"
#include "formats/ex_basis.h"

namespace xiray {

Result<std::string> readMaybeGzipFile(const std::filesystem::path& file) {
  Result<std::string> raw = readFile(file);
  if (!raw) return raw;
  const std::string& bytes = raw.value();
  if (bytes.size() < 2 || static_cast<unsigned char>(bytes[0]) != 0x1f ||
      static_cast<unsigned char>(bytes[1]) != 0x8b)
    return raw;
  gzFile gz = gzopen(file.string().c_str(), "rb");
  if (!gz) return Error{file.string() + ": cannot open as gzip stream"};
  std::string out;
  char buffer[1 << 16];
  // Bounded: gzread returns 0 at the end and < 0 on error; each call consumes input.
  for (;;) {
    const int n = gzread(gz, buffer, sizeof(buffer));
    if (n < 0) {
      int code = 0;
      const std::string why = gzerror(gz, &code);
      gzclose(gz);
      return Error{file.string() + ": corrupt gzip data after " + std::to_string(out.size()) +
                   " bytes: " + why};
    }
    if (n == 0) break;
    out.append(buffer, static_cast<size_t>(n));
  }
  gzclose(gz);
  return out;
}

namespace {

using std::string_view;

string_view trim(string_view s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

bool startsWith(string_view s, string_view p) { return s.substr(0, p.size()) == p; }

std::vector<string_view> split(string_view s, char sep) {
  std::vector<string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      out.push_back(trim(s.substr(start, i - start)));
      start = i + 1;
    }
  return out;
}

std::optional<long> parseInt(string_view s) {
  s = trim(s);
  long v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

/// Integer after "key" (e.g. "#Components=") in s, tolerating spaces; nullopt if absent.
std::optional<long> intAfter(string_view s, string_view key) {
  const size_t p = s.find(key);
  if (p == string_view::npos) return std::nullopt;
  size_t a = p + key.size();
  while (a < s.size() && s[a] == ' ') ++a;
  size_t b = a;
  if (b < s.size() && (s[b] == '-' || s[b] == '+')) ++b;
  while (b < s.size() && std::isdigit(static_cast<unsigned char>(s[b]))) ++b;
  return parseInt(s.substr(a, b - a));
}

std::string quote(string_view s) {
  if (s.size() > 80) return "'" + std::string(s.substr(0, 80)) + "…'";
  return "'" + std::string(s) + "'";
}

// ---------------------------------------------------------------------------------------
// Declarations shared by node and element headers.

struct FieldInfo {
  std::string name;
  std::string cmType;
  std::string coordinateName = "rectangular cartesian";
  double focus = 1.0;
  std::string valueType = "real";
  int hostDimension = 3;  // element_xi values: xi count per value (v2/v3)
  int components = 0;
  std::vector<std::string> componentNames;
};

struct NodeComponent {
  std::vector<int> labels;    // canonical label indices
  std::vector<int> versions;  // per label
  std::vector<int> labelStart;
  bool legacyOrder = false;  // versions outermost
  int offset = 0;
  int count = 0;
  /// Position of (label position li, version v, 0-based) in the node's values.
  int index(int li, int v) const {
    if (legacyOrder) return offset + v * static_cast<int>(labels.size()) + li;
    return offset + labelStart[li] + v;
  }
};

struct NodeField {
  FieldInfo info;
  std::vector<NodeComponent> comps;
};

struct NodeHeader {
  std::vector<NodeField> fields;
  int valueCount = 0;
  const NodeField* find(const std::string& name) const {
    for (const NodeField& f : fields)
      if (f.info.name == name) return &f;
    return nullptr;
  }
};

/// One `Node:` block: the field header in force and the real values it lists.
struct NodeDefinition {
  std::shared_ptr<const NodeHeader> header;
  std::vector<double> values;
};

/// A node with every definition read for it, in reading order. As in Zinc, a node defined
/// again (later in the file, or in another file of the model) is merged into the existing one:
/// each field the later block lists replaces that field's earlier values, and the fields it
/// does not list keep theirs (docs/formats.md).
struct Node {
  std::vector<NodeDefinition> definitions;
  /// The latest definition that lists `name`, or null.
  const NodeDefinition* definitionOf(const std::string& name) const {
    for (auto it = definitions.rbegin(); it != definitions.rend(); ++it)
      if (it->header->find(name)) return &*it;
    return nullptr;
  }
};

enum class Modify { None, Increasing, Decreasing, NonIncreasing, NonDecreasing, Closest };
enum class Mapping { Node, Element, Grid };

struct Term {
  int localNode = 0;  // 1-based position in the element's Nodes: list
  int label = 0;
  int version = 1;                // 1-based
  int legacyIndex = 0;            // > 0: legacy positional value index
  std::vector<int> scaleFactors;  // 1-based, product
};

struct ComponentTemplate {
  std::string name;
  std::string basisString;
  std::vector<ExBasis1D> bases;
  bool basisKnown = false;
  Modify modify = Modify::None;
  Mapping mapping = Mapping::Node;
  std::vector<std::vector<Term>> functions;  // empty vector = zero
  std::vector<int> grid;                     // divisions per xi (grid based)
  int valuesOffset = 0;
  int valuesCount = 0;
};

struct ElementFieldTemplate {
  FieldInfo info;
  std::vector<ComponentTemplate> comps;
  std::string where;
};

struct ElementHeader {
  int dimension = 0;
  int scaleFactorTotal = 0;
  int nodes = 0;
  int valuesTotal = 0;
  std::vector<ElementFieldTemplate> fields;
};

struct ElementDefinition {
  std::shared_ptr<const ElementHeader> header;
  std::vector<int> nodes;
  std::vector<double> scaleFactors;
  std::vector<double> values;
  std::string where;
};

struct ElementRecord {
  std::string region;
  long id = 0;
  std::vector<ElementDefinition> definitions;
};

struct Region {
  std::unordered_map<long, Node> nodes;
};

/// Everything read from all files of one model.
struct ExData {
  std::map<std::string, Region> regions;
  std::vector<ElementRecord> elements;
  std::map<std::pair<std::string, long>, size_t> elementIndex;
  std::vector<FieldInfo> fieldOrder;  // first declaration of each field
  std::map<std::string, std::string> fieldWhere;
};

// ---------------------------------------------------------------------------------------

class Parser {
 public:
  /// `defaultNodeset` is "nodes", or "datapoints" for .exdata files.
  Parser(std::string fileName, const std::string& text, ExData& data, std::string defaultNodeset)
      : file_(std::move(fileName)),
        data_(data),
        nodeset_(defaultNodeset),
        defaultNodeset_(std::move(defaultNodeset)) {
    size_t start = 0;
    for (size_t i = 0; i <= text.size(); ++i)
      if (i == text.size() || text[i] == '\n') {
        string_view line(text.data() + start, i - start);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        lines_.push_back(line);
        start = i + 1;
      }
    if (!lines_.empty() && lines_.back().empty()) lines_.pop_back();
  }

  Status run();
  size_t lineCount() const { return lines_.size(); }

 private:
  Error err(const std::string& what) const {
    return Error{file_ + ":" +
                 std::to_string(std::min(ln_, lines_.size() == 0 ? 0 : lines_.size() - 1) + 1) +
                 ": " + what};
  }
  string_view line() const { return ln_ < lines_.size() ? trim(lines_[ln_]) : string_view(); }
  bool atEnd() const { return ln_ >= lines_.size(); }
  std::optional<Error> finishLine();
  std::optional<Error> readNumbers(size_t n, std::vector<double>& out, const std::string& what);
  std::optional<Error> readTokens(size_t n, std::vector<std::string>& out, const std::string& what);
  /// The next whitespace-separated token of a data block, which may wrap over lines; false at
  /// the end of the file.
  bool nextToken(string_view& token);
  /// "FILE:LAST_LINE: expected n WHAT, found FOUND before the end of the file (truncated?)".
  Error truncated(size_t n, size_t found, const std::string& what) const;

  std::optional<Error> parseFieldLine(FieldInfo& info, int expectedNumber, bool allowNonReal);
  std::optional<Error> skipNonRealValues(const NodeField& field, long node);
  std::optional<Error> registerField(const FieldInfo& info);
  Result<std::shared_ptr<const NodeHeader>> parseNodeHeader();
  Result<std::shared_ptr<const ElementHeader>> parseElementHeader(int dimension);
  std::optional<Error> parseComponent(ElementHeader& header, ComponentTemplate& comp);
  std::optional<Error> parseNode();
  std::optional<Error> parseElement();

  std::string file_;
  ExData& data_;
  std::vector<string_view> lines_;
  size_t ln_ = 0;
  size_t col_ = 0;  // > 0 while a numeric block continues on line ln_
  int version_ = 1;
  std::string region_ = "/";
  bool nodesMode_ = true;
  std::string nodeset_;
  std::string defaultNodeset_;
  int dimension_ = 0;
  std::shared_ptr<const NodeHeader> nodeHeader_;
  std::shared_ptr<const ElementHeader> elementHeader_;
  std::map<std::string, std::shared_ptr<const NodeHeader>> nodeTemplates_;
  std::map<std::string, std::shared_ptr<const ElementHeader>> elementTemplates_;
};

std::optional<Error> Parser::finishLine() {
  if (col_ == 0) return std::nullopt;
  const string_view rest = trim(lines_[ln_].substr(std::min(col_, lines_[ln_].size())));
  if (!rest.empty())
    return err("expected the end of the data block, found " + quote(rest) +
               " (more values than the header declares)");
  ++ln_;
  col_ = 0;
  return std::nullopt;
}

bool Parser::nextToken(string_view& token) {
  // Bounded: every iteration consumes a token or advances a line.
  while (ln_ < lines_.size()) {
    const string_view l = lines_[ln_];
    while (col_ < l.size() && std::isspace(static_cast<unsigned char>(l[col_]))) ++col_;
    if (col_ >= l.size()) {
      ++ln_;
      col_ = 0;
      continue;
    }
    size_t e = col_;
    while (e < l.size() && !std::isspace(static_cast<unsigned char>(l[e]))) ++e;
    token = l.substr(col_, e - col_);
    col_ = e;
    return true;
  }
  return false;
}

Error Parser::truncated(size_t n, size_t found, const std::string& what) const {
  return Error{file_ + ":" + std::to_string(lines_.size()) + ": expected " + std::to_string(n) +
               " " + what + ", found " + std::to_string(found) +
               " before the end of the file (truncated?)"};
}

std::optional<Error> Parser::readTokens(size_t n, std::vector<std::string>& out,
                                        const std::string& what) {
  out.clear();
  string_view token;
  while (out.size() < n) {
    if (!nextToken(token)) return truncated(n, out.size(), what);
    out.emplace_back(token);
  }
  return std::nullopt;
}

std::optional<Error> Parser::readNumbers(size_t n, std::vector<double>& out,
                                         const std::string& what) {
  out.clear();
  out.reserve(std::min<size_t>(n, 1 << 16));  // n comes from the file
  string_view token;
  while (out.size() < n) {
    if (!nextToken(token)) return truncated(n, out.size(), what);
    const std::string tok(token);
    char* endp = nullptr;
    const double v = std::strtod(tok.c_str(), &endp);
    if (endp != tok.c_str() + tok.size() || tok.empty())
      return err("expected " + std::to_string(n) + " " + what + ", found " +
                 std::to_string(out.size()) + " and then " + quote(tok));
    if (!std::isfinite(v))
      return err("expected a finite number in " + what + ", found " + quote(tok));
    out.push_back(v);
  }
  return std::nullopt;
}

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

std::optional<Error> Parser::parseFieldLine(FieldInfo& info, int expectedNumber,
                                            bool allowNonReal) {
  const string_view l = line();
  const size_t paren = l.find(')');
  const std::optional<long> number =
      paren == string_view::npos ? std::nullopt : parseInt(l.substr(0, paren));
  if (!number || *number != expectedNumber)
    return err("expected field declaration " + std::to_string(expectedNumber) +
               ") NAME, TYPE, ..., #Components=N, found " + quote(l));
  const string_view rest = l.substr(paren + 1);
  const size_t comps = rest.find("#Components=");
  const std::optional<long> n = intAfter(rest, "#Components=");
  if (comps == string_view::npos || !n || *n < 1 || *n > 64)
    return err("expected #Components=N (1..64) in field declaration, found " + quote(l));
  info.components = static_cast<int>(*n);
  const std::vector<string_view> parts = split(rest.substr(0, comps), ',');
  if (parts.size() < 2 || parts[0].empty())
    return err("expected NAME, CM TYPE before #Components=, found " + quote(l));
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
        return err("expected focus=POSITIVE NUMBER, found " + quote(p));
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
        return err("expected host mesh dimension=1..3, found " + quote(p));
      info.hostDimension = static_cast<int>(*d);
    } else if (p.find('=') == string_view::npos) {
      return err("unknown coordinate system or value type " + quote(p) + " in field " +
                 quote(info.name));
    }
  }
  if (!allowNonReal &&
      (info.valueType == "string" || info.valueType == "element_xi" || info.valueType == "url"))
    return err("field " + quote(info.name) + " has value type " + info.valueType +
               "; only real and integer fields are supported");
  return std::nullopt;
}

std::optional<Error> Parser::registerField(const FieldInfo& info) {
  for (const FieldInfo& f : data_.fieldOrder)
    if (f.name == info.name) {
      if (f.components != info.components)
        return err("field " + quote(info.name) + " declared with " +
                   std::to_string(info.components) + " components here but " +
                   std::to_string(f.components) + " at " + data_.fieldWhere[info.name]);
      return std::nullopt;
    }
  data_.fieldOrder.push_back(info);
  data_.fieldWhere[info.name] = file_ + ":" + std::to_string(ln_ + 1);
  return std::nullopt;
}

/// Splits "a(2),b,c(3)" at commas outside parentheses.
std::vector<string_view> splitTopLevel(string_view s) {
  std::vector<string_view> out;
  int depth = 0;
  size_t start = 0;
  for (size_t i = 0; i <= s.size(); ++i) {
    if (i < s.size() && s[i] == '(') ++depth;
    if (i < s.size() && s[i] == ')') --depth;
    if (i == s.size() || (s[i] == ',' && depth == 0)) {
      out.push_back(trim(s.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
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

Result<std::shared_ptr<const NodeHeader>> Parser::parseNodeHeader() {
  const std::optional<long> nf = intAfter(line(), "#Fields=");
  if (!nf || *nf < 0 || *nf > 1000) return err("expected #Fields=N, found " + quote(line()));
  ++ln_;
  auto header = std::make_shared<NodeHeader>();
  int offset = 0;
  for (int i = 1; i <= *nf; ++i) {
    if (atEnd())
      return err("expected field declaration " + std::to_string(i) +
                 "), found the end of the file");
    NodeField field;
    if (auto e = parseFieldLine(field.info, i, true)) return *e;
    const bool real = field.info.valueType == "real" || field.info.valueType == "integer";
    ++ln_;
    for (int c = 0; c < field.info.components; ++c) {
      const string_view l = line();
      const size_t dot = l.find('.');
      const bool legacy = l.find("#Derivatives=") != string_view::npos;
      const bool v2 = l.find("#Values=") != string_view::npos;
      if (atEnd() || dot == string_view::npos || (!legacy && !v2))
        return err("field " + quote(field.info.name) + " declares " +
                   std::to_string(field.info.components) + " components; expected component " +
                   std::to_string(c + 1) + " (NAME. #Values=N (...) or NAME. Value index=.., " +
                   "#Derivatives=..), found " +
                   (atEnd() ? std::string("the end of the file") : quote(l)));
      NodeComponent comp;
      field.info.componentNames.emplace_back(trim(l.substr(0, dot)));
      const size_t open = l.find('(');
      std::vector<string_view> labelTokens;
      if (open != string_view::npos) {
        int depth = 0;
        size_t close = string_view::npos;
        for (size_t k = open; k < l.size(); ++k) {
          if (l[k] == '(') ++depth;
          if (l[k] == ')' && --depth == 0) {
            close = k;
            break;
          }
        }
        if (close == string_view::npos) return err("unbalanced parentheses in " + quote(l));
        labelTokens = splitTopLevel(l.substr(open + 1, close - open - 1));
      }
      if (legacy) {
        const std::optional<long> nd = intAfter(l, "#Derivatives=");
        const std::optional<long> nv = intAfter(l, "#Versions=");
        if (!nd || *nd < 0 || *nd > 7 || (nv && (*nv < 1 || *nv > 100000)))
          return err("expected #Derivatives=0..7 and #Versions>=1, found " + quote(l));
        comp.labels.push_back(0);
        if (!labelTokens.empty()) {
          if (static_cast<long>(labelTokens.size()) != *nd)
            return err("expected " + std::to_string(*nd) + " derivative names, found " +
                       std::to_string(labelTokens.size()) + " in " + quote(l));
          for (string_view t : labelTokens) {
            const int li = exValueLabelIndex(t);
            if (li <= 0) return err("unknown derivative label " + quote(t));
            comp.labels.push_back(li);
          }
        } else {
          for (int d = 1; d <= *nd; ++d) comp.labels.push_back(d);
        }
        comp.versions.assign(comp.labels.size(), nv ? static_cast<int>(*nv) : 1);
        comp.legacyOrder = true;
      } else {
        const std::optional<long> nv = intAfter(l, "#Values=");
        if (!nv || *nv < 0) return err("expected #Values=N, found " + quote(l));
        if (*nv > 0 && labelTokens.empty())
          return err("expected a list of value labels (value,d/ds1,...) in " + quote(l));
        for (string_view t : labelTokens) {
          int li = 0, v = 1;
          if (!parseLabelVersion(t, li, v)) return err("unknown value label " + quote(t));
          comp.labels.push_back(li);
          comp.versions.push_back(v);
        }
      }
      int count = 0;
      for (size_t k = 0; k < comp.labels.size(); ++k) {
        comp.labelStart.push_back(count);
        count += comp.versions[k];
      }
      if (!legacy) {
        const long declared = *intAfter(l, "#Values=");
        if (declared != count)
          return err("#Values=" + std::to_string(declared) + " but the label list holds " +
                     std::to_string(count) + " values in " + quote(l));
      }
      comp.offset = real ? offset : -1;  // non-real values are skipped, not stored
      comp.count = count;
      if (real) offset += count;
      field.comps.push_back(std::move(comp));
      ++ln_;
    }
    if (real)
      if (auto e = registerField(field.info)) return *e;
    header->fields.push_back(std::move(field));
  }
  header->valueCount = offset;
  return std::shared_ptr<const NodeHeader>(std::move(header));
}

bool isBlockLabel(string_view l) {
  const size_t dot = l.find('.');
  if (dot == string_view::npos || dot == 0) return false;
  for (size_t i = 0; i < dot; ++i)
    if (!std::isdigit(static_cast<unsigned char>(l[i])) && l[i] != '+') return false;
  return l.find("#Values=") != string_view::npos;
}

std::optional<Error> Parser::parseComponent(ElementHeader& header, ComponentTemplate& comp) {
  const string_view l = line();
  const size_t dot = l.find('.');
  if (dot == string_view::npos)
    return err("expected component NAME. BASIS, MODIFY, MAPPING, found " + quote(l));
  comp.name = std::string(trim(l.substr(0, dot)));
  const std::vector<string_view> parts = split(l.substr(dot + 1), ',');
  if (parts.size() < 3)
    return err("expected component NAME. BASIS, MODIFY, MAPPING, found " + quote(l));
  comp.basisString = std::string(parts[0]);
  comp.basisKnown = parseExBasis(parts[0], comp.bases);
  if (!comp.basisKnown && header.dimension == 3)
    return err("unknown basis " + quote(parts[0]) +
               " (expected a product of constant, l.Lagrange, q.Lagrange, c.Lagrange, c.Hermite, "
               "LagrangeHermite, HermiteLagrange)");
  if (comp.basisKnown && static_cast<int>(comp.bases.size()) != header.dimension)
    return err("basis " + quote(parts[0]) + " has " + std::to_string(comp.bases.size()) +
               " directions but the shape has dimension " + std::to_string(header.dimension));
  bool modifyOk = false;
  comp.modify = parseModify(parts[1], modifyOk);
  if (!modifyOk) return err("unknown modify function " + quote(parts[1]));
  string_view mapping = parts[2];
  const size_t mdot = mapping.find('.');
  if (mdot != string_view::npos) mapping = trim(mapping.substr(0, mdot));
  const int nfun = comp.basisKnown ? exBasisFunctionCount(comp.bases) : -1;
  ++ln_;
  if (mapping == "standard node based" || mapping == "general node based") {
    comp.mapping = Mapping::Node;
    if (startsWith(line(), "#Nodes=")) ++ln_;
    // Blocks until every function has a map (or, for bases this reader does not evaluate,
    // while block labels follow). Bounded by the file length.
    while (!atEnd() && isBlockLabel(line()) &&
           (nfun < 0 || static_cast<int>(comp.functions.size()) < nfun)) {
      const string_view bl = line();
      const size_t bdot = bl.find('.');
      std::vector<int> blockNodes;
      for (string_view t : split(bl.substr(0, bdot), '+')) {
        const std::optional<long> v = parseInt(t);
        if (!v || *v < 0 || *v > header.nodes)
          return err("local node " + quote(t) + " out of range 0.." + std::to_string(header.nodes) +
                     " (#Nodes=" + std::to_string(header.nodes) + ")");
        blockNodes.push_back(static_cast<int>(*v));
      }
      const std::optional<long> nv = intAfter(bl, "#Values=");
      if (!nv || *nv < 1 || *nv > 4096) return err("expected #Values=N >= 1, found " + quote(bl));
      ++ln_;
      const string_view vl = line();
      const bool indices = startsWith(vl, "Value indices:");
      const bool labels = startsWith(vl, "Value labels:");
      if (!indices && !labels)
        return err("expected 'Value indices:' or 'Value labels:', found " +
                   (atEnd() ? std::string("the end of the file") : quote(vl)));
      if (indices && version_ >= 2)
        return err("legacy 'Value indices:' are not allowed in EX Version " +
                   std::to_string(version_) + "; expected 'Value labels:'");
      col_ = lines_[ln_].find(':') + 1;
      std::vector<std::string> toks;
      if (auto e = readTokens(static_cast<size_t>(*nv), toks, "value labels")) return *e;
      if (auto e = finishLine()) return *e;
      std::vector<std::vector<Term>> funcs(static_cast<size_t>(*nv));
      for (size_t f = 0; f < toks.size(); ++f) {
        if (indices) {
          const std::optional<long> k = parseInt(toks[f]);
          if (!k || *k < 0) return err("expected a value index >= 0, found " + quote(toks[f]));
          if (*k == 0) continue;
          if (blockNodes.size() != 1 || blockNodes[0] == 0)
            return err("legacy value indices need a single local node, found block " + quote(bl));
          Term t;
          t.localNode = blockNodes[0];
          t.legacyIndex = static_cast<int>(*k);
          funcs[f].push_back(t);
        } else {
          if (toks[f] == "zero") continue;
          const std::vector<string_view> terms = split(toks[f], '+');
          if (terms.size() != blockNodes.size())
            return err("value label " + quote(toks[f]) + " has " + std::to_string(terms.size()) +
                       " terms but the block " + quote(bl) + " names " +
                       std::to_string(blockNodes.size()) + " nodes");
          for (size_t t = 0; t < terms.size(); ++t) {
            Term term;
            term.localNode = blockNodes[t];
            if (term.localNode == 0)
              return err("local node 0 may only map 'zero', found " + quote(toks[f]));
            if (!parseLabelVersion(terms[t], term.label, term.version))
              return err("unknown value label " + quote(terms[t]));
            funcs[f].push_back(term);
          }
        }
      }
      if (startsWith(line(), "Scale factor indices:")) {
        col_ = lines_[ln_].find(':') + 1;
        if (auto e = readTokens(static_cast<size_t>(*nv), toks, "scale factor indices")) return *e;
        if (auto e = finishLine()) return *e;
        for (size_t f = 0; f < toks.size(); ++f) {
          if (funcs[f].empty()) continue;
          const std::vector<string_view> terms = split(toks[f], '+');
          if (terms.size() != funcs[f].size())
            return err("scale factor index " + quote(toks[f]) + " has " +
                       std::to_string(terms.size()) + " terms, expected " +
                       std::to_string(funcs[f].size()));
          for (size_t t = 0; t < terms.size(); ++t)
            for (string_view s : split(terms[t], '*')) {
              const std::optional<long> k = parseInt(s);
              if (!k || *k < 0 || *k > header.scaleFactorTotal)
                return err("scale factor index " + quote(s) + " out of range 0.." +
                           std::to_string(header.scaleFactorTotal));
              if (*k > 0) funcs[f][t].scaleFactors.push_back(static_cast<int>(*k));
            }
        }
      }
      for (auto& f : funcs) comp.functions.push_back(std::move(f));
    }
    if (nfun >= 0 && static_cast<int>(comp.functions.size()) != nfun)
      return err("component " + quote(comp.name) + " with basis " + quote(comp.basisString) +
                 " needs " + std::to_string(nfun) + " parameter maps, found " +
                 std::to_string(comp.functions.size()) + " before " +
                 (atEnd() ? std::string("the end of the file") : quote(line())));
  } else if (mapping == "grid based") {
    comp.mapping = Mapping::Grid;
    const string_view gl = line();
    int count = 1;
    for (int a = 1; a <= header.dimension; ++a) {
      const std::optional<long> d = intAfter(gl, "#xi" + std::to_string(a) + "=");
      if (!d || *d < 0 || *d > 1000)
        return err("expected #xi1=N, #xi2=N, ... for a grid based component, found " + quote(gl));
      comp.grid.push_back(static_cast<int>(*d));
      count *= static_cast<int>(*d) + 1;
    }
    ++ln_;
    comp.valuesOffset = header.valuesTotal;
    comp.valuesCount = count;
    header.valuesTotal += count;
  } else if (mapping == "element based") {
    comp.mapping = Mapping::Element;
    if (nfun < 0)
      return err("element based component with unsupported basis " + quote(comp.basisString));
    comp.valuesOffset = header.valuesTotal;
    comp.valuesCount = nfun;
    header.valuesTotal += nfun;
  } else {
    return err("expected 'standard node based', 'element based' or 'grid based', found " +
               quote(parts[2]));
  }
  return std::nullopt;
}

Result<std::shared_ptr<const ElementHeader>> Parser::parseElementHeader(int dimension) {
  auto header = std::make_shared<ElementHeader>();
  header->dimension = dimension;
  if (startsWith(line(), "#Scale factor sets=")) {
    const std::optional<long> ns = intAfter(line(), "#Scale factor sets=");
    if (!ns || *ns < 0 || *ns > 1000)
      return err("expected #Scale factor sets=N, found " + quote(line()));
    ++ln_;
    for (long s = 0; s < *ns; ++s) {
      const std::optional<long> n = intAfter(line(), "#Scale factors=");
      if (atEnd() || !n || *n < 0 || *n > 100000)
        return err("expected scale factor set " + std::to_string(s + 1) + " of " +
                   std::to_string(*ns) + " (NAME, #Scale factors=N), found " +
                   (atEnd() ? std::string("the end of the file") : quote(line())));
      header->scaleFactorTotal += static_cast<int>(*n);
      ++ln_;
    }
  }
  if (startsWith(line(), "#Nodes=")) {
    const std::optional<long> n = intAfter(line(), "#Nodes=");
    if (!n || *n < 0 || *n > 100000) return err("expected #Nodes=N, found " + quote(line()));
    header->nodes = static_cast<int>(*n);
    ++ln_;
  }
  const std::optional<long> nf = intAfter(line(), "#Fields=");
  if (!startsWith(line(), "#Fields=") || !nf || *nf < 0 || *nf > 1000)
    return err("expected #Fields=N in the element header, found " +
               (atEnd() ? std::string("the end of the file") : quote(line())));
  ++ln_;
  for (int i = 1; i <= *nf; ++i) {
    if (atEnd())
      return err("expected field declaration " + std::to_string(i) +
                 "), found the end of the file");
    ElementFieldTemplate field;
    field.where = file_ + ":" + std::to_string(ln_ + 1);
    if (auto e = parseFieldLine(field.info, i, false)) return *e;
    ++ln_;
    for (int c = 0; c < field.info.components; ++c) {
      if (atEnd() || isBlockLabel(line()) || line().find("#Components=") != string_view::npos ||
          startsWith(line(), "Element:") || line().find(',') == string_view::npos)
        return err("field " + quote(field.info.name) + " declares " +
                   std::to_string(field.info.components) + " components; expected component " +
                   std::to_string(c + 1) + " (NAME. BASIS, MODIFY, MAPPING), found " +
                   (atEnd() ? std::string("the end of the file") : quote(line())));
      ComponentTemplate comp;
      if (auto e = parseComponent(*header, comp)) return *e;
      field.info.componentNames.push_back(comp.name);
      field.comps.push_back(std::move(comp));
    }
    if (auto e = registerField(field.info)) return *e;
    header->fields.push_back(std::move(field));
  }
  return std::shared_ptr<const ElementHeader>(std::move(header));
}

std::optional<Error> Parser::parseNode() {
  const std::optional<long> id = parseInt(line().substr(5));
  if (!id || *id < 0) return err("expected Node: ID, found " + quote(line()));
  if (!nodeHeader_)
    return err("node " + std::to_string(*id) + " comes before any node field header (#Fields=)");
  ++ln_;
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
    if (auto e = readNumbers(
            count, part, "values for node " + std::to_string(*id) + " field " + quote(f.info.name)))
      return e;
    node.values.insert(node.values.end(), part.begin(), part.end());
  }
  if (auto e = finishLine()) return e;
  // Only the mesh nodeset "nodes" feeds elements; data points and other nodesets are skipped.
  if (nodeset_ == "nodes")
    data_.regions[region_].nodes[*id].definitions.push_back(std::move(node));
  return std::nullopt;
}

std::optional<Error> Parser::skipNonRealValues(const NodeField& field, long node) {
  const std::string what =
      "values of field " + quote(field.info.name) + " at node " + std::to_string(node);
  std::vector<std::string> toks;
  std::vector<double> xi;
  for (const NodeComponent& c : field.comps)
    for (int v = 0; v < c.count; ++v) {
      if (auto e = readTokens(1, toks, what)) return e;
      if (field.info.valueType == "element_xi") {
        // Legacy "E|F|L ID DIM xi..."; v2/v3 "ID xi..." with the host mesh dimension.
        int dim = field.info.hostDimension;
        if (toks[0] == "E" || toks[0] == "F" || toks[0] == "L") {
          if (auto e = readTokens(2, toks, what)) return e;
          const std::optional<long> d = parseInt(toks[1]);
          if (!d || *d < 1 || *d > 3)
            return err("expected an element dimension 1..3 in " + what + ", found " +
                       quote(toks[1]));
          dim = static_cast<int>(*d);
        }
        if (auto e = readNumbers(static_cast<size_t>(dim), xi, what)) return e;
      } else if (!toks[0].empty() && toks[0][0] == '"') {
        // A quoted string may hold spaces: read on to the closing quote (bounded by the file).
        std::string t = toks[0];
        while (t.size() < 2 || t.back() != '"') {
          if (auto e = readTokens(1, toks, what)) return e;
          t = toks[0];
        }
      }
    }
  return std::nullopt;
}

std::optional<Error> Parser::parseElement() {
  const string_view l = line();
  if (nodesMode_ || !elementHeader_)
    return err("element record before any element shape or header, found " + quote(l));
  long id = 0;
  for (string_view t : split(trim(l.substr(8)), ' ')) {
    if (t.empty()) continue;
    const std::optional<long> v = parseInt(t);
    if (!v || *v < 0) return err("expected Element: ID, found " + quote(l));
    if (id == 0) id = *v;
  }
  const std::string where = file_ + ":" + std::to_string(ln_ + 1);
  ++ln_;
  const ElementHeader& h = *elementHeader_;
  ElementDefinition def;
  def.header = elementHeader_;
  def.where = where;
  bool haveNodes = false, haveScale = false, haveValues = false;
  const std::string name = "element " + std::to_string(id);
  // Bounded: every branch consumes at least one line.
  while (!atEnd()) {
    const string_view s = line();
    if (startsWith(s, "Faces:")) {
      ++ln_;
      while (!atEnd() && !line().empty() &&
             line().find_first_not_of("0123456789-+ \t") == string_view::npos)
        ++ln_;
    } else if (startsWith(s, "Values:")) {
      col_ = lines_[ln_].find(':') + 1;
      if (auto e = readNumbers(static_cast<size_t>(h.valuesTotal), def.values, "values of " + name))
        return e;
      if (auto e = finishLine()) return e;
      haveValues = true;
    } else if (startsWith(s, "Nodes:")) {
      col_ = lines_[ln_].find(':') + 1;
      std::vector<double> v;
      if (auto e = readNumbers(static_cast<size_t>(h.nodes), v, "node identifiers of " + name))
        return e;
      for (double x : v)
        if (x != std::floor(x) || x < 0 || x > 2e9)
          return err("expected integer node identifiers for " + name);
      def.nodes.assign(v.begin(), v.end());
      if (auto e = finishLine()) return e;
      haveNodes = true;
    } else if (startsWith(s, "Scale factors:")) {
      col_ = lines_[ln_].find(':') + 1;
      if (auto e = readNumbers(static_cast<size_t>(h.scaleFactorTotal), def.scaleFactors,
                               "scale factors of " + name))
        return e;
      if (auto e = finishLine()) return e;
      haveScale = true;
    } else {
      break;
    }
  }
  if (h.nodes > 0 && !haveNodes)
    return err("expected 'Nodes:' with " + std::to_string(h.nodes) + " identifiers for " + name +
               ", found " + (atEnd() ? std::string("the end of the file") : quote(line())));
  if (h.scaleFactorTotal > 0 && !haveScale)
    return err("expected 'Scale factors:' for " + name + ", found " +
               (atEnd() ? std::string("the end of the file") : quote(line())));
  if (h.valuesTotal > 0 && !haveValues)
    return err("expected 'Values:' for " + name + ", found " +
               (atEnd() ? std::string("the end of the file") : quote(line())));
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

Status Parser::run() {
  bool any = false;
  // Bounded: every branch advances ln_ (directly or through a parse function) or returns.
  while (true) {
    if (auto e = finishLine()) return *e;
    if (atEnd()) break;
    const string_view l = line();
    if (l.empty()) {
      ++ln_;
      continue;
    }
    any = true;
    const size_t before = ln_;
    if (startsWith(l, "EX Version:")) {
      const std::optional<long> v = parseInt(l.substr(11));
      if (!v || *v < 1 || *v > 3) return err("expected EX Version: 1, 2 or 3, found " + quote(l));
      version_ = static_cast<int>(*v);
      ++ln_;
    } else if (startsWith(l, "Region:")) {
      region_ = std::string(trim(l.substr(7)));
      nodesMode_ = true;
      nodeset_ = defaultNodeset_;
      dimension_ = 0;
      ++ln_;
    } else if (startsWith(l, "Group name:")) {
      nodesMode_ = true;
      dimension_ = 0;
      ++ln_;
    } else if (startsWith(l, "!#nodeset")) {
      nodesMode_ = true;
      nodeset_ = std::string(trim(l.substr(9)));
      ++ln_;
    } else if (startsWith(l, "!#mesh")) {
      const std::optional<long> d = intAfter(l, "dimension=");
      if (!d || *d < 1 || *d > 3)
        return err("expected !#mesh NAME, dimension=1..3, found " + quote(l));
      nodesMode_ = false;
      dimension_ = static_cast<int>(*d);
      elementHeader_.reset();
      ++ln_;
    } else if (l[0] == '!') {
      ++ln_;
    } else if (startsWith(l, "Define node template:")) {
      const std::string name(trim(l.substr(21)));
      ++ln_;
      if (startsWith(line(), "Shape.")) ++ln_;
      Result<std::shared_ptr<const NodeHeader>> h = parseNodeHeader();
      if (!h) return Error{h.error()};
      nodeTemplates_[name] = h.value();
    } else if (startsWith(l, "Node template:")) {
      const std::string name(trim(l.substr(14)));
      const auto it = nodeTemplates_.find(name);
      if (it == nodeTemplates_.end())
        return err("node template " + quote(name) + " is not defined");
      nodeHeader_ = it->second;
      nodesMode_ = true;
      ++ln_;
    } else if (startsWith(l, "Define element template:")) {
      const std::string name(trim(l.substr(24)));
      ++ln_;
      const std::optional<long> d = intAfter(line(), "Dimension=");
      if (!startsWith(line(), "Shape.") || !d || *d < 1 || *d > 3)
        return err("expected Shape. Dimension=1..3 after Define element template, found " +
                   quote(line()));
      ++ln_;
      Result<std::shared_ptr<const ElementHeader>> h = parseElementHeader(static_cast<int>(*d));
      if (!h) return Error{h.error()};
      elementTemplates_[name] = h.value();
    } else if (startsWith(l, "Element template:")) {
      const std::string name(trim(l.substr(17)));
      const auto it = elementTemplates_.find(name);
      if (it == elementTemplates_.end())
        return err("element template " + quote(name) + " is not defined");
      elementHeader_ = it->second;
      nodesMode_ = false;
      dimension_ = elementHeader_->dimension;
      ++ln_;
    } else if (startsWith(l, "Shape.")) {
      const std::optional<long> d = intAfter(l, "Dimension=");
      if (!d || *d < 0 || *d > 3) return err("expected Shape. Dimension=0..3, found " + quote(l));
      dimension_ = static_cast<int>(*d);
      nodesMode_ = dimension_ == 0;
      auto empty = std::make_shared<ElementHeader>();
      empty->dimension = dimension_;
      elementHeader_ = nodesMode_ ? nullptr : empty;
      ++ln_;
    } else if (startsWith(l, "#Fields=") || startsWith(l, "#Scale factor sets=") ||
               startsWith(l, "#Nodes=")) {
      if (nodesMode_) {
        if (!startsWith(l, "#Fields="))
          return err("element header line " + quote(l) +
                     " in a node section (missing Shape. Dimension=N?)");
        Result<std::shared_ptr<const NodeHeader>> h = parseNodeHeader();
        if (!h) return Error{h.error()};
        nodeHeader_ = h.value();
      } else {
        Result<std::shared_ptr<const ElementHeader>> h = parseElementHeader(dimension_);
        if (!h) return Error{h.error()};
        elementHeader_ = h.value();
      }
    } else if (startsWith(l, "Node:")) {
      if (auto e = parseNode()) return *e;
    } else if (startsWith(l, "Element:")) {
      if (auto e = parseElement()) return *e;
    } else if (startsWith(l, "Node group:") || startsWith(l, "Element group:")) {
      ++ln_;
      while (!atEnd() && !line().empty() &&
             line().find_first_not_of("0123456789., \t") == string_view::npos)
        ++ln_;
    } else {
      return err(
          "expected an EX keyword (Region:, Group name:, Shape., #Fields=, Node:, "
          "Element:, ...), found " +
          quote(l));
    }
    XIRAY_CHECK(ln_ > before || col_ > 0);
  }
  if (!any) return Error{file_ + ":1: empty file, expected EX text"};
  return Ok{};
}

// ---------------------------------------------------------------------------------------
// Assembly.

/// θ wrap of the assembled parameters of one component (zinc FE_basis_modify_theta_in_xi1,
/// docs/ex-format.md §9): the apex copy, then the walk along xi1 rows with row and layer offsets.
void modifyTheta(const std::vector<ExBasis1D>& bases, Modify mode, std::vector<double>& values) {
  const int n1 = exBasisNodeCount(bases[0]);
  const int n2 = bases.size() > 1 ? exBasisNodeCount(bases[1]) : 1;
  const int n3 = bases.size() > 2 ? exBasisNodeCount(bases[2]) : 1;
  std::vector<int> first;  // first function (the value) of each basis node, EX order
  std::vector<int> perNode;
  {
    int f = 0;
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m2 = 0; m2 < n2; ++m2)
        for (int m1 = 0; m1 < n1; ++m1) {
          int count = 1;
          const int m[3] = {m1, m2, m3};
          for (size_t a = 0; a < bases.size(); ++a)
            count *= static_cast<int>(exBasisNodeDofs(bases[a], m[a]).size());
          first.push_back(f);
          perNode.push_back(count);
          f += count;
        }
  }
  auto at = [&](int m1, int m2, int m3) -> double& {
    return values[first[(m3 * n2 + m2) * n1 + m1]];
  };
  bool xi2lo = n2 > 1, xi2hi = n2 > 1, xi3lo = n3 > 1, xi3hi = n3 > 1;
  for (int m3 = 0; m3 < n3; ++m3)
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) {
        const bool zero = at(m1, m2, m3) == 0.0;
        if (m2 == 0)
          xi2lo = xi2lo && zero;
        else if (m2 == n2 - 1)
          xi2hi = xi2hi && zero;
        if (m3 == 0)
          xi3lo = xi3lo && zero;
        else if (m3 == n3 - 1)
          xi3hi = xi3hi && zero;
      }
  if (xi3lo) {
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, m2, 0) = at(m1, m2, 1);
  } else if (xi3hi) {
    for (int m2 = 0; m2 < n2; ++m2)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, m2, n3 - 1) = at(m1, m2, n3 - 2);
  } else if (xi2lo) {
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, 0, m3) = at(m1, 1, m3);
  } else if (xi2hi) {
    for (int m3 = 0; m3 < n3; ++m3)
      for (int m1 = 0; m1 < n1; ++m1) at(m1, n2 - 1, m3) = at(m1, n2 - 2, m3);
  }
  const double pi = std::numbers::pi, twoPi = 2.0 * std::numbers::pi;
  double offset2 = 0.0, offset3 = 0.0;
  for (int m3 = 0; m3 < n3; ++m3) {
    const double layerFirst = at(0, 0, m3);
    for (int m2 = 0; m2 < n2; ++m2) {
      const double rowFirst = at(0, m2, m3);
      for (int m1 = 1; m1 < n1; ++m1) {
        const double last = at(m1 - 1, m2, m3);
        double& t = at(m1, m2, m3);
        t += offset2 + offset3;
        switch (mode) {
          case Modify::Closest:
            if (last < t - pi)
              t -= twoPi;
            else if (last > t + pi)
              t += twoPi;
            break;
          case Modify::Decreasing:
            if (last <= t) t -= twoPi;
            break;
          case Modify::Increasing:
            if (last >= t) t += twoPi;
            break;
          case Modify::NonDecreasing:
            if (last > t) t += twoPi;
            break;
          case Modify::NonIncreasing:
            if (last < t) t -= twoPi;
            break;
          case Modify::None:
            break;
        }
      }
      if (m2 + 1 < n2) {  // first node of the next row, against this row's first node
        double& t = at(0, m2 + 1, m3);
        if (t > rowFirst + pi)
          offset2 = -twoPi;
        else if (t < rowFirst - pi)
          offset2 = twoPi;
        else
          offset2 = 0.0;
        t += offset2;
      }
    }
    if (m3 + 1 < n3) {  // first node of the next layer, against this layer's first node
      offset2 = 0.0;
      double& t = at(0, 0, m3 + 1);
      if (t > layerFirst + pi)
        offset3 = -twoPi;
      else if (t < layerFirst - pi)
        offset3 = twoPi;
      else
        offset3 = 0.0;
      t += offset3;
    }
  }
}

struct Assembler {
  const ExData& data;

  Result<std::vector<double>> component(const ElementRecord& rec, const ElementDefinition& def,
                                        const ElementFieldTemplate& field, int c) const {
    const ComponentTemplate& comp = field.comps[c];
    const std::string where = def.where + ": element " + std::to_string(rec.id) + " field " +
                              quote(field.info.name) + " component " + quote(comp.name);
    std::vector<double> params;
    if (comp.mapping == Mapping::Element) {
      params.assign(def.values.begin() + comp.valuesOffset,
                    def.values.begin() + comp.valuesOffset + comp.valuesCount);
    } else {
      const auto regionIt = data.regions.find(rec.region);
      params.assign(comp.functions.size(), 0.0);
      for (size_t f = 0; f < comp.functions.size(); ++f) {
        double sum = 0.0;
        for (const Term& t : comp.functions[f]) {
          if (t.localNode < 1 || t.localNode > static_cast<int>(def.nodes.size()))
            return Error{where + ": local node " + std::to_string(t.localNode) +
                         " is outside the element's " + std::to_string(def.nodes.size()) +
                         " nodes"};
          const long nodeId = def.nodes[t.localNode - 1];
          const Node* node = nullptr;
          if (regionIt != data.regions.end()) {
            const auto it = regionIt->second.nodes.find(nodeId);
            if (it != regionIt->second.nodes.end()) node = &it->second;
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
          const NodeComponent& nc = nf->comps[c];
          int li = -1, v = 0;
          if (t.legacyIndex > 0) {
            const int L = static_cast<int>(nc.labels.size());
            if (L == 0 || t.legacyIndex > nc.count)
              return Error{where + ": value index " + std::to_string(t.legacyIndex) +
                           " exceeds the " + std::to_string(nc.count) + " values of node " +
                           std::to_string(nodeId)};
            li = (t.legacyIndex - 1) % L;
            v = (t.legacyIndex - 1) / L;
            if (v >= nc.versions[li])
              return Error{where + ": value index " + std::to_string(t.legacyIndex) +
                           " names version " + std::to_string(v + 1) + " of " +
                           std::string(exValueLabelName(nc.labels[li])) + " but node " +
                           std::to_string(nodeId) + " stores " + std::to_string(nc.versions[li])};
          } else {
            for (size_t k = 0; k < nc.labels.size(); ++k)
              if (nc.labels[k] == t.label) li = static_cast<int>(k);
            v = t.version - 1;
            if (li < 0 || v >= nc.versions[li])
              return Error{where + ": node " + std::to_string(nodeId) + " has no value " +
                           std::string(exValueLabelName(t.label)) + " version " +
                           std::to_string(t.version)};
          }
          double value = nd->values[nc.index(li, v)];
          for (int s : t.scaleFactors) value *= def.scaleFactors[s - 1];
          sum += value;
        }
        params[f] = sum;
      }
    }
    if (comp.modify != Modify::None) modifyTheta(comp.bases, comp.modify, params);
    return params;
  }
};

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

}  // namespace

Result<Model> readExModel(const std::vector<std::filesystem::path>& files,
                          const ExReadOptions& options) {
  if (files.empty()) return Error{"readExModel: no files given"};
  // Node files first (legacy element maps resolve against node declarations), then the rest
  // in the order given. Assembly happens after all files are read, so this is belt and braces.
  std::vector<std::filesystem::path> ordered;
  auto isNodeFile = [](const std::filesystem::path& p) {
    std::filesystem::path q = p;
    if (q.extension() == ".gz") q = q.stem();
    return q.extension() == ".exnode";
  };
  for (const auto& f : files)
    if (isNodeFile(f)) ordered.push_back(f);
  for (const auto& f : files)
    if (!isNodeFile(f)) ordered.push_back(f);

  ExData data;
  std::string endOfInput;  // "file:LINE" of the last line read
  for (const auto& f : ordered) {
    Result<std::string> text = readMaybeGzipFile(f);
    if (!text) return Error{text.error()};
    const std::string& t = text.value();
    // A binary file: NUL or other control bytes that EX text never holds.
    size_t lineNo = 1;
    for (size_t i = 0; i < t.size(); ++i) {
      const unsigned char ch = static_cast<unsigned char>(t[i]);
      if (ch == '\n') ++lineNo;
      if (ch < 0x20 && ch != '\n' && ch != '\r' && ch != '\t' && ch != '\f' && ch != '\v')
        return Error{f.string() + ":" + std::to_string(lineNo) +
                     ": expected EX text, found binary data (byte 0x" +
                     "0123456789abcdef"[ch >> 4] + "0123456789abcdef"[ch & 15] + " at offset " +
                     std::to_string(i) + ")"};
    }
    std::filesystem::path plain = f;
    if (plain.extension() == ".gz") plain = plain.stem();
    Parser parser(f.string(), t, data, plain.extension() == ".exdata" ? "datapoints" : "nodes");
    Status s = parser.run();
    if (!s) return Error{s.error()};
    endOfInput = f.string() + ":" + std::to_string(std::max<size_t>(1, parser.lineCount()));
  }

  std::string names;
  for (const auto& f : files) names += (names.empty() ? "" : ", ") + f.string();
  if (data.elements.empty())
    return Error{endOfInput + ": expected at least one 3-D element with fields in " + names +
                 ", found none by the end of the input"};

  // Geometry field.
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
  if (geometry.empty())
    return Error{endOfInput +
                 ": expected a geometry field (\"coordinates\" or a coordinate "
                 "field with 3 components) in " +
                 names + ", found none"};

  Model model;
  model.name = files.front().stem().string();
  model.source = names;
  for (const auto& [name, region] : data.regions) model.nodeCount += region.nodes.size();

  std::vector<const FieldInfo*> otherFields;
  for (const FieldInfo& f : data.fieldOrder)
    if (f.name != geometry) otherFields.push_back(&f);
  std::vector<Field> fields(otherFields.size());
  for (size_t i = 0; i < otherFields.size(); ++i) {
    fields[i].name = otherFields[i]->name;
    fields[i].components = otherFields[i]->components;
    fields[i].componentNames = otherFields[i]->componentNames;
  }
  std::vector<bool> fieldUsed(otherFields.size(), false), fieldGrid(otherFields.size(), false),
      fieldBern(otherFields.size(), false);

  Assembler assembler{data};
  for (const ElementRecord& rec : data.elements) {
    // Later definitions of a field on the same element replace earlier ones.
    std::map<std::string, std::pair<const ElementDefinition*, const ElementFieldTemplate*>> defs;
    for (const ElementDefinition& d : rec.definitions)
      for (const ElementFieldTemplate& f : d.header->fields) defs[f.info.name] = {&d, &f};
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
    std::vector<const ComponentTemplate*> comps;
    std::vector<std::vector<double>> params;
    for (int c = 0; c < 3; ++c) {
      if (gf.comps[c].mapping == Mapping::Grid)
        return Error{gf.where + ": geometry component " + quote(gf.comps[c].name) +
                     " is grid based; expected node or element based"};
      Result<std::vector<double>> p = assembler.component(rec, *g->second.first, gf, c);
      if (!p) return Error{p.error()};
      comps.push_back(&gf.comps[c]);
      params.push_back(std::move(p.value()));
    }
    Result<BernsteinVolume> vol = bernsteinOf(comps, params);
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
    model.elements.push_back(std::move(element));

    for (size_t fi = 0; fi < otherFields.size(); ++fi) {
      Field& field = fields[fi];
      field.bernstein.emplace_back();
      field.grid.emplace_back();
      const auto it = defs.find(field.name);
      if (it == defs.end()) continue;
      const ElementFieldTemplate& ft = *it->second.second;
      const ElementDefinition& d = *it->second.first;
      const std::string fwhere = ft.where + ": field " + quote(ft.info.name);
      bool grid = false, nonGrid = false;
      for (const ComponentTemplate& c : ft.comps)
        (c.mapping == Mapping::Grid ? grid : nonGrid) = true;
      if (grid && nonGrid)
        return Error{fwhere + ": mixes grid based and node/element based components"};
      if (ft.info.components > kMaxComponents)
        return Error{fwhere + ": has " + std::to_string(ft.info.components) +
                     " components, at most " + std::to_string(kMaxComponents) + " are supported"};
      fieldUsed[fi] = true;
      if (grid) {
        fieldGrid[fi] = true;
        const std::vector<int>& div = ft.comps[0].grid;
        GridSamples gs;
        for (int a = 0; a < 3; ++a) gs.n[a] = std::max(2, div[a] + 1);
        for (const ComponentTemplate& c : ft.comps)
          if (c.grid != div) return Error{fwhere + ": components have different grids"};
        gs.values.assign(static_cast<size_t>(gs.n[0]) * gs.n[1] * gs.n[2] * ft.info.components,
                         0.0);
        for (int c = 0; c < ft.info.components; ++c)
          for (int k = 0; k < gs.n[2]; ++k)
            for (int j = 0; j < gs.n[1]; ++j)
              for (int i = 0; i < gs.n[0]; ++i) {
                const int si = std::min(i, div[0]), sj = std::min(j, div[1]),
                          sk = std::min(k, div[2]);
                const size_t src = ft.comps[c].valuesOffset +
                                   (static_cast<size_t>(sk) * (div[1] + 1) + sj) * (div[0] + 1) +
                                   si;
                gs.values[((static_cast<size_t>(k) * gs.n[1] + j) * gs.n[0] + i) *
                              ft.info.components +
                          c] = d.values[src];
              }
        field.grid.back() = std::move(gs);
      } else {
        fieldBern[fi] = true;
        std::vector<const ComponentTemplate*> fcomps;
        std::vector<std::vector<double>> fparams;
        for (int c = 0; c < ft.info.components; ++c) {
          Result<std::vector<double>> p = assembler.component(rec, d, ft, c);
          if (!p) return Error{p.error()};
          fcomps.push_back(&ft.comps[c]);
          fparams.push_back(std::move(p.value()));
        }
        Result<BernsteinVolume> fv = bernsteinOf(fcomps, fparams);
        if (!fv) return Error{fv.error()};
        field.bernstein.back() = std::move(fv.value());
      }
    }
  }
  for (size_t fi = 0; fi < fields.size(); ++fi) {
    if (!fieldUsed[fi]) continue;  // declared on nodes or lower-dimensional meshes only
    if (fieldGrid[fi] && fieldBern[fi])
      return Error{endOfInput + ": field " + quote(fields[fi].name) +
                   " is grid based on some elements and node based on others"};
    Field& f = fields[fi];
    if (fieldGrid[fi]) {
      f.representation = FieldRepresentation::Grid;
      f.bernstein.clear();
    } else {
      f.representation = FieldRepresentation::Bernstein;
      f.grid.clear();
    }
    model.fields.push_back(std::move(f));
  }

  // Orientation check (core/model.h minJacobianDeterminant): det J > 0 at every 4³ Gauss point.
  // Inverted, folded and left-handed elements are errors unless the caller allows them.
  if (!options.allowInvertedElements) {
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
  }
  return model;
}

}  // namespace xiray
