// Which of a reward's constants the tuner moves, and over what range.
//
// Consumes: a compiled program's parameter slots (runtime::Param: one per
// numeric literal, with a role), the task and SelectOptions. Produces: the
// TunableParams, each with its box and scale, or an error message.
//
// The default selection is every literal whose role is `weight`. Literals
// the task text fixes are left out: a literal whose absolute value appears as
// a number in the task's prompt text (environment, goals, rules), such as
// the height band 0.8 and 3.0 of quadcopter/hovering, is a constant of the
// task, not a knob. The rule is only that textual match, so a weight that
// happens to equal a number in the prompt (a 1.0 when the prompt says "(0, 0,
// 1)") is left out too; name it in `explicit_params` to tune it anyway, since
// an explicit list is taken as given.
//
// Ranges: a non-zero value w gets [w / factor, w * factor] on a log scale
// with the sign of w kept (a weight never changes sign); a zero gets the
// absolute range [-zero_range, zero_range] on a linear scale.
#pragma once

#include <string>
#include <vector>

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
  int line = 0, column = 0;
  double original = 0;
  double lower = 0, upper = 0;  // the box, in the value's own units (lower < upper)
  Scale scale = Scale::kLog;
};

struct SelectOptions {
  std::vector<std::string> roles = {"weight"};  // roles selected by default
  // Explicit parameters: a name ("angular_penalty"), a position ("21:22") or
  // a full slot name ("weight@21:22"). When non-empty, replaces the roles
  // and the prompt rule.
  std::vector<std::string> explicit_params;
  bool exclude_prompt_constants = true;  // the rule in the file comment
  double factor = 10.0;                  // log range [w / factor, w * factor]; > 1
  double zero_range = 1.0;               // linear range for zeros; > 0

  std::string Validate() const;
};

// Every number written in the task's prompt parts, as absolute values.
std::vector<double> PromptNumbers(const tasks::PromptParts& prompt);

// The box and scale for a value v0 under options (see the file comment).
TunableParam MakeBounds(double v0, const SelectOptions& options);

// Selects parameters. Returns an error message (unknown or ambiguous
// explicit parameter, invalid options, nothing selected), empty on success.
std::string SelectParams(const std::vector<runtime::Param>& params, const tasks::TaskSpec& task,
                         const SelectOptions& options, std::vector<TunableParam>* out);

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
