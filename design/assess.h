// Assessing one reward: PPO training, then the evaluation of the policy.
//
// Consumes: a task, a compiled reward (any runtime::RewardFunction), an env
// factory and the settings below. Produces: the trained policy, its training
// summary and learning curve; then an EvalReport over the task's STL goals
// and metrics. The same steps as `rewardc train` and `rewardc eval`: PPO uses
// the task's [ppo] settings (with an optional step override), the evaluation
// runs `trials` seeded trials. Errors (settings, envs, specs) come back as
// base::Expected errors.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "base/status.h"
#include "eval/evaluate.h"
#include "rl/policy.h"
#include "rl/ppo.h"
#include "rl/train_report.h"
#include "runtime/reward.h"
#include "sim/vec_env.h"
#include "tasks/task_spec.h"

namespace rewardc::design {

// Makes num_envs envs of the task's robot, stepped by `threads` threads, or
// says why it cannot. The CLI passes sim::MakeTaskEnv; design/ does not know
// which robots have simulators.
using EnvFactory = std::function<base::Expected<std::unique_ptr<sim::VecEnv>>(
    const tasks::TaskSpec& task, int num_envs, int threads)>;

// Quick evaluations during a training: `trials` trials of the current
// policy's deterministic actions every `every` PPO iterations (0: about ten
// over the run) and after the last one, on an env of their own with a fixed
// seed apart from the final evaluation's. They read the policy only, so the
// training is the same with or without them. Their success rates and trial
// lengths go into the curve (rl::LearningCurve::quick_evals) and the
// summary's checkpoints.
struct QuickEvalOptions {
  int trials = 20;  // 0: no quick evaluations
  int every = 0;
  uint64_t seed = 1'000'003;
};

struct AssessOptions {
  int64_t steps = 0;        // env steps to train (0: the task's [ppo] total_steps)
  uint64_t train_seed = 1;  // the same for every reward, so rewards are compared fairly
  int threads = 2;          // simulation and gradient threads (results do not depend on it)
  int eval_trials = 100;    // the paper's n_t
  uint64_t eval_seed = 0;   // base seed of the evaluation's initial states
  bool native = false;      // rewards through native kernels (runtime/native.h); same results
  QuickEvalOptions quick;   // during training
  std::vector<std::string> ppo_set;  // key=value overrides of the task's [ppo] (rl::SetPpoField)
  int trace_trials = 6;              // trials whose traces the evaluation keeps (trials.json)
};

struct Training {
  rl::Policy policy;
  rl::TrainSummary summary;  // with checkpoints at the quick evaluations
  std::string curve_csv;     // rl::LearningCurve::ToCsv(), with the quick evaluations
  std::vector<rl::QuickEval> quick_evals;
  int64_t planned_steps = 0;
};

// Runs the quick evaluations of one training from its progress callback.
class QuickEvaluator {
 public:
  // An evaluator for a training of `iterations` PPO iterations, or an error
  // when the env or the task's goals cannot be made.
  static base::Expected<std::unique_ptr<QuickEvaluator>> Make(const tasks::TaskSpec& task,
                                                              const EnvFactory& make_env,
                                                              const QuickEvalOptions& options,
                                                              int iterations);
  // Evaluates the progress's policy when one is due.
  void OnProgress(const rl::TrainProgress& progress);
  const std::vector<rl::QuickEval>& results() const { return results_; }
  // The latest success rate, NaN before the first evaluation.
  double latest_success_rate() const;

 private:
  QuickEvaluator() = default;
  std::string task_id_;
  QuickEvalOptions options_;
  int every_ = 1;
  std::unique_ptr<sim::VecEnv> env_;
  std::vector<eval::EvalGoal> goals_;
  std::vector<rl::QuickEval> results_;
};

// The PPO iterations a training of config on num_envs envs runs.
int PlannedIterations(const rl::PpoConfig& config, int num_envs);

// The observables a task's goal formulas mention, in declaration order: what
// the evaluation traces for plots.
std::vector<std::string> TraceObservables(const tasks::TaskSpec& task);

// A task's STL goals and metrics as the evaluator takes them.
struct EvalSpec {
  std::vector<eval::EvalGoal> goals;
  std::vector<eval::EvalMetric> metrics;
};

// The task's goals and metrics compiled for the env's observation layout,
// each goal with its signals' descriptions (the unit is the observables'
// common unit when the quantity only adds, subtracts or takes norms and
// absolute values of them), or the rendered diagnostics.
base::Expected<EvalSpec> CompileEvalSpec(const tasks::TaskSpec& task,
                                         const runtime::ObsLayout& layout);

// Trains a policy on reward.
base::Expected<Training> TrainReward(const tasks::TaskSpec& task, runtime::RewardFunction& reward,
                                     const AssessOptions& options, const EnvFactory& make_env);

// Evaluates a trained policy, keeping options.trace_trials traces of the
// TraceObservables.
base::Expected<eval::EvalReport> EvaluatePolicy(const tasks::TaskSpec& task,
                                                const rl::Policy& policy,
                                                const AssessOptions& options,
                                                const EnvFactory& make_env);

// The mean over goals of each goal's mean robustness: the tie-breaker between
// rewards with the same success rate.
double MeanRobustness(const eval::EvalReport& report);

}  // namespace rewardc::design
