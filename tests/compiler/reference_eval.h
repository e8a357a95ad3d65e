// A reference evaluator for checked rewards: an interpreter over the AST that
// computes one environment's reward straight from the tree, for differential
// testing of the compiler (tests/compiler/reference_test.cc, fuzz/).
//
// Consumes: a FrontEnd without errors (the checked AST and its CheckResult),
// the task, and one env's observable values. Produces: the total and the
// component values the compiled runtime::Program must also produce.
//
// It shares nothing with lowering (compiler/lower.cc) or the runtime's scalar
// rules (runtime/scalar_ops.h): values are small arrays (numbers, vectors and
// one env's row-major matrices, indexed and reduced along an axis the way
// numpy treats a (rows, cols) array and torch the batched tensor), statements run the
// way Python runs them (only the branch taken, early returns leave at once,
// loops really loop, helpers are called), and the numeric rules are written
// out again here from numpy's definitions (float64; // and % as numpy's
// divmod; minimum/maximum/clip propagate NaN, Python's min/max do not; sums
// in numpy's pairwise order, Python's sum() left to right). What it takes
// from the checker is only what the checker decides: which builtin or
// helper a call names, which literal is an int, and which terms of the
// returned sum are the components (CheckResult::components).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "compiler/frontend.h"
#include "runtime/obs_layout.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"

namespace rewardc::compiler::testing {

struct RefComponent {
  std::string name;
  double value = 0;
  bool known = true;  // false: the term was never evaluated (no value to compare)
};

struct RefResult {
  enum Status {
    kOk,
    kUnsupported,   // a construct this evaluator does not model (nothing to compare)
    kPythonRaises,  // Python itself would raise here (e.g. a helper's None used as a number)
  } status = kOk;
  std::string error;  // why, when not kOk
  double total = 0;
  // The values the program's components must have: from the returned dict,
  // or the terms of the returned sum; empty when the program has none.
  std::vector<RefComponent> components;
  bool from_dict = false;  // the components came from a returned dict
  bool ok() const { return status == kOk; }
};

// tanh: the program computes rewardc's own (runtime::ops::Tanh, within 2 ulp
// of the exact value), this evaluator libm's (glibc documents 2 ulp), so the
// two may differ by kTanhUlps. tanh_ulps moves each of the reference's tanh
// results that many doubles down (< 0) or up (> 0), kept within [-1, 1]:
// DiffWithReference brackets a disagreeing env of a reward that calls tanh
// between the runs with -kTanhUlps and +kTanhUlps, and, when an op after
// the tanh is not monotone (`%`, floor, a comparison) so that no bracket
// holds, accepts it when it equals a run with rewardc's own tanh
// (rewardc_tanh): that run still checks the lowering of everything else.
constexpr int kTanhUlps = 4;
struct ReferenceOptions {
  int tanh_ulps = 0;
  bool rewardc_tanh = false;
};

// Evaluates fe's reward for one env. obs[f] holds the values of the task's
// observable f (task order; 1 value for a scalar).
RefResult ReferenceEvaluate(const FrontEnd& fe, const tasks::TaskSpec& task,
                            const std::vector<std::vector<double>>& obs,
                            const ReferenceOptions& options = {});

// The agreement rule: equal within 1e-12 relative, or both NaN, or the same
// infinity (+0 and -0 are equal).
bool SameValue(double want, double got, double rel_tol = 1e-12);

// One env's outputs of the compiled program, to compare with a RefResult.
struct ProgramOutputs {
  double total = 0;
  std::vector<std::string> component_names;
  std::vector<double> components;  // one per name
};

// Describes every disagreement between the reference and the program for
// one env (missing or extra components included); empty when they agree.
// by_position: match components by position instead of by name (a printed
// and recompiled program names term components by their printed text).
std::string CompareOutputs(const RefResult& want, const ProgramOutputs& got,
                           bool by_position = false);
// The same, also accepting a value that equals low's or high's (the
// reference run with tanh moved down and up; see kTanhUlps) or lies between.
std::string CompareOutputs(const RefResult& want, const ProgramOutputs& got, bool by_position,
                           const RefResult* low, const RefResult* high);

// Edge-value observations: env 0 all zeros, 1 negatives, 2 huge (1e200),
// 3 tiny (1e-160), 4 ones; then (with nan_and_inf) a row of NaN and a row of
// +-inf; the rest mix ordinary values with 0, -0, +-1, 1e8, 1e308, denormals
// and, with nan_and_inf, an occasional NaN or inf. Quaternions are unit
// vectors on most rows.
void FillEdgeObs(const tasks::TaskSpec& task, runtime::ObsBatch& obs, uint64_t seed,
                 bool nan_and_inf = true);

// Runs `program` (non-finite values kept) and the reference on every env of
// obs; the summary counts what was compared and describes disagreements.
struct DiffSummary {
  int envs = 0;         // envs compared
  int values = 0;       // numbers compared
  int unsupported = 0;  // envs the reference could not evaluate
  int python_raises = 0;
  int within_tanh_bounds = 0;  // envs that agree only within the tanh bounds (or with
                               // rewardc's tanh, see kTanhUlps)
  std::string first_skip_reason;
  std::string mismatches;  // one block per disagreeing env (empty: agreement)
  bool agree() const { return mismatches.empty(); }
};
DiffSummary DiffWithReference(const FrontEnd& fe, const tasks::TaskSpec& task,
                              runtime::Program& program, const runtime::ObsBatch& obs,
                              bool components_by_position = false);

}  // namespace rewardc::compiler::testing
