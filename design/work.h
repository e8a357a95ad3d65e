// One reward's assessment as a work item (dist/dist.h): what a worker rank
// needs to compile, train and evaluate it, and what it sends back. And one
// tuner evaluation as a work item (kind "tune_point", below).
//
// Consumes: an AssessItem (task id or path, reward text, PPO overrides,
// training seed, thread count, evaluation settings), as JSON on the wire.
// Produces: an AssessOutput (training summary, learning curve, policy bytes;
// the evaluation, its trials and feedback text when asked), as JSON with the
// policy as a binary value; or the item's error (a reward that does not
// compile, bad settings, a training that fails or goes non-finite).
//
// The item holds everything its result depends on, so the result is the
// same on any rank and for any thread count. The task is named by id or
// path: a worker on another machine needs the same task files (the tasks/
// folder of the same rewardc).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/status.h"
#include "design/assess.h"
#include "tuner/tune.h"

namespace rewardc::design {

struct AssessItem {
  std::string task;         // id or .toml path
  std::string reward_name;  // file name the diagnostics show
  std::string reward;       // source text
  AssessOptions options;    // seed, threads, steps, [ppo] overrides, evaluation settings
  bool evaluate = true;     // evaluate the policy after training
};

struct AssessOutput {
  nlohmann::json summary;  // rl::TrainSummary::ToJson()
  int64_t planned_steps = 0;
  std::string curve_csv;
  std::vector<rl::QuickEval> quick_evals;  // the curve's quick evaluations, in step order
  std::vector<uint8_t> policy;             // rl::SerializePolicy
  double train_seconds = 0.0;
  bool evaluated = false;
  nlohmann::json eval;    // eval::ToJson(report)
  nlohmann::json trials;  // eval::TrialsToJson(report)
  std::string feedback;   // eval::RenderFeedback
  double eval_seconds = 0.0;
};

nlohmann::json ToJson(const AssessItem& item);
base::Expected<AssessItem> AssessItemFromJson(const nlohmann::json& j);
nlohmann::json ToJson(const AssessOutput& output);
base::Expected<AssessOutput> AssessOutputFromJson(const nlohmann::json& j);

// Compiles, trains and (when asked) evaluates the item's reward, on task
// when given (the caller's loaded task), else on the task the item names.
base::Expected<AssessOutput> RunAssess(const AssessItem& item, const tasks::TaskSpec* task,
                                       const EnvFactory& make_env);

// One evaluation of the tuner (design/tune_round.h): the reward with the
// parameters params[i] (indices into its Program::params) set to values[i],
// trained and evaluated with options (seeds and steps included). Produces a
// tuner::Outcome.
struct TunePointItem {
  std::string task;
  std::string constants;  // a constants overlay's text to apply to task; may be empty
  std::string reward_name;
  std::string reward;
  std::vector<int> params;
  std::vector<double> values;
  AssessOptions options;
};

nlohmann::json ToJson(const TunePointItem& item);
base::Expected<TunePointItem> TunePointItemFromJson(const nlohmann::json& j);
nlohmann::json ToJson(const tuner::Outcome& outcome);
base::Expected<tuner::Outcome> OutcomeFromJson(const nlohmann::json& j);

// The work-item runner: decodes an item, runs it (on task when given),
// encodes the output. Kinds: "assess" (RunAssess) and "tune_point" (the
// reward compiled once per worker and reused while items name the same
// task and text).
base::Expected<nlohmann::json> RunWorkItem(const nlohmann::json& item, const tasks::TaskSpec* task,
                                           const EnvFactory& make_env);

}  // namespace rewardc::design
