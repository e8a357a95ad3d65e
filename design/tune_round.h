// Tuning a compiled reward with design/assess.h as the objective: what
// `rewardc tune` runs, and what `rewardc design --tune` runs on each round.
//
// Consumes: a task, a compiled program with its source, TuneConfig, the
// assessment settings and an env factory. Produces: a tuner::TuneSummary and,
// in a folder, tuned.py (the source with the changed literals rewritten),
// tuned-constants.toml (the tuned task constants, when there are any: the
// task file is never rewritten), tune.json and history.csv; and the paragraph the model is shown
// about it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/status.h"
#include "compiler/source.h"
#include "design/assess.h"
#include "dist/dist.h"
#include "runtime/program.h"
#include "tasks/task_spec.h"
#include "tuner/params.h"
#include "tuner/tune.h"

namespace rewardc::design {

// How a reward is tuned; in DesignConfig as `tune` (session.json's "tune").
struct TuneConfig {
  bool enabled = false;              // design loop only: tune each round's reward
  std::string schedule = "halving";  // halving | full (tuner/tune.h)
  std::string algorithm = "bobyqa";  // the full schedule's: bobyqa | sbplx | cobyla | crs2 | esch
  int budget = 15;                   // full trainings' worth of env steps for the search
  double time_budget = 0.0;          // seconds for the search; 0: no limit
  int64_t steps = 0;                 // env steps of a full training (0: the assessment's)
  int trials = 0;                    // trials per evaluation (0: the assessment's eval_trials)
  double range = 100.0;              // a weight w is searched in [w / range, w * range]
  std::vector<std::string> params;   // explicit parameters (name or line:col); empty: the weights
  std::vector<std::string> roles = {"weight"};
  int starts = 1;  // the full schedule's NLopt multi-starts (tuner::TuneOptions::starts)
  // not in ToJson: set by the command that runs the tuning
  int train_seeds = 1;   // training seeds per point (tuner::TuneOptions::seeds_per_point)
  std::string task_ref;  // the task as work items name it (id or .toml path); empty: its id
  // the constants overlay's text (tasks::ApplyConstantOverlay) already applied
  // to the task given; work items carry it so that other ranks apply it too
  std::string constants;

  nlohmann::json ToJson() const;
  // Reads what ToJson wrote (missing keys keep their defaults).
  static TuneConfig FromJson(const nlohmann::json& j);
};

// One progress line per evaluation; may be empty.
using TuneLogFn = std::function<void(const std::string& line)>;

// Runs a batch of the search's work items and returns one result per item,
// in order; run_here runs an item on this rank (with the program given).
// The default is dist::Map. design/ swaps it to put several tunings' items
// into one batch (the round's candidates tuned together).
using TuneItemMap = std::function<std::vector<base::Expected<nlohmann::json>>(
    const std::vector<nlohmann::json>& items, const dist::Runner& run_here)>;

// One evaluation: set the program's parameters (params[i].index to
// values[i]), train with options (its seeds and steps), evaluate. Non-finite
// rewards (counted by the program under NonFinitePolicy::kFail, or by the
// trainer) fail the evaluation. Leaves the parameters set.
tuner::Outcome EvaluateTunePoint(const tasks::TaskSpec& task, runtime::Program& program,
                                 const std::vector<int>& params, const std::vector<double>& values,
                                 const AssessOptions& options, const EnvFactory& make_env);

// The objective: EvaluateTunePoint with AssessOptions (steps and seeds from
// the call). The program must outlive the objective.
tuner::Objective MakeTuneObjective(const tasks::TaskSpec& task, runtime::Program& program,
                                   const std::vector<tuner::TunableParam>& params,
                                   const AssessOptions& assess, const EnvFactory& make_env,
                                   const TuneLogFn& log = {});

struct TuneRun {
  std::string error;  // options or selection; empty when the search ran
  std::vector<tuner::TunableParam> params;
  std::vector<tuner::FixedLiteral> fixed;  // the literals left as written, with the reasons
  std::string plan;            // what is tuned and kept, and the search's schedule (text)
  tuner::TuneOptions options;  // the search's settings
  AssessOptions assess;        // the assessment of a full training
  tuner::TuneSummary summary;
  std::string tuned_text;  // the source with the tuned literals
  // the tuned task constants as a constants overlay (tasks::FormatConstantOverlay)
  // holding every task constant the reward reads; empty when none was tuned
  std::string tuned_constants;
  nlohmann::json json;  // what tune.json holds
};

// The task's success formulas' bounds, for tuner::SelectOptions::formula_bounds.
std::vector<tuner::GoalBound> SuccessFormulaBounds(const tasks::TaskSpec& task);

// Selects the parameters and sets up the search without training anything
// (run->params, fixed, plan, options, assess; run->error when nothing can be
// tuned): what `rewardc tune --dry-run` shows.
void PlanTuning(const tasks::TaskSpec& task, const runtime::Program& program,
                const TuneConfig& config, const AssessOptions& assess, TuneRun* run);

// PlanTuning, then announce(run.plan) before the first training, the search,
// and the source rewritten with the tuned values. The program's parameters
// are reset afterwards. The search's evaluations are work items
// (design/work.h, kind "tune_point"): each batch tuner::TuneBatch forms runs
// on the ranks of mpirun at once (rank 0 with the program given, the others
// compiling source.text()), one after another here otherwise; the results
// do not depend on which. map, when set, runs the batches instead of
// dist::Map.
TuneRun TuneProgram(const tasks::TaskSpec& task, runtime::Program& program,
                    const compiler::SourceFile& source, const TuneConfig& config,
                    const AssessOptions& assess, const EnvFactory& make_env,
                    const TuneLogFn& log = {}, const TuneLogFn& announce = {},
                    const TuneItemMap& map = {});

// The name of the constants overlay WriteTuneRun writes beside tuned.py.
inline constexpr const char* kTunedConstantsFile = "tuned-constants.toml";

// Writes tuned.py, tuned-constants.toml (when run.tuned_constants is not
// empty), tune.json and history.csv into folder (atomically).
base::Status WriteTuneRun(const TuneRun& run, const std::string& folder);

// The paragraph for the model: what the tuner tuned and what it left (one
// line), which constants it changed and what that did on held-out seeds,
// from a tune.json.
std::string TuneFeedback(const nlohmann::json& tune_json);

// The one line of that paragraph that says what was tuned and what was kept,
// from tune.json's "parameters" and "fixed"; empty when it has neither.
std::string SelectionLine(const nlohmann::json& tune_json);

}  // namespace rewardc::design
