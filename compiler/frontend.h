// The front end as one call: text -> extracted code -> AST -> checked AST.
//
// Consumes: a file name, its text and a task. Produces: everything later
// stages need (the SourceFile, the annotated Module, the CheckResult) and
// every diagnostic, sorted by position.
#pragma once

#include <memory>
#include <string>

#include "compiler/ast.h"
#include "compiler/check.h"
#include "compiler/diagnostics.h"
#include "compiler/source.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler {

struct FrontEnd {
  std::unique_ptr<SourceFile> source;
  Module module;
  CheckResult check;
  DiagnosticSink sink;
  bool ok() const { return !sink.has_errors(); }
};

// Runs on a thread with a large stack, so deeply nested input (within the
// limits of grammar/token_source.h) cannot overflow the caller's stack.
FrontEnd RunFrontEnd(std::string name, std::string text, const tasks::TaskSpec& task,
                     const CheckOptions& options = {});

// Parse only (for `rewardc fmt`): no task needed.
FrontEnd ParseOnly(std::string name, std::string text);

}  // namespace rewardc::compiler
