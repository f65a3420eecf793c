#pragma once
/// EX reader: the field headers. A `#Fields=N` block declares the fields of the nodes or
/// elements that follow it (docs/ex-format.md §4–§7): each field's declaration line, then per
/// component either its node value labels and versions (node headers) or its basis, modify
/// function and mapping — the per-function node value maps and scale factor indices, a grid or
/// element based values (element headers). Every field is registered in ExData::fieldOrder
/// on its first declaration; a later one with another component count is an error.
///
/// Neighbours: formats/ex_parser.h calls these at `#Fields=` and at the `Define ... template:`
/// keywords; they read through formats/ex_tokenizer.h and fill the structures of
/// formats/ex_records.h.

#include <memory>

#include "core/result.h"
#include "formats/ex_records.h"
#include "formats/ex_tokenizer.h"

namespace xiray::ex {

/// Parses a node field header from its `#Fields=` line to the line after its last component.
Result<std::shared_ptr<const NodeHeader>> parseNodeHeader(ExLineReader& in, ExData& data);

/// Parses an element header of a shape of `dimension` from its first line (`#Scale factor
/// sets=`, `#Nodes=` or `#Fields=`) to the line after its last component. `version` is the
/// file's EX Version (1 for the legacy dialect).
Result<std::shared_ptr<const ElementHeader>> parseElementHeader(ExLineReader& in, ExData& data,
                                                                int dimension, int version);

}  // namespace xiray::ex
