#include "design/assess.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "base/rng.h"
#include "compiler/compile.h"
#include "compiler/spec.h"
#include "rl/ppo.h"
#include "rl/ppo_settings.h"

namespace rewardc::design {
namespace {

// Whether `name` occurs in text as a whole identifier.
bool Mentions(const std::string& text, const std::string& name) {
  const auto is_ident = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
  };
  for (size_t at = text.find(name); at != std::string::npos; at = text.find(name, at + 1)) {
    const bool starts = at == 0 || !is_ident(text[at - 1]);
    const size_t end = at + name.size();
    const bool ends = end == text.size() || !is_ident(text[end]);
    if (starts && ends) return true;
  }
  return false;
}

// The unit of a quantity: the common unit of the observables it names when
// it only adds, subtracts, indexes or takes norms and absolute values.
std::string QuantityUnit(const tasks::TaskSpec& task, const std::string& quantity) {
  for (const char* op : {"*", "/", "exp", "log", "sqrt", "dot", "cross", "tanh", "sin", "cos",
                         "arctan", "clip", "where"}) {
    if (quantity.find(op) != std::string::npos) return "";
  }
  std::string unit;
  bool any = false;
  for (const tasks::Observable& o : task.observables) {
    if (!Mentions(quantity, o.name)) continue;
    if (o.unit.empty() || (any && o.unit != unit)) return "";
    unit = o.unit;
    any = true;
  }
  return unit;
}

}  // namespace

int PlannedIterations(const rl::PpoConfig& config, int num_envs) {
  const int64_t batch = static_cast<int64_t>(config.rollout_steps) * num_envs;
  return static_cast<int>(std::max<int64_t>(1, (config.total_steps + batch - 1) / batch));
}

std::vector<std::string> TraceObservables(const tasks::TaskSpec& task) {
  std::vector<std::string> names;
  for (const tasks::Observable& o : task.observables) {
    for (const tasks::Goal& g : task.goals) {
      if (Mentions(g.formula, o.name)) {
        names.push_back(o.name);
        break;
      }
    }
  }
  return names;
}

base::Expected<std::unique_ptr<QuickEvaluator>> QuickEvaluator::Make(
    const tasks::TaskSpec& task, const EnvFactory& make_env, const QuickEvalOptions& options,
    int iterations) {
  std::unique_ptr<QuickEvaluator> q(new QuickEvaluator());
  q->task_id_ = task.id;
  q->options_ = options;
  q->every_ = options.every > 0 ? options.every : std::max(1, iterations / 10);
  base::Expected<std::unique_ptr<sim::VecEnv>> env = make_env(task, std::max(options.trials, 1), 1);
  if (!env) return base::Unexpected(env.error());
  q->env_ = std::move(env).value();
  base::Expected<EvalSpec> spec = CompileEvalSpec(task, q->env_->layout());
  if (!spec) return base::Unexpected(spec.error());
  q->goals_ = std::move(spec->goals);
  return q;
}

void QuickEvaluator::OnProgress(const rl::TrainProgress& p) {
  if (p.policy == nullptr || options_.trials < 1) return;
  if (p.iteration % every_ != 0 && p.iteration != p.iterations) return;
  eval::EvalOptions options;
  options.task = task_id_;
  options.trials = options_.trials;
  options.seed = options_.seed;
  const base::Expected<eval::EvalReport> report = eval::Evaluate(
      *env_, eval::PolicyFromRl(std::make_shared<rl::Policy>(*p.policy)), goals_, {}, options);
  if (!report) return;  // the goals were validated when made; nothing to record
  results_.push_back({.step = p.step,
                      .trials = report->trials,
                      .success_rate = report->success_rate,
                      .mean_episode_steps = report->mean_episode_steps});
}

double QuickEvaluator::latest_success_rate() const {
  return results_.empty() ? std::nan("") : results_.back().success_rate;
}

