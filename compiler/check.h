// Checking: names, types, shapes and lint over the AST, against a task.
//
// Consumes: a parsed Module and the task's declared observables. Produces:
// the AST annotated with types (Expr::type), diagnostics in the sink, and a
// CheckResult describing the reward (its entry function, the observables it
// reads, its components). Lowering may assume a module with no errors.
#pragma once

#include <string>
#include <vector>

#include "compiler/ast.h"
#include "compiler/diagnostics.h"
#include "compiler/source.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler {

// Loops are unrolled; this bounds the unrolled size.
inline constexpr int kMaxLoopIterations = 64;
// Calls between the file's own functions are checked per call site; this
// bounds the depth (recursion is an error long before).
inline constexpr int kMaxCallDepth = 16;
// Loops are unrolled and helpers checked once per call, so nesting
// multiplies the work; this bounds the expressions checked in one file
// after unrolling. The largest reward of the paper's corpus and of the
// golden files checks under 200; two nested loops of 64 with a short body
// (about 25,000) fit, three do not. Checking takes about 1 us an expression.
inline constexpr int kMaxCheckedExpressions = 50000;
// Longest vector or matrix the language builds (np.zeros(n), np.array([...]),
// torch.cat, torch.stack): as many components as an observable may have.
inline constexpr int kMaxVectorLength = tasks::kMaxComponents;

// One additive term of the reward, as found in the returned expression.
struct Component {
  std::string name;      // the variable name, the dict key, or the term's text
  Span span;             // where the term is
  bool negated = false;  // subtracted from the total (or scaled by a negative constant)
};

struct CheckResult {
  const Function* entry = nullptr;       // the reward function
  std::vector<std::string> observables;  // observables it reads, in task order
  std::vector<Component> components;     // named dict entries, or the terms of the sum
  bool returns_components_dict = false;  // `return total, {...}`
  bool torch_style = false;              // names torch or uses batched `x[:, k]` subscripts
};

struct CheckOptions {
  bool warnings = true;  // emit W-codes
};

CheckResult Check(Module& module, const SourceFile& source, const tasks::TaskSpec& task,
                  DiagnosticSink& sink, const CheckOptions& options = {});

// Checks one expression of a task file (a metric, an STL predicate's side):
// observables are free names there, the builtins are those of rewards.
Type CheckExpression(Expr& expr, const SourceFile& source, const tasks::TaskSpec& task,
                     DiagnosticSink& sink);

}  // namespace rewardc::compiler
