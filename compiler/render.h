// Rendering diagnostics: compiler-style text, JSON or SARIF.
//
// Consumes: diagnostics and their SourceFile. Produces: text for a terminal
// (file:line:col: severity[CODE]: message, the source line, an underline,
// help / note lines), a JSON document, or a SARIF 2.1.0 log (the format
// code-scanning tools read). Never decides what is reported.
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

// One checked file, for a SARIF log.
struct SarifFile {
  const SourceFile* source;
  const std::vector<Diagnostic>* diagnostics;
};
// A SARIF 2.1.0 log with one run of the tool `rewardc` (version `version`):
// every diagnostic code as a rule, one result per diagnostic, labels as
// related locations, columns counted in Unicode code points.
nlohmann::json RenderSarif(const std::vector<SarifFile>& files, const std::string& version);
// A file path as a SARIF artifact URI: relative paths stay relative (percent-
// encoded), absolute ones become file:// URIs.
std::string SarifUri(const std::string& path);

}  // namespace rewardc::compiler