base::Expected<Training> TrainReward(const tasks::TaskSpec& task, runtime::RewardFunction& reward,
                                     const AssessOptions& options, const EnvFactory& make_env) {
  // PPO settings: the task's, then the step override
  base::Expected<rl::TaskPpoSettings> settings = rl::ReadPpoConfig(task);
  if (!settings) return base::Unexpected(settings.error());
  for (const std::string& kv : options.ppo_set) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) {
      return base::Unexpected("a [ppo] override must be key=value, got `" + kv + "`");
    }
    const base::Status set =
        rl::SetPpoField(kv.substr(0, eq), rl::ParsePpoValueText(kv.substr(eq + 1)), &*settings);
    if (!set) return base::Unexpected("[ppo] override " + kv + ": " + set.message());
  }
  rl::PpoConfig& config = settings->config;
  if (options.steps > 0) config.total_steps = options.steps;
  config.num_threads = options.threads;
  if (base::Status valid = rl::ValidatePpoConfig(config, settings->num_envs); !valid) {
    return base::Unexpected("PPO settings: " + valid.message());
  }
  base::Expected<std::unique_ptr<sim::VecEnv>> env =
      make_env(task, settings->num_envs, options.threads);
  if (!env) return base::Unexpected(env.error());
  std::unique_ptr<QuickEvaluator> quick;
  if (options.quick.trials > 0) {
    base::Expected<std::unique_ptr<QuickEvaluator>> made = QuickEvaluator::Make(
        task, make_env, options.quick, PlannedIterations(config, settings->num_envs));
    if (!made) return base::Unexpected(made.error());
    quick = std::move(made).value();
  }
  base::Rng rng(options.train_seed);
  base::Expected<rl::TrainResult> result =
      rl::Train(**env, reward, config, rng, [&](const rl::TrainProgress& p) {
        if (quick) quick->OnProgress(p);
      });
  if (!result) return base::Unexpected("training failed: " + result.error());
  if (quick) {
    result->curve.quick_evals = quick->results();
    result->summary.checkpoints = rl::SelectCheckpoints(result->curve);
  }
  Training out;
  out.policy = std::move(result->policy);
  out.summary = std::move(result->summary);
  out.curve_csv = result->curve.ToCsv();
  out.quick_evals = result->curve.quick_evals;
  out.planned_steps = config.total_steps;
  return out;
}

base::Expected<eval::EvalReport> EvaluatePolicy(const tasks::TaskSpec& task,
                                                const rl::Policy& policy,
                                                const AssessOptions& options,
                                                const EnvFactory& make_env) {
  // one batch of up to 100 envs, as `rewardc eval` uses, so the numbers agree with it
  base::Expected<std::unique_ptr<sim::VecEnv>> env =
      make_env(task, std::min(options.eval_trials, 100), options.threads);
  if (!env) return base::Unexpected(env.error());
  base::Expected<EvalSpec> spec = CompileEvalSpec(task, (*env)->layout());
  if (!spec) return base::Unexpected(spec.error());
  eval::EvalOptions eval_options;
  eval_options.task = task.id;
  eval_options.trials = options.eval_trials;
  eval_options.seed = options.eval_seed;
  eval_options.keep_traces = options.trace_trials;
  eval_options.trace_observables = TraceObservables(task);
  base::Expected<eval::EvalReport> report =
      eval::Evaluate(**env, eval::PolicyFromRl(std::make_shared<rl::Policy>(policy)), spec->goals,
                     spec->metrics, eval_options);
  if (!report) return base::Unexpected("evaluation failed: " + report.error());
  return report;
}

base::Expected<EvalSpec> CompileEvalSpec(const tasks::TaskSpec& task,
                                         const runtime::ObsLayout& layout) {
  const compiler::CompiledSpec compiled = compiler::CompileSpec(task, layout);
  if (!compiled.ok()) {
    return base::Unexpected("the task's success spec or metrics do not compile:\n" +
                            compiled.errors);
  }
  EvalSpec spec;
  for (const compiler::CompiledGoal& g : compiled.goals) {
    eval::EvalGoal goal{g.name, g.formula, {}, {}};
    for (const auto& sig : g.signals) goal.signals.push_back(sig);
    for (const compiler::PredicateInfo& p : g.predicates) {
      using Bound = eval::SignalInfo::Bound;
      goal.signal_info.push_back(
          {.text = p.text,
           .quantity = p.quantity,
           .unit = p.quantity.empty() ? "" : QuantityUnit(task, p.quantity),
           .kind = p.quantity.empty() ? Bound::kNone : (p.upper ? Bound::kUpper : Bound::kLower),
           .bound = p.bound});
    }
    spec.goals.push_back(std::move(goal));
  }
  for (const compiler::CompiledMetric& m : compiled.metrics)
    spec.metrics.push_back(eval::EvalMetric{m.name, m.value, m.aggregate});
  return spec;
}

double MeanRobustness(const eval::EvalReport& report) {
  if (report.goals.empty()) return 0.0;
  double sum = 0.0;
  for (const eval::GoalReport& g : report.goals) sum += g.robustness_mean;
  return sum / static_cast<double>(report.goals.size());
}

}  // namespace rewardc::design
