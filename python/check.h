// Diagnostics as Python objects: rewardc.Diagnostic.
//
// Consumes: a SourceFile and the compiler's diagnostics. Produces: one
// value per diagnostic holding what `rewardc check --format json` prints
// for it (the same renderer, compiler/render.h) and its compiler-style text.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/diagnostics.h"
#include "compiler/source.h"

namespace rewardc::python {

struct PyLabel {
  std::string message;
  int line = 0, column = 0, end_line = 0, end_column = 0;
};

struct PyDiagnostic {
  std::string file;
  std::string severity;  // "error" | "warning" | "note"
  std::string code;      // "E0101"
  std::string message;
  int line = 0, column = 0, end_line = 0, end_column = 0;  // 1-based, columns in code points
  std::vector<PyLabel> labels;
  std::vector<std::string> notes;  // "help: ..." lines first, as in the JSON
  std::string text;                // the compiler-style text (no trailing newline)
  nlohmann::json json;             // the JSON object `rewardc check --format json` prints
};

std::vector<PyDiagnostic> ToPyDiagnostics(const compiler::SourceFile& source,
                                          const std::vector<compiler::Diagnostic>& diags);

}  // namespace rewardc::python
