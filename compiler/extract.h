// Finding the reward code in an LLM answer.
//
// Consumes: a SourceFile whose text may be a whole chat answer (markdown
// prose with fenced code blocks). Produces: the code to parse, as a mask of
// the same text (prose blanked, so positions still point into the answer),
// or a diagnostic when there is no code block or several candidates.
#pragma once

#include "compiler/diagnostics.h"
#include "compiler/source.h"

namespace rewardc::compiler {

// Returns false (with a diagnostic) when no single reward block can be chosen.
// Plain source text (no fences) is left as it is.
bool ExtractCode(SourceFile& source, DiagnosticSink& sink);

}  // namespace rewardc::compiler
