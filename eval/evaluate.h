// The evaluator: runs a policy for a number of seeded trials and judges every
// trial against the task's success goals (STL) and objective metrics.
//
// Consumes: a VecEnv, a policy, the goals (each an StlFormula and one signal
// function per predicate) and the metrics (each a per-step value function and
// an aggregate), all already compiled by the caller. Produces: an EvalReport
// with per-goal success rates and robustness, metric values, and the verdict
// ("good" when the overall success rate is at least 0.95, as in the paper).
//
// A trial. The env is reset, and the observables right after the reset are
// step 0 of the trace. The policy then acts until the episode ends (the env
// flags it terminated or truncated); the observables after each Step are
// steps 1, 2, ... When a trial terminates early its trace simply ends there;
// the STL monitor then judges windows that reach past the end on the
// recorded part and a window that starts after it on the last sample
// (runtime/stl.h, "The end of the trace"). So a copter that crashes before
// `always[0.8, 5]` begins is judged on its crashed final state.
//
// Metrics are evaluated on steps 1, 2, ... (the states the policy's actions
// produced), not on the reset state. kMean averages over every step of every
// trial; kMax / kMin take each trial's extreme and average those over trials.
// Non-finite metric values are left out and counted; non-finite signal values
// are violations (robustness -infinity) and counted.
//
// Seeds and batching. Trials run num_envs at a time. Batch b calls
// env.Reset(TrialBatchSeed(seed, b)), and trial b * num_envs + j runs in env
// slot j, so with the VecEnv's per-env streams trial i of a single batch uses
// stream i of `seed`. The report depends on (seed, trials, num_envs) and not
// on the env's thread count. It does depend on num_envs when the trials span
// several batches: VecEnv can reset all envs only from one seed. (A VecEnv
// reset that takes a first stream index would remove this; see the report.)
// Every sum is taken in trial order, so the report is bit-for-bit repeatable.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "base/status.h"
#include "rl/policy.h"
#include "runtime/obs_layout.h"
#include "runtime/reward.h"
#include "runtime/stl.h"
#include "sim/vec_env.h"
#include "tasks/task_spec.h"

namespace rewardc::eval {

// Fills actions (num_envs x act_dim) for the env's current state. It may read
// policy_obs() (trained policies) or anything else the env exposes
// (scripted controllers read the true state).
using PolicyFn = std::function<void(const sim::VecEnv& env, std::span<float> actions)>;

// A trained policy's deterministic (mean) action.
PolicyFn PolicyFromRl(std::shared_ptr<const rl::Policy> policy);
// One of the env's scripted controllers (sim::VecEnv::ScriptedPolicyNames).
PolicyFn PolicyFromScripted(std::string name);
// "scripted:<name>", one of env's scripted controllers, or the path of a
// policy file (rl/policy_file.h) whose shapes fit env.
base::Expected<PolicyFn> ResolvePolicy(std::string_view spec, const sim::VecEnv& env);

// A signal function: one real value per env from the observables. Any
// runtime::RewardFunction serves, its total (the `rewards` output) being the
// value; so programs compiled from predicate or metric expressions plug in
// directly. Components are not requested (an empty span is passed).
using SignalFunction = runtime::RewardFunction;

// A SignalFunction from a plain function, for tests and hand-written goals.
class LambdaSignal : public runtime::RewardFunction {
 public:
  // fn writes values (n) for the n envs of obs.
  using Fn = std::function<void(const runtime::ObsBatch& obs, std::span<double> values)>;
  explicit LambdaSignal(Fn fn) : fn_(std::move(fn)) {}
  const std::vector<std::string>& component_names() const override { return no_components_; }
  void Evaluate(const runtime::ObsBatch& obs, std::span<double> rewards,
                std::span<double> /*components*/) override {
    fn_(obs, rewards);
  }

