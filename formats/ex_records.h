#pragma once
/// EX reader: the records the parser produces and the assembler consumes. Node field headers
/// (NodeHeader) and element field templates (ElementHeader) as declared by a file's `#Fields=`
/// blocks; each `Node:` and `Element:` record with the header in force; and ExData, everything
/// read from all files of one model, keyed by region. Header-only (plain data).
///
/// Neighbours: formats/ex_headers.h fills NodeHeader and ElementHeader, formats/ex_parser.h
/// fills ExData, formats/ex_assembler.h turns ExData into a Model (formats/ex_theta.h applies
/// a component's Modify). formats/ex_tokenizer.h holds the text helpers they share.

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "formats/ex_basis.h"

namespace xiray::ex {

/// A field declaration ("1) coordinates, coordinate, rectangular cartesian, #Components=3"),
/// shared by node and element headers.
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

// ---------------------------------------------------------------------------------------
// Nodes.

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

// ---------------------------------------------------------------------------------------
// Elements.

/// A component's θ wrap in xi1 (formats/ex_theta.h).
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

// ---------------------------------------------------------------------------------------
// The whole model.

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

}  // namespace xiray::ex
