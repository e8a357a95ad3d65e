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
// when one is given; one line per objective metric, labelled with the task's
// metric text; each goal's success rate over the n trials. Then what the STL
// monitors add beyond the paper: each goal's robustness (mean and worst),
// when the worst violation happened, and how often each goal was the first
// to fail. Last, the request to redesign the reward function.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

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

}  // namespace rewardc::eval
