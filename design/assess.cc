#include "design/assess.h"

#include <algorithm>
#include <cmath>

#include "compiler/compile.h"
#include "compiler/spec.h"
#include "rl/ppo.h"
#include "base/rng.h"
#include "rl/train_task.h"

namespace rewardc::design {

std::string TrainReward(const tasks::TaskSpec& task, runtime::RewardFunction& reward,
                        const AssessOptions& options, const EnvFactory& make_env, Training* out) {
  // PPO settings: the task's, then the step override
  rl::PpoConfigResult settings = rl::ReadPpoConfig(task);
  if (!settings.ok()) return settings.error;
  rl::PpoConfig& config = settings.settings.config;
  if (options.steps > 0) config.total_steps = options.steps;
  config.num_threads = options.threads;
  std::string error = rl::ValidatePpoConfig(config, settings.settings.num_envs);
  if (!error.empty()) return "PPO settings: " + error;
  std::unique_ptr<sim::VecEnv> env =
      make_env(task, settings.settings.num_envs, options.threads, &error);
  if (!env) return error;
  base::Rng rng(options.train_seed);
  rl::TrainResult result = rl::Train(*env, reward, config, rng);
  if (!result.ok()) return "training failed: " + result.error;
  out->policy = std::move(result.policy);
  out->summary = std::move(result.summary);
  out->curve_csv = result.curve.ToCsv();
  out->planned_steps = config.total_steps;
  return "";
}

std::string EvaluatePolicy(const tasks::TaskSpec& task, const rl::Policy& policy,
                           const AssessOptions& options, const EnvFactory& make_env,
                           eval::EvalReport* out) {
  std::string error;
  // one batch of up to 100 envs, as `rewardc eval` uses, so the numbers agree with it
  std::unique_ptr<sim::VecEnv> env =
      make_env(task, std::min(options.eval_trials, 100), options.threads, &error);
  if (!env) return error;
  std::vector<eval::EvalGoal> goals;
  std::vector<eval::EvalMetric> metrics;
  error = CompileEvalSpec(task, env->layout(), &goals, &metrics);
  if (!error.empty()) return error;
  eval::EvalOptions eval_options;
  eval_options.task = task.id;
  eval_options.trials = options.eval_trials;
  eval_options.seed = options.eval_seed;
  error = eval::Evaluate(*env, eval::PolicyFromRl(std::make_shared<rl::Policy>(policy)), goals,
                         metrics, eval_options, out);
  return error.empty() ? "" : "evaluation failed: " + error;
}

std::string CompileEvalSpec(const tasks::TaskSpec& task, const runtime::ObsLayout& layout,
                            std::vector<eval::EvalGoal>* goals, std::vector<eval::EvalMetric>* metrics) {
  const compiler::CompiledSpec spec = compiler::CompileSpec(task, layout);
  if (!spec.ok()) return "the task's success spec or metrics do not compile:\n" + spec.errors;
  goals->clear();
  for (const compiler::CompiledGoal& g : spec.goals) {
    eval::EvalGoal goal{g.name, g.formula, {}};
    for (const auto& sig : g.signals) goal.signals.push_back(sig);
    goals->push_back(std::move(goal));
  }
  if (metrics != nullptr) {
    metrics->clear();
    for (const compiler::CompiledMetric& m : spec.metrics) metrics->push_back(eval::EvalMetric{m.name, m.value, m.aggregate});
  }
  return "";
}

double MeanRobustness(const eval::EvalReport& report) {
  if (report.goals.empty()) return 0.0;
  double sum = 0.0;
  for (const eval::GoalReport& g : report.goals) sum += g.robustness_mean;
  return sum / static_cast<double>(report.goals.size());
}

}  // namespace rewardc::design