 private:
  Fn fn_;
  std::vector<std::string> no_components_;
};

std::shared_ptr<SignalFunction> MakeSignal(LambdaSignal::Fn fn);

// What a predicate's signal measures, for traces and plots. A predicate
// `quantity <= bound` has the signal bound - quantity (`upper`), one
// `quantity >= bound` the signal quantity - bound (`lower`); when neither
// side is a constant the signal is the margin itself (kind kNone).
struct SignalInfo {
  enum class Bound : uint8_t { kNone, kUpper, kLower };
  std::string text{};      // the comparison as the task writes it, "copter_pos[2] >= 0.5"
  std::string quantity{};  // the side that varies, "copter_pos[2]" (empty for kNone)
  std::string unit{};      // the quantity's unit when known ("m"), else empty
  Bound kind = Bound::kNone;
  double bound = 0.0;  // the constant side
};

// One success goal.
struct EvalGoal {
  std::string name{};             // "Goal 1", as the task file names it
  runtime::StlFormula formula{};  // predicate p reads signals[p]
  std::vector<std::shared_ptr<SignalFunction>> signals{};
  std::vector<SignalInfo> signal_info{};  // one per signal, or empty (then unnamed margins)
};

// One objective metric.
struct EvalMetric {
  std::string name{};                       // the task file's metric name
  std::shared_ptr<SignalFunction> value{};  // per-step value
  tasks::MetricAggregate aggregate = tasks::MetricAggregate::kMean;
};

struct EvalOptions {
  std::string task{};            // task id, copied into the report
  int trials = 100;              // the paper's n_t
  uint64_t seed = 0;             // base seed of the resets
  double good_threshold = 0.95;  // overall success rate needed for "good"
  // Traces kept for plots: up to keep_traces trials, failing ones first (half
  // of them at most while passing ones are there), the lowest trial numbers
  // of each kind, in trial order. Each holds every goal signal and the named
  // observables at every sample.
  int keep_traces = 0;
  std::vector<std::string> trace_observables{};  // names in the env's layout
};

// One goal in one trial.
struct GoalTrial {
  bool satisfied = false;
  double robustness = 0.0;
  double worst_time = 0.0;     // s, when the robustness-deciding sample occurred
  int worst_signal = -1;       // which predicate signal it was
  double decision_time = 0.0;  // s, from when the verdict was settled
};

struct TrialResult {
  int index = 0;               // trial number
  int steps = 0;               // control steps taken (the trace has steps + 1 samples)
  bool terminated = false;     // ended by the env's failure condition, not the time-out
  bool success = false;        // every goal satisfied
  int first_failed_goal = -1;  // violated goal settled first (ties: lower index); -1 if none
  std::vector<GoalTrial> goals{};
};

struct GoalReport {
  std::string name{};
  int num_signals = 0;                // its predicates' signals
  std::vector<SignalInfo> signals{};  // the goal's signal_info (empty, or one per signal)
  double success_rate = 0.0;          // share of trials satisfying the goal
  double robustness_mean = 0.0;       // over trials
  double robustness_min = 0.0;        // the worst trial's robustness
  int worst_trial = -1;               // index of that trial
  double worst_trial_time = 0.0;      // s, time of the worst violation in that trial
  int violated_trials = 0;
  double violation_time_mean = 0.0;  // s, mean worst time over the violating trials (0 if none)
  double first_failure_share = 0.0;  // share of all trials in which this goal failed first
};

struct MetricReport {
  std::string name{};
  tasks::MetricAggregate aggregate = tasks::MetricAggregate::kMean;
  double value = 0.0;
  int64_t nonfinite = 0;  // per-step values left out because they were NaN or infinite
};

// One trial's recorded signals (EvalOptions::keep_traces).
struct TrialTrace {
  int trial = 0;
  bool success = false;
  bool terminated = false;
  int steps = 0;  // samples: steps + 1, every control_dt from the reset
  // every goal's predicate signals, goal after goal: (signals) x (steps + 1)
  std::vector<std::vector<double>> signals{};
  // per trace observable, its components: (observables) x (dim) x (steps + 1)
  std::vector<std::vector<std::vector<double>>> observables{};
};

struct EvalReport {
  std::string task{};
  int trials = 0;
  uint64_t seed = 0;
  int num_envs = 0;           // batch size used (see "Seeds and batching")
  double control_dt = 0.0;    // s per step
  double success_rate = 0.0;  // share of trials satisfying every goal
  double good_threshold = 0.95;
  bool good = false;                // success_rate >= good_threshold
  double mean_episode_steps = 0.0;  // control steps per trial
  double terminated_share = 0.0;    // share of trials ended by failure before the time-out
  int64_t nonfinite_signals = 0;    // NaN / infinite predicate signal values seen
  std::vector<GoalReport> goals{};
  std::vector<MetricReport> metrics{};
  std::vector<TrialResult> trial_results{};      // (trials)
  std::vector<std::string> trace_observables{};  // names, as in EvalOptions
  std::vector<int> trace_observable_dims{};      // their dimensions
  std::vector<TrialTrace> traces{};              // see EvalOptions::keep_traces

  std::string verdict() const { return good ? "good" : "bad"; }
};

// The seed batch b of an evaluation resets its env with: `seed` itself for
// batch 0, a hash of (seed, b) after that.
uint64_t TrialBatchSeed(uint64_t seed, int batch);

// Checks the inputs (trials >= 1, formulas well formed for their signal
// lists, signal_info empty or one per signal, no null functions, the env has
// envs, trace observables in its layout).
base::Status ValidateEvalInputs(const sim::VecEnv& env, const std::vector<EvalGoal>& goals,
                                const std::vector<EvalMetric>& metrics, const EvalOptions& options);

// Runs options.trials trials and reports on them, or returns the error of
// ValidateEvalInputs. The env is left in an unspecified state; the signal and
// metric functions are called once per step on the whole batch.
base::Expected<EvalReport> Evaluate(sim::VecEnv& env, const PolicyFn& policy,
                                    const std::vector<EvalGoal>& goals,
                                    const std::vector<EvalMetric>& metrics,
                                    const EvalOptions& options);

}  // namespace rewardc::eval
