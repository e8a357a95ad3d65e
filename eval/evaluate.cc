#include "eval/evaluate.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <iterator>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "rl/policy_file.h"

namespace rewardc::eval {
namespace {

constexpr std::string_view kScriptedPrefix = "scripted:";

// What one env slot records while its trial runs.
struct SlotRecord {
  bool active = false;
  int trial = -1;
  int steps = 0;
  bool terminated = false;
  // per goal: the signals, time-major (samples x num_signals of the goal)
  std::vector<std::vector<double>> goal_samples;
  // with traces: each trace observable's components, time-major (samples x dim)
  std::vector<std::vector<double>> obs_samples;
  // per metric: running sum, extremes and count over the trial's steps
  std::vector<double> metric_sum, metric_max, metric_min;
  std::vector<int64_t> metric_count, metric_nonfinite;
};

// Per trial, what the report needs of the metrics (kept so that sums are
// taken in trial order whatever the batching).
struct TrialMetrics {
  std::vector<double> sum, max, min;
  std::vector<int64_t> count, nonfinite;
};

// Evaluates every signal of every goal on the batch: values (signals x n).
void EvaluateGoalSignals(const std::vector<EvalGoal>& goals, const runtime::ObsBatch& obs, int n,
                         std::vector<std::vector<double>>* values) {
  values->resize(goals.size());
  for (size_t g = 0; g < goals.size(); ++g) {
    std::vector<double>& v = (*values)[g];
    v.assign(goals[g].signals.size() * n, 0.0);
    for (size_t s = 0; s < goals[g].signals.size(); ++s) {
      goals[g].signals[s]->Evaluate(obs, std::span<double>(v.data() + s * n, n), {});
    }
  }
}

void AppendSample(const std::vector<std::vector<double>>& values, int n, int slot, SlotRecord* rec,
                  int64_t* nonfinite) {
  for (size_t g = 0; g < values.size(); ++g) {
    const size_t num_signals = values[g].size() / n;
    for (size_t s = 0; s < num_signals; ++s) {
      const double x = values[g][s * n + slot];
      if (!std::isfinite(x)) ++*nonfinite;
      rec->goal_samples[g].push_back(x);
    }
  }
}

// Appends the trace observables of env `slot` to rec (one sample).
void AppendObservables(const runtime::ObsBatch& obs, const std::vector<int>& fields, int slot,
                       SlotRecord* rec) {
  for (size_t i = 0; i < fields.size(); ++i) {
    const int dim = obs.layout().fields()[fields[i]].dim;
    for (int k = 0; k < dim; ++k) rec->obs_samples[i].push_back(obs.Component(fields[i], k)[slot]);
  }
}

// The trace of a finished trial, samples made signal-major.
TrialTrace MakeTrace(const SlotRecord& rec, const TrialResult& result,
                     const std::vector<EvalGoal>& goals, const std::vector<int>& dims) {
  TrialTrace t;
  t.trial = rec.trial;
  t.success = result.success;
  t.terminated = rec.terminated;
  t.steps = rec.steps;
  const size_t length = static_cast<size_t>(rec.steps) + 1;
  for (size_t g = 0; g < goals.size(); ++g) {
    const size_t k = goals[g].signals.size();
    for (size_t s = 0; s < k; ++s) {
      std::vector<double> series(length);
      for (size_t i = 0; i < length; ++i) series[i] = rec.goal_samples[g][i * k + s];
      t.signals.push_back(std::move(series));
    }
  }
  for (size_t o = 0; o < dims.size(); ++o) {
    const size_t dim = static_cast<size_t>(dims[o]);
    std::vector<std::vector<double>> components(dim, std::vector<double>(length));
    for (size_t i = 0; i < length; ++i) {
      for (size_t c = 0; c < dim; ++c) components[c][i] = rec.obs_samples[o][i * dim + c];
    }
    t.observables.push_back(std::move(components));
  }
  return t;
}

// Keeps the `limit` lowest-numbered traces of one kind (passing or failing).
void KeepLowest(std::vector<TrialTrace>* kept, TrialTrace trace, size_t limit) {
  const auto at = std::lower_bound(kept->begin(), kept->end(), trace.trial,
                                   [](const TrialTrace& t, int trial) { return t.trial < trial; });
  kept->insert(at, std::move(trace));
  if (kept->size() > limit) kept->pop_back();
}

}  // namespace

PolicyFn PolicyFromRl(std::shared_ptr<const rl::Policy> policy) {
  auto scratch = std::make_shared<rl::ActScratch>();
  return [policy, scratch](const sim::VecEnv& env, std::span<float> actions) {
    rl::Act(*policy, env.policy_obs(), env.num_envs(), actions, *scratch);
  };
}

PolicyFn PolicyFromScripted(std::string name) {
  return [name = std::move(name)](const sim::VecEnv& env, std::span<float> actions) {
    [[maybe_unused]] const bool known = env.ScriptedActions(name, actions);
    assert(known && "the scripted controller is one of the env's (ResolvePolicy checks)");
  };
}

base::Expected<PolicyFn> ResolvePolicy(std::string_view spec, const sim::VecEnv& env) {
  if (spec.starts_with(kScriptedPrefix)) {
    const std::vector<std::string> names = env.ScriptedPolicyNames();
    if (std::find(names.begin(), names.end(), spec) == names.end()) {
      std::string known;
      for (const std::string& name : names) known += (known.empty() ? "" : ", ") + name;
      return base::Unexpected(fmt::format("unknown scripted policy `{}` (this robot has: {})", spec,
                                          known.empty() ? "none" : known));
    }
    return PolicyFromScripted(std::string(spec));
  }
  base::Expected<rl::Policy> loaded = rl::LoadPolicy(std::string(spec));
  if (!loaded) return base::Unexpected(loaded.error());
  auto policy = std::make_shared<rl::Policy>(std::move(loaded).value());
  if (policy->model.obs_dim() != env.obs_dim() || policy->model.act_dim() != env.act_dim()) {
    return base::Unexpected(fmt::format(
        "{}: the policy takes {} observations and gives {} actions, but this task's env has {} "
        "and {} (was it trained on another task?)",
        spec, policy->model.obs_dim(), policy->model.act_dim(), env.obs_dim(), env.act_dim()));
  }
  return PolicyFromRl(std::move(policy));
}

std::shared_ptr<SignalFunction> MakeSignal(LambdaSignal::Fn fn) {
  return std::make_shared<LambdaSignal>(std::move(fn));
}

uint64_t TrialBatchSeed(uint64_t seed, int batch) {
  if (batch == 0) return seed;
  // splitmix64 of the pair, so neighbouring batches get unrelated seeds
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (static_cast<uint64_t>(batch) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

base::Status ValidateEvalInputs(const sim::VecEnv& env, const std::vector<EvalGoal>& goals,
                                const std::vector<EvalMetric>& metrics,
                                const EvalOptions& options) {
  if (options.trials < 1)
    return base::Status::Error(fmt::format("trials must be at least 1, got {}", options.trials));
  if (env.num_envs() < 1) return base::Status::Error("the env has no envs");
  if (!(env.control_dt() > 0.0))
    return base::Status::Error("the env's control step must be positive");
  for (const EvalGoal& goal : goals) {
    const int num_signals = static_cast<int>(goal.signals.size());
    if (base::Status valid = runtime::ValidateStl(goal.formula, num_signals); !valid) {
      return base::Status::Error(fmt::format("goal `{}`: {}", goal.name, valid.message()));
    }
    for (const auto& signal : goal.signals) {
      if (signal == nullptr)
        return base::Status::Error(fmt::format("goal `{}`: a signal function is null", goal.name));
    }
    if (!goal.signal_info.empty() && goal.signal_info.size() != goal.signals.size()) {
      return base::Status::Error(fmt::format("goal `{}`: {} signal descriptions for {} signals",
                                             goal.name, goal.signal_info.size(),
                                             goal.signals.size()));
    }
  }
  if (options.keep_traces < 0) return base::Status::Error("keep_traces must not be negative");
  for (const std::string& name : options.trace_observables) {
    if (!env.layout().Find(name))
      return base::Status::Error(fmt::format("no observable `{}` to trace", name));
  }
  for (const EvalMetric& metric : metrics) {
    if (metric.value == nullptr)
      return base::Status::Error(fmt::format("metric `{}`: its function is null", metric.name));
  }
  return base::Status::Ok();
}

base::Expected<EvalReport> Evaluate(sim::VecEnv& env, const PolicyFn& policy,
                                    const std::vector<EvalGoal>& goals,
                                    const std::vector<EvalMetric>& metrics,
                                    const EvalOptions& options) {
  if (base::Status valid = ValidateEvalInputs(env, goals, metrics, options); !valid) {
    return base::Unexpected(valid.message());
  }
  const int n = env.num_envs();
  const int trials = options.trials;
  const int num_goals = static_cast<int>(goals.size());
  const int num_metrics = static_cast<int>(metrics.size());
  const double dt = env.control_dt();
  // a guard against an env that never ends an episode
  const int step_limit = std::max(1, env.max_episode_steps());

  EvalReport report;
  report.task = options.task;
  report.trials = trials;
  report.seed = options.seed;
  report.num_envs = n;
  report.control_dt = dt;
  report.good_threshold = options.good_threshold;
  report.trial_results.resize(trials);
  std::vector<TrialMetrics> trial_metrics(trials);
  // traces: the observables' fields, and the kept traces of each kind
  const bool tracing = options.keep_traces > 0;
  std::vector<int> trace_fields;
  for (const std::string& name : options.trace_observables) {
    trace_fields.push_back(*env.layout().Find(name));
    report.trace_observables.push_back(name);
    report.trace_observable_dims.push_back(env.layout().fields()[trace_fields.back()].dim);
  }
  std::vector<TrialTrace> passing_traces, failing_traces;
  const size_t trace_limit = static_cast<size_t>(std::max(options.keep_traces, 0));

  std::vector<SlotRecord> slots(n);
  std::vector<float> actions(static_cast<size_t>(n) * env.act_dim());  // (n x act_dim)
  std::vector<std::vector<double>> signal_values;                      // per goal (signals x n)
  std::vector<double> metric_values(n);                                // (n)
  runtime::StlWorkspace stl_ws;
  std::vector<double> trace;  // (signals x T) of the trial being monitored

  // judges a finished trial: monitors every goal, stores its metrics
  const auto finish = [&](SlotRecord& rec) {
    TrialResult& result = report.trial_results[rec.trial];
    result.index = rec.trial;
    result.steps = rec.steps;
    result.terminated = rec.terminated;
    result.goals.resize(num_goals);
    result.success = true;
    double first_time = std::numeric_limits<double>::infinity();
    for (int g = 0; g < num_goals; ++g) {
      const std::vector<double>& samples = rec.goal_samples[g];
      const int k = static_cast<int>(goals[g].signals.size());
      const int length = rec.steps + 1;
      assert(samples.size() == static_cast<size_t>(k) * length && "one sample per signal and step");
      trace.resize(samples.size());
      for (int t = 0; t < length; ++t) {
        for (int s = 0; s < k; ++s) trace[static_cast<size_t>(s) * length + t] = samples[t * k + s];
      }
      const runtime::StlResult r = runtime::MonitorStl(
          goals[g].formula, {.values = trace, .num_signals = k, .length = length, .dt = dt},
          &stl_ws);
      result.goals[g] = {.satisfied = r.satisfied,
                         .robustness = r.robustness,
                         .worst_time = r.worst_time,
                         .worst_signal = r.worst_signal,
                         .decision_time = r.decision_time};
      if (!r.satisfied) {
        result.success = false;
        if (r.decision_time < first_time) {
          first_time = r.decision_time;
          result.first_failed_goal = g;
        }
      }
    }
    TrialMetrics& tm = trial_metrics[rec.trial];
    tm.sum = rec.metric_sum;
    tm.max = rec.metric_max;
    tm.min = rec.metric_min;
    tm.count = rec.metric_count;
    tm.nonfinite = rec.metric_nonfinite;
    if (tracing) {
      KeepLowest(result.success ? &passing_traces : &failing_traces,
                 MakeTrace(rec, result, goals, report.trace_observable_dims), trace_limit);
    }
    rec.active = false;
  };

  const int num_batches = (trials + n - 1) / n;
  for (int batch = 0; batch < num_batches; ++batch) {
    const int first = batch * n;
    const int count = std::min(n, trials - first);
    env.Reset(TrialBatchSeed(options.seed, batch));
    for (int j = 0; j < n; ++j) {
      SlotRecord& rec = slots[j];
      rec.active = j < count;
      rec.trial = first + j;
      rec.steps = 0;
      rec.terminated = false;
      rec.goal_samples.assign(num_goals, {});
      rec.obs_samples.assign(tracing ? trace_fields.size() : 0, {});
      rec.metric_sum.assign(num_metrics, 0.0);
      rec.metric_max.assign(num_metrics, -std::numeric_limits<double>::infinity());
      rec.metric_min.assign(num_metrics, std::numeric_limits<double>::infinity());
      rec.metric_count.assign(num_metrics, 0);
      rec.metric_nonfinite.assign(num_metrics, 0);
    }
    // step 0: the state right after the reset
    EvaluateGoalSignals(goals, env.observables(), n, &signal_values);
    for (int j = 0; j < count; ++j) {
      AppendSample(signal_values, n, j, &slots[j], &report.nonfinite_signals);
      if (tracing) AppendObservables(env.observables(), trace_fields, j, &slots[j]);
    }
    int active = count;
    for (int step = 1; active > 0; ++step) {
      policy(env, actions);
      env.Step(actions);
      const runtime::ObsBatch& obs = env.observables();
      EvaluateGoalSignals(goals, obs, n, &signal_values);
      for (int j = 0; j < n; ++j) {
        if (!slots[j].active) continue;
        AppendSample(signal_values, n, j, &slots[j], &report.nonfinite_signals);
        if (tracing) AppendObservables(obs, trace_fields, j, &slots[j]);
      }
      for (int m = 0; m < num_metrics; ++m) {
        metrics[m].value->Evaluate(obs, metric_values, {});
        for (int j = 0; j < n; ++j) {
          SlotRecord& rec = slots[j];
          if (!rec.active) continue;
          const double x = metric_values[j];
          if (!std::isfinite(x)) {
            ++rec.metric_nonfinite[m];
            continue;
          }
          rec.metric_sum[m] += x;
          rec.metric_max[m] = std::max(rec.metric_max[m], x);
          rec.metric_min[m] = std::min(rec.metric_min[m], x);
          ++rec.metric_count[m];
        }
      }
      const std::span<const uint8_t> terminated = env.terminated();
      const std::span<const uint8_t> truncated = env.truncated();
      for (int j = 0; j < n; ++j) {
        SlotRecord& rec = slots[j];
        if (!rec.active) continue;
        rec.steps = step;
        if (terminated[j] || truncated[j] || step >= step_limit) {
          rec.terminated = terminated[j] != 0;
          finish(rec);
          --active;
        }
      }
      // envs whose trial is over keep running from a fresh reset; their
      // outputs are ignored
      env.ResetDone();
    }
  }

  // --- aggregate, in trial order --------------------------------------------
  int successes = 0;
  int64_t total_steps = 0;
  int terminated = 0;
  for (const TrialResult& t : report.trial_results) {
    successes += t.success ? 1 : 0;
    total_steps += t.steps;
    terminated += t.terminated ? 1 : 0;
  }
  report.success_rate = static_cast<double>(successes) / trials;
  report.good = report.success_rate >= options.good_threshold;
  report.mean_episode_steps = static_cast<double>(total_steps) / trials;
  report.terminated_share = static_cast<double>(terminated) / trials;

  // failing traces first, at most half of them while there are passing ones
  if (tracing) {
    const size_t failing =
        std::min(failing_traces.size(),
                 std::max((trace_limit + 1) / 2,
                          trace_limit - std::min(trace_limit, passing_traces.size())));
    const size_t passing = std::min(passing_traces.size(), trace_limit - failing);
    failing_traces.resize(failing);
    passing_traces.resize(passing);
    std::merge(std::make_move_iterator(failing_traces.begin()),
               std::make_move_iterator(failing_traces.end()),
               std::make_move_iterator(passing_traces.begin()),
               std::make_move_iterator(passing_traces.end()), std::back_inserter(report.traces),
               [](const TrialTrace& a, const TrialTrace& b) { return a.trial < b.trial; });
  }

  report.goals.resize(num_goals);
  for (int g = 0; g < num_goals; ++g) {
    GoalReport& gr = report.goals[g];
    gr.name = goals[g].name;
    gr.num_signals = static_cast<int>(goals[g].signals.size());
    gr.signals = goals[g].signal_info;
    int satisfied = 0, first_failures = 0;
    double rob_sum = 0.0, violation_time_sum = 0.0;
    gr.robustness_min = std::numeric_limits<double>::infinity();
    for (const TrialResult& t : report.trial_results) {
      const GoalTrial& gt = t.goals[g];
      satisfied += gt.satisfied ? 1 : 0;
      rob_sum += gt.robustness;
      if (gt.robustness < gr.robustness_min || gr.worst_trial < 0) {
        gr.robustness_min = gt.robustness;
        gr.worst_trial = t.index;
        gr.worst_trial_time = gt.worst_time;
      }
      if (!gt.satisfied) {
        ++gr.violated_trials;
        violation_time_sum += gt.worst_time;
      }
      if (t.first_failed_goal == g) ++first_failures;
    }
    gr.success_rate = static_cast<double>(satisfied) / trials;
    gr.robustness_mean = rob_sum / trials;
    gr.violation_time_mean = gr.violated_trials > 0 ? violation_time_sum / gr.violated_trials : 0.0;
    gr.first_failure_share = static_cast<double>(first_failures) / trials;
  }

  report.metrics.resize(num_metrics);
  for (int m = 0; m < num_metrics; ++m) {
    MetricReport& mr = report.metrics[m];
    mr.name = metrics[m].name;
    mr.aggregate = metrics[m].aggregate;
    double sum = 0.0;
    int64_t count = 0;
    for (const TrialMetrics& tm : trial_metrics) {
      mr.nonfinite += tm.nonfinite[m];
      if (tm.count[m] == 0) continue;  // no finite value in this trial
      switch (mr.aggregate) {
        case tasks::MetricAggregate::kMean:
          sum += tm.sum[m];
          count += tm.count[m];
          break;
        case tasks::MetricAggregate::kMax:
          sum += tm.max[m];
          ++count;
          break;
        case tasks::MetricAggregate::kMin:
          sum += tm.min[m];
          ++count;
          break;
      }
    }
    mr.value = count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
  }

  return report;
}

}  // namespace rewardc::eval
