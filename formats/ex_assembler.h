#pragma once
/// EX reader: the assembler. Turns the records of all files of a model (ExData) into a Model:
/// per element and field component, the parameters from the node values its maps name (times
/// the scale factors, summed over the terms, the right label and version) or from the
/// element's own values, θ-wrapped where the component has a modify function; then the
/// parameters to Bernstein form (core/basis_conversion.h), components raised to a common
/// degree; the geometry field's coordinate system; the other fields as Bernstein or grid
/// fields; and the orientation check (det J > 0).
///
/// Neighbours: formats/ex_reader.cpp calls it after formats/ex_parser.h has read every file;
/// formats/ex_theta.h wraps the angles; formats/ex_basis.h knows the bases.

#include <string>

#include "core/model.h"
#include "core/result.h"
#include "formats/ex_reader.h"
#include "formats/ex_records.h"

namespace xiray::ex {

/// What the assembler's messages and the Model name the input by.
struct ExInput {
  std::string modelName;   ///< the Model's name (the first file's stem)
  std::string fileList;    ///< the files, comma-separated: the Model's source
  std::string endOfInput;  ///< "FILE:LINE" of the last line read
};

/// The Model of `data`: every 3-D element with the geometry field, and every other field
/// defined on at least one element. Errors name the element's or field's file and line.
Result<Model> assembleExModel(const ExData& data, const ExReadOptions& options,
                              const ExInput& input);

}  // namespace xiray::ex
