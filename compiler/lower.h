// Lowering: a checked AST to a batched runtime program.
//
// Consumes: a Module without errors (compiler/check.h), its CheckResult, the
// SourceFile and the task. Produces: a runtime::Program that evaluates the
// reward for a batch of envs (structure-of-arrays observables), with one
// parameter slot per numeric literal and one output per component.
//
// Vectors are scalarised; `if` and conditional expressions become masked
// selects (both sides are computed, one is kept, so a division by zero on the
// side not taken cannot change the result); loops are unrolled; helper
// functions are inlined. Common subexpressions are shared, constants folded,
// values that depend only on parameters hoisted out of the per-env loop, and
// everything the outputs do not need is dropped.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/ast.h"
#include "compiler/check.h"
#include "compiler/source.h"
#include "runtime/obs_layout.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler {

// Lowers a checked module. The layout must be MakeLayout(task)
// (compiler/compile.h), or one with the same fields in the same order.
std::unique_ptr<runtime::Program> Lower(const Module& module, const CheckResult& check,
                                        const SourceFile& source, const tasks::TaskSpec& task,
                                        const runtime::ObsLayout& layout);

// A program computing `plus - minus` (or `plus` when minus is null) for each
// env, from checked task-file expressions over the observables. STL
// predicates become signals this way: `d <= 0.2` is the signal `0.2 - d`.
std::unique_ptr<runtime::Program> LowerDifference(const Expr& plus, const Expr* minus,
                                                  const SourceFile& source,
                                                  const tasks::TaskSpec& task,
                                                  const runtime::ObsLayout& layout);

}  // namespace rewardc::compiler
