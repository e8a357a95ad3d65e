// Compiling a task's success specification and metrics.
//
// Consumes: a TaskSpec (its [[success.goals]] STL formulas and [[metrics]]
// expressions, as text) and the observation layout. Produces: for each goal
// an STL formula (runtime/stl.h) whose predicates read batched signal
// programs, and for each metric a batched program; or diagnostics that point
// into the formula text.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/diagnostics.h"
#include "compiler/source.h"
#include "runtime/obs_layout.h"
#include "runtime/program.h"
#include "runtime/stl.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler {

// What one predicate compares, for traces and plots: `quantity <= bound`
// (upper) or `quantity >= bound` (lower) when one side is a constant.
struct PredicateInfo {
  std::string text{};      // the comparison's source text
  std::string quantity{};  // the side that is not constant; empty when neither is
  bool upper = false;      // the quantity must stay at or below the bound
  double bound = 0.0;
};

struct CompiledGoal {
  std::string name;
  runtime::StlFormula formula;
  std::vector<std::shared_ptr<runtime::Program>> signals;  // predicate p reads signals[p]
  std::vector<PredicateInfo> predicates;                   // one per signal
};

struct CompiledMetric {
  std::string name;
  std::shared_ptr<runtime::Program> value;
  tasks::MetricAggregate aggregate = tasks::MetricAggregate::kMean;
};

struct CompiledSpec {
  std::vector<CompiledGoal> goals;
  std::vector<CompiledMetric> metrics;
  std::string errors;  // rendered diagnostics (empty when everything compiled)
  bool ok() const { return errors.empty(); }
};

CompiledSpec CompileSpec(const tasks::TaskSpec& task, const runtime::ObsLayout& layout);

// One STL formula text: checks it (diagnostics into sink) and, when it is
// valid, fills *goal. For tests and `rewardc check --stl`.
bool CompileStl(const SourceFile& source, const tasks::TaskSpec& task,
                const runtime::ObsLayout& layout, DiagnosticSink& sink, CompiledGoal* goal);

}  // namespace rewardc::compiler
