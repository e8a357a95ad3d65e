// Rendering an EvalReport: JSON for tools, and the feedback text that the
// self-refinement loop shows the LLM.
//
// Consumes: an EvalReport, the TaskSpec it was evaluated on and, optionally,
// the TrainSummary of the run that produced the policy. Produces: JSON and
// plain text.
//
// Feedback order (the paper's, Sec. "Self-Refinement Loop" and Appendix
// "Feedback Prompt Template"): the verdict first; the training summary
// (convergence and its step, average episode length, average episode reward)
// when one is given, then the reward reflection when the summary has
// checkpoints (below); one line per objective metric, labelled with the task's
// metric text; each goal's success rate over the n trials. Then what the STL
// monitors add beyond the paper: each goal's robustness (mean and worst),
// when the worst violation happened, and how often each goal was the first
// to fail. Last, the request to redesign the reward function.
//
// Reward reflection (after Eureka, Ma et al. 2023): a table with one column
// per checkpoint of the training (rl::SelectCheckpoints) and one row for the
// quick evaluations' success rate and trial length, one for the training's
// episode length, and one per reward component (its mean per episode), with
// the component's final mean per episode (the summary's window) and its share
// of the components' summed magnitudes. Then plain-words notes on a component
// that never changed over the checkpoints (equal values within 1e-9 of its
// magnitude, or zero throughout) and on one whose final magnitude is more
// than kDominanceRatio times the next largest.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/evaluate.h"
#include "rl/train_report.h"
#include "tasks/task_spec.h"

namespace rewardc::eval {

// {"task", "trials", "seed", "num_envs", "success_rate", "good_threshold",
//  "verdict", "mean_episode_steps", "terminated_share", "nonfinite_signals",
//  "goals": [{"name", "success_rate", "robustness_mean", "robustness_min",
//             "worst_trial", "worst_trial_time", "violated_trials",
//             "violation_time_mean", "first_failure_share"}],
//  "metrics": {name: value}, "metric_details": [{"name", "aggregate", "value",
//  "nonfinite"}]} and, with include_trials, "trial_results": one object per
// trial. Non-finite numbers become null (JSON has no infinity).
nlohmann::json ToJson(const EvalReport& report, bool include_trials = false);

// The feedback text; training may be null. Numbers are printed with a few
// significant digits, rates as percentages.
std::string RenderFeedback(const EvalReport& report, const tasks::TaskSpec& task,
                           const rl::TrainSummary* training = nullptr);

// "mean", "max" or "min".
std::string AggregateName(tasks::MetricAggregate aggregate);

// A term this many times larger than any other is said to dominate.
inline constexpr double kDominanceRatio = 10.0;

// The reward reflection paragraph alone (empty without checkpoints).
std::string RenderRewardReflection(const rl::TrainSummary& training);
// Its notes in plain words, one sentence each (without "Note: "); written
// into summary.json as "reward_notes" for the HTML report.
std::vector<std::string> RewardNotes(const rl::TrainSummary& training);

// Every trial's outcome and the kept traces, for plots (trials.json):
// {"task", "control_dt", "trials", "success_rate",
//  "goals": [{"name", "signals": [{"text", "quantity", "unit", "bound", "kind"}]}],
//  "outcomes": [{"trial", "success", "terminated", "steps", "robustness": [per goal]}],
//  "observables": [{"name", "dim"}],
//  "traces": [{"trial", "success", "terminated", "steps",
//              "signals": [[value per sample] per signal, goal after goal],
//              "observables": [[[value per sample] per component] per observable]}]}
// Every goal lists one entry per signal. A signal with a bound is written as
// its quantity's value (the bound added back), others as the margin (text
// and quantity empty when the goal came without descriptions); values are
// rounded to 5 significant digits, non-finite ones written as null. kind is
// "upper", "lower" or "none".
nlohmann::json TrialsToJson(const EvalReport& report);

}  // namespace rewardc::eval
