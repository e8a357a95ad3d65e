// Assessing one reward: PPO training, then the evaluation of the policy.
//
// Consumes: a task, a compiled reward (any runtime::RewardFunction), an env
// factory and the settings below. Produces: the trained policy, its training
// summary and learning curve; then an EvalReport over the task's STL goals
// and metrics. The same steps as `rewardc train` and `rewardc eval`: PPO uses
// the task's [ppo] settings (with an optional step override), the evaluation
// runs `trials` seeded trials. Errors (settings, envs, specs) are returned as
// messages.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "eval/evaluate.h"
#include "rl/policy.h"
#include "rl/train_report.h"
#include "runtime/reward.h"
#include "sim/vec_env.h"
#include "tasks/task_spec.h"

namespace rewardc::design {

// Makes num_envs envs of the task's robot, stepped by `threads` threads, or
// returns null with *error set. The CLI passes sim::MakeTaskEnv; design/ does
// not know which robots have simulators.
using EnvFactory = std::function<std::unique_ptr<sim::VecEnv>(
    const tasks::TaskSpec& task, int num_envs, int threads, std::string* error)>;

struct AssessOptions {
  int64_t steps = 0;        // env steps to train (0: the task's [ppo] total_steps)
  uint64_t train_seed = 1;  // the same for every reward, so rewards are compared fairly
  int threads = 2;          // simulation and gradient threads (results do not depend on it)
  int eval_trials = 100;    // the paper's n_t
  uint64_t eval_seed = 0;   // base seed of the evaluation's initial states
  bool native = false;      // rewards through native kernels (runtime/native.h); same results
};

struct Training {
  rl::Policy policy;
  rl::TrainSummary summary;
  std::string curve_csv;  // rl::LearningCurve::ToCsv()
  int64_t planned_steps = 0;
};

// The task's STL goals and metrics as the evaluator takes them, compiled for
// the env's observation layout. Returns an error message (the rendered
// diagnostics), empty on success.
std::string CompileEvalSpec(const tasks::TaskSpec& task, const runtime::ObsLayout& layout,
                            std::vector<eval::EvalGoal>* goals,
                            std::vector<eval::EvalMetric>* metrics);

// Trains a policy on reward. Returns an error message, empty on success.
std::string TrainReward(const tasks::TaskSpec& task, runtime::RewardFunction& reward,
                        const AssessOptions& options, const EnvFactory& make_env, Training* out);

// Evaluates a trained policy. Returns an error message, empty on success.
std::string EvaluatePolicy(const tasks::TaskSpec& task, const rl::Policy& policy,
                           const AssessOptions& options, const EnvFactory& make_env,
                           eval::EvalReport* out);

// The mean over goals of each goal's mean robustness: the tie-breaker between
// rewards with the same success rate.
double MeanRobustness(const eval::EvalReport& report);

}  // namespace rewardc::design
