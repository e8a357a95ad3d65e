// Which of a reward's constants the tuner moves, over what range, and why
// the others stay as they are.
//
// Consumes: a compiled program's parameter slots (runtime::Param: one per
// numeric literal, with a role and what lowering saw it do), the task and
// SelectOptions. Produces: the TunableParams, each with its box and scale;
// every other literal as a FixedLiteral with the reason it stays; or an
// error message.
//
// The default selection is by role and context, never by value:
//  - a literal whose role is `weight` (a factor or divisor of a term, such as
//    5.0 in `5.0 / (1 + d)`, or a temperature inside exp or tanh) is tuned,
//    whatever its value, even when the prompt happens to mention it;
//  - of several literals that multiply the same product (`0.1 * x / 2.0`),
//    only the first is tuned: scaling one scales them all, and a second
//    search dimension along the same direction only costs evaluations;
//  - a threshold or bound compared with an observable whose value is one of
//    the task's goal bounds (`0.8 <= z <= 3.0` when a goal says "between 0.8
//    and 3.0", or `d < 0.2` when a success formula has `norm(...) <= 0.2` over
//    the same observables; the caller passes the formulas' bounds, compiled)
//    is part of the specification: it stays fixed even when its role is
//    selected, unless it is named in explicit_params;
//  - literals of other roles (offset, threshold, exponent, constant, ...)
//    stay unless their role is added to `roles`.
// An explicit list of parameters replaces all of this and is taken as given.
//
// Ranges: a non-zero value w gets [w / factor, w * factor] on a log scale
// with the sign of w kept (a weight never changes sign); the default factor,
// 100, reaches a weight two orders of magnitude off. A zero gets the absolute
// range [-zero_range, zero_range] on a linear scale.
#pragma once

#include <string>
#include <vector>

#include "base/status.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"

namespace rewardc::tuner {

enum class Scale {
  kLog,     // searched as t = log10(|v| / |v0|), the sign of v0 kept
  kLinear,  // searched as v itself
};

struct TunableParam {
  int index = 0;  // into runtime::Program::params
  std::string name;
  std::string role;
  bool task_constant = false;  // a [constants] value: line, column are the task file's
  int line = 0, column = 0;
  double original = 0;
  double lower = 0, upper = 0;  // the box, in the value's own units (lower < upper)
  Scale scale = Scale::kLog;
};

// Why a literal is not tuned.
enum class FixedReason {
  kNotNamed,     // explicit parameters were given, and this is not one of them
  kRole,         // its role is not among the selected roles
  kGoalBound,    // a threshold or bound that repeats one of the task's goal bounds
  kSameProduct,  // it multiplies the same product as a literal that is tuned
};
// "not_named" | "role" | "goal_bound" | "same_product"
std::string ToString(FixedReason r);

// A literal the selection leaves as it is.
struct FixedLiteral {
  int index = 0;  // into runtime::Program::params
  std::string name;
  std::string role;
  bool task_constant = false;  // a [constants] value: line, column are the task file's
  int line = 0, column = 0;
  double value = 0;
  FixedReason why = FixedReason::kRole;
  std::string
      reason;  // one line for people, e.g. "compared with copter_pos[2]; 0.8 is a bound ..."
};

// A number the task fixes for its goals.
struct GoalBound {
  double value = 0;  // absolute value
  // the observable components the bound is compared with in a success
  // formula; empty for a number of the prompt's goals or rules (prose names
  // no observable)
  std::vector<std::string> observables;
  std::string
      where;  // for the reason: `the success formula of Goal 2: ...` or `the prompt's goal "..."`
};

// One predicate of a success formula, compiled: the signal program (its
// literals are the predicate's constants) and where it comes from.
struct GoalPredicate {
  const runtime::Program* signal = nullptr;
  std::string where;  // "the success formula of Goal 2: always[0, 7](...)"
};

// The bounds of the task's success formulas: each predicate's constants, with
// the observable components its signal reads. The tuner does not compile
// formulas; its caller does (design/: compiler::CompileSpec).
std::vector<GoalBound> FormulaBounds(const std::vector<GoalPredicate>& predicates);

// The numbers of the prompt's goals and rules.
std::vector<GoalBound> PromptBounds(const tasks::PromptParts& prompt);

struct SelectOptions {
  std::vector<std::string> roles = {"weight"};  // roles selected by default
  // Explicit parameters: a name ("angular_penalty", a task constant's
  // "rew_scales.lin_vel"), a position in the reward ("21:22") or a full slot
  // name ("weight@21:22"). When non-empty, replaces the roles
  // and the rules of the file comment.
  std::vector<std::string> explicit_params;
  bool fix_goal_bounds = true;  // goal-bound thresholds stay fixed (file comment)
  // the success formulas' bounds (FormulaBounds); the prompt's are added to
  // them. Empty: the prompt's alone.
  std::vector<GoalBound> formula_bounds;
  bool one_per_product = true;  // one tuned literal per product (file comment)
  double factor = 100.0;        // log range [w / factor, w * factor]; > 1
  double zero_range = 1.0;      // linear range for zeros; > 0

  base::Status Validate() const;
};

// Every number written in the task's prompt parts, as absolute values.
std::vector<double> PromptNumbers(const tasks::PromptParts& prompt);

// The box and scale for a value v0 under options (see the file comment).
TunableParam MakeBounds(double v0, const SelectOptions& options);

// Selects parameters; when fixed is given, it receives every other literal
// with its reason, in source order. Fails on an unknown or ambiguous explicit
// parameter, invalid options, or nothing selected.
base::Status SelectParams(const std::vector<runtime::Param>& params, const tasks::TaskSpec& task,
                          const SelectOptions& options, std::vector<TunableParam>* out,
                          std::vector<FixedLiteral>* fixed = nullptr);

// The selection as a terminal table: what is tuned (name, position, role,
// value, range) and what stays (value, position, role, reason).
std::string SelectionReport(const std::vector<TunableParam>& tuned,
                            const std::vector<FixedLiteral>& fixed);

// Where a parameter is written, for people: "12:5" in the reward, "task
// 12:5" for a task constant (the task file's line and column).
std::string Where(bool task_constant, int line, int column);

// The search coordinate of a value and back. ToValue rounds to 4 significant
// digits, so what is evaluated is exactly what tuned.py will say.
double ToSearch(const TunableParam& p, double value);
double ToValue(const TunableParam& p, double t);
// The box in search coordinates.
double SearchLower(const TunableParam& p);
double SearchUpper(const TunableParam& p);

// v rounded to `digits` significant digits.
double RoundSignificant(double v, int digits);

}  // namespace rewardc::tuner
