// Rendering diagnostics: compiler-style text or JSON.
//
// Consumes: diagnostics and their SourceFile. Produces: text for a terminal
// (file:line:col: severity[CODE]: message, the source line, an underline,
// help / note lines) or a JSON document. Never decides what is reported.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/diagnostics.h"
#include "compiler/source.h"

namespace rewardc::compiler {

struct RenderOptions {
  bool color = false;  // ANSI colours (for terminals)
};

std::string RenderText(const SourceFile& src, const std::vector<Diagnostic>& diags,
                       const RenderOptions& options = {});
// "2 errors, 1 warning" (empty when there are none)
std::string Summary(int errors, int warnings);
// {"file", "diagnostics": [...], "errors", "warnings"}
nlohmann::json RenderJson(const SourceFile& src, const std::vector<Diagnostic>& diags);
const char* SeverityName(Severity s);

}  // namespace rewardc::compiler
