// The compiler's pipeline in one call: reward text to a runtime program.
//
// Consumes: the reward's name and text and the task. Produces: the front
// end's results (compiler/frontend.h: AST, check, diagnostics), the task's
// observation layout, and the lowered program (compiler/lower.h, which builds
// a value graph, compiler/value_graph.h, and emits it, compiler/emit.h), or
// no program when there are errors. Also the listing of a program and which
// observables it reads.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/frontend.h"
#include "compiler/source.h"
#include "runtime/obs_layout.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler {

// The observation layout of a task: its observables in declaration order,
// then its evaluation-only signals (which only goals and metrics read).
runtime::ObsLayout MakeLayout(const tasks::TaskSpec& task);

// Front end + lowering. program is null when there are errors (then
// front_end.sink holds them).
struct Compiled {
  FrontEnd front_end;
  runtime::ObsLayout layout;
  std::unique_ptr<runtime::Program> program;
};
Compiled Compile(std::string name, std::string text, const tasks::TaskSpec& task);

// The program listing with source positions (`rewardc compile --dump`).
std::string DumpProgram(const runtime::Program& program, const SourceFile& source);

// Which fields of layout the program reads (an op's operand or an output):
// the observables a caller must supply (the others may be left at 0).
std::vector<bool> FieldsRead(const runtime::Program& program, const runtime::ObsLayout& layout);

}  // namespace rewardc::compiler
