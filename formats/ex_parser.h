#pragma once
/// EX reader: the parser of one file. It walks the file's keywords (docs/ex-format.md §3):
/// `EX Version:`, `Region:`, `Group name:`, the `!#nodeset` and `!#mesh` directives, node and
/// element templates, `Shape.`, the `#Fields=` headers, and the `Node:` and `Element:` records
/// with their values, node lists and scale factors, and adds what it reads to an ExData shared
/// by all files of the model. Nothing is assembled here: elements may come before their nodes.
///
/// Neighbours: formats/ex_headers.h parses the `#Fields=` headers; formats/ex_tokenizer.h reads
/// the lines and numbers; formats/ex_records.h holds what is read; formats/ex_reader.cpp runs
/// one ExParser per file, then formats/ex_assembler.h builds the Model.

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "core/result.h"
#include "formats/ex_records.h"
#include "formats/ex_tokenizer.h"

namespace xiray::ex {

class ExParser {
 public:
  /// `defaultNodeset` is "nodes", or "datapoints" for .exdata files. `text` must outlive the
  /// parser.
  ExParser(std::string fileName, const std::string& text, ExData& data,
           std::string defaultNodeset);

  /// Parses the whole file into the ExData.
  Status run();
  std::size_t lineCount() const { return in_.lineCount(); }

 private:
  /// One step of run() at a non-empty line; each consumes at least that line.
  std::optional<Error> parseLine(std::string_view l);
  std::optional<Error> parseVersion(std::string_view l);
  void beginRegion(std::string_view l);
  std::optional<Error> beginMesh(std::string_view l);
  std::optional<Error> defineNodeTemplate(std::string_view l);
  std::optional<Error> useNodeTemplate(std::string_view l);
  std::optional<Error> defineElementTemplate(std::string_view l);
  std::optional<Error> useElementTemplate(std::string_view l);
  std::optional<Error> parseShape(std::string_view l);
  /// A `#Fields=` (or `#Scale factor sets=`, `#Nodes=`) header: of nodes or of elements.
  std::optional<Error> parseFieldHeader(std::string_view l);
  /// Skips a `Node group:` / `Element group:` line and the identifier lines after it.
  void skipGroupList();

  /// A `Node:` record and its values.
  std::optional<Error> parseNode();
  /// Reads past a node's string, url and element_xi values (not stored).
  std::optional<Error> skipNonRealValues(const NodeField& field, long node);
  /// An `Element:` record: its `Nodes:`, `Scale factors:` and `Values:` lists.
  std::optional<Error> parseElement();
  std::optional<Error> parseElementLists(const ElementHeader& h, const std::string& name,
                                         ElementDefinition& def);

  ExLineReader in_;
  ExData& data_;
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

}  // namespace xiray::ex
