// The evaluator on the quadcopter hovering task, with hand-written goal
// signals and metrics standing in for compiled ones.
#include "eval/evaluate.h"
#include "eval/report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "base/rng.h"
#include "rl/policy_file.h"
#include "runtime/stl.h"
#include "sim/quadcopter/quadcopter_env.h"
#include "tasks/task_spec.h"
#include "tests/eval/hovering_goals.h"

namespace rewardc::eval {
namespace {

using testing_support::HoveringGoals;
using testing_support::HoveringMetrics;
using testing_support::LoadHovering;
using testing_support::MakeHoveringEnv;

// The policy of a spec these tests know to be valid for env.
PolicyFn Resolve(std::string_view spec, const sim::VecEnv& env) {
  base::Expected<PolicyFn> policy = ResolvePolicy(spec, env);
  EXPECT_TRUE(policy) << policy.error();
  return policy ? *policy : PolicyFn();
}

EvalReport RunHovering(std::string_view policy_name, int num_envs, int num_threads,
                       int trials = 100, uint64_t seed = 5) {
  const tasks::TaskSpec spec = LoadHovering();
  auto env = MakeHoveringEnv(spec, num_envs, num_threads);
  const PolicyFn policy = Resolve(policy_name, *env);
  base::Expected<EvalReport> report =
      Evaluate(*env, policy, HoveringGoals(*env), HoveringMetrics(*env),
               {.task = spec.id, .trials = trials, .seed = seed});
  EXPECT_TRUE(report) << report.error();
  return report ? *report : EvalReport();
}

TEST(EvaluateTest, HoverControllerSucceedsOnHovering) {
  const EvalReport report = RunHovering("scripted:hover", 100, 2);
  EXPECT_EQ(report.trials, 100);
  ASSERT_EQ(report.goals.size(), 2u);
  EXPECT_GE(report.goals[0].success_rate, 0.95);
  EXPECT_EQ(report.goals[1].success_rate, 1.0);
  EXPECT_GE(report.success_rate, 0.95);
  EXPECT_TRUE(report.good);
  EXPECT_EQ(report.verdict(), "good");
  EXPECT_GT(report.goals[1].robustness_min, 0.0);
  // the controller finishes close to the target and flies the full 7 s
  EXPECT_EQ(report.terminated_share, 0.0);
  EXPECT_NEAR(report.mean_episode_steps, 700.0, 1e-9);
  ASSERT_EQ(report.metrics.size(), 3u);
  EXPECT_GT(report.metrics[0].value, 0.0);  // mean distance: positive, below the start distance
  EXPECT_LT(report.metrics[0].value, 2.0);
  EXPECT_GT(report.metrics[1].value, 1.0);  // max height: climbs from 1 m to about 2 m
  EXPECT_LT(report.metrics[1].value, 2.5);
  for (const TrialResult& t : report.trial_results) {
    EXPECT_EQ(t.success, t.goals[0].satisfied && t.goals[1].satisfied);
    EXPECT_EQ(t.first_failed_goal < 0, t.success);
  }
}

TEST(EvaluateTest, ZeroPolicyFailsEveryTrial) {
  const EvalReport report = RunHovering("scripted:zero", 50, 1);
  EXPECT_EQ(report.success_rate, 0.0);
  EXPECT_EQ(report.verdict(), "bad");
  EXPECT_EQ(report.goals[0].success_rate, 0.0);  // it sinks, never reaching a target at z = 2
  EXPECT_EQ(report.goals[1].success_rate, 0.0);  // and leaves the height band
  EXPECT_LT(report.goals[1].robustness_min, 0.0);
  EXPECT_EQ(report.goals[1].violated_trials, 100);
  EXPECT_EQ(report.terminated_share, 1.0);
  // the height band breaks while the distance goal is still open, so goal 2
  // fails first in every trial
  EXPECT_DOUBLE_EQ(report.goals[1].first_failure_share, 1.0);
  EXPECT_DOUBLE_EQ(report.goals[0].first_failure_share, 0.0);
  // the worst violation of the band is at the end of the (shortened) trace
  for (const TrialResult& t : report.trial_results) {
    EXPECT_LT(t.steps, 700);
    EXPECT_NEAR(t.goals[1].worst_time, t.steps * report.control_dt, 1e-9);
  }
}

void ExpectSameReport(const EvalReport& a, const EvalReport& b) {
  EXPECT_EQ(a.success_rate, b.success_rate);
  EXPECT_EQ(a.mean_episode_steps, b.mean_episode_steps);
  ASSERT_EQ(a.goals.size(), b.goals.size());
  for (size_t g = 0; g < a.goals.size(); ++g) {
    EXPECT_EQ(a.goals[g].success_rate, b.goals[g].success_rate);
    EXPECT_EQ(a.goals[g].robustness_mean, b.goals[g].robustness_mean);
    EXPECT_EQ(a.goals[g].robustness_min, b.goals[g].robustness_min);
    EXPECT_EQ(a.goals[g].worst_trial_time, b.goals[g].worst_trial_time);
  }
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (size_t m = 0; m < a.metrics.size(); ++m) EXPECT_EQ(a.metrics[m].value, b.metrics[m].value);
  ASSERT_EQ(a.trial_results.size(), b.trial_results.size());
  for (size_t t = 0; t < a.trial_results.size(); ++t) {
    EXPECT_EQ(a.trial_results[t].steps, b.trial_results[t].steps);
    for (size_t g = 0; g < a.goals.size(); ++g) {
      EXPECT_EQ(a.trial_results[t].goals[g].robustness, b.trial_results[t].goals[g].robustness);
    }
  }
}

TEST(EvaluateTest, ThreadCountDoesNotChangeTheReport) {
  const EvalReport one = RunHovering("scripted:hover", 40, 1, 100, 9);
  const EvalReport two = RunHovering("scripted:hover", 40, 2, 100, 9);
  ExpectSameReport(one, two);
  // and a rerun with the same seed repeats it exactly
  ExpectSameReport(one, RunHovering("scripted:hover", 40, 1, 100, 9));
}

TEST(EvaluateTest, PartialLastBatchRunsExactlyTheTrialsAsked) {
  const EvalReport report = RunHovering("scripted:hover", 16, 1, 37);
  EXPECT_EQ(report.trials, 37);
  ASSERT_EQ(report.trial_results.size(), 37u);
  for (int t = 0; t < 37; ++t) EXPECT_EQ(report.trial_results[t].index, t);
}

TEST(EvaluateTest, OneBatchUsesStreamIOfTheSeedForTrialI) {
  // trial i of a single batch is env i after Reset(seed): the first 10 trials
  // of a 20-env batch match a 10-env batch
  const EvalReport small = RunHovering("scripted:hover", 10, 1, 10, 3);
  const EvalReport big = RunHovering("scripted:hover", 20, 1, 20, 3);
  for (int t = 0; t < 10; ++t) {
    EXPECT_EQ(small.trial_results[t].goals[0].robustness, big.trial_results[t].goals[0].robustness);
  }
}

TEST(EvaluateTest, RunsATrainedPolicyFromItsFile) {
  // an untrained network: it should run and be judged, whatever it does
  const tasks::TaskSpec spec = LoadHovering();
  auto env = MakeHoveringEnv(spec, 8, 1);
  base::Rng rng(3);
  rl::Policy policy;
  policy.model = rl::ActorCritic(env->obs_dim(), env->act_dim(), rl::NetworkConfig{.hidden = {16}});
  policy.model.Initialize(rng);
  policy.obs_normalizer = rl::RunningNormalizer(env->obs_dim());
  policy.value_normalizer = rl::RunningNormalizer(1);
  const std::string path =
      (std::filesystem::temp_directory_path() / "rewardc_eval_test_policy.bin").string();
  ASSERT_TRUE(rl::SavePolicy(policy, path));
  const PolicyFn fn = Resolve(path, *env);
  const auto evaluated_from_file =
      Evaluate(*env, fn, HoveringGoals(*env), HoveringMetrics(*env), {.trials = 8});
  const auto evaluated_direct = Evaluate(*env, PolicyFromRl(std::make_shared<rl::Policy>(policy)),
                                         HoveringGoals(*env), HoveringMetrics(*env), {.trials = 8});
  ASSERT_TRUE(evaluated_from_file) << evaluated_from_file.error();
  ASSERT_TRUE(evaluated_direct) << evaluated_direct.error();
  const EvalReport& from_file = *evaluated_from_file;
  const EvalReport& direct = *evaluated_direct;
  std::filesystem::remove(path);
  EXPECT_EQ(from_file.trials, 8);
  EXPECT_EQ(from_file.success_rate, direct.success_rate);
  EXPECT_EQ(from_file.goals[0].robustness_mean, direct.goals[0].robustness_mean);
  EXPECT_EQ(from_file.metrics[2].value, direct.metrics[2].value);
  EXPECT_GT(from_file.metrics[2].value, 0.0);  // the network's actions are not all zero
}

TEST(EvaluateTest, RejectsBadInputs) {
  const tasks::TaskSpec spec = LoadHovering();
  auto env = MakeHoveringEnv(spec, 4, 1);
  const PolicyFn policy = Resolve("scripted:hover", *env);
  EXPECT_FALSE(Evaluate(*env, policy, {}, {}, {.trials = 0}));
  std::vector<EvalGoal> goals = HoveringGoals(*env);
  goals[0].signals.clear();  // the formula reads signal 0, now missing
  EXPECT_FALSE(Evaluate(*env, policy, goals, {}, {}));
  std::vector<EvalMetric> metrics = HoveringMetrics(*env);
  metrics[0].value = nullptr;
  EXPECT_FALSE(Evaluate(*env, policy, HoveringGoals(*env), metrics, {}));
  EXPECT_FALSE(ResolvePolicy("scripted:nope", *env));
  EXPECT_FALSE(ResolvePolicy("/no/such/policy.bin", *env));
}

TEST(EvaluateTest, NonFiniteValuesAreCountedNotFatal) {
  const tasks::TaskSpec spec = LoadHovering();
  auto env = MakeHoveringEnv(spec, 5, 1);
  const PolicyFn policy = Resolve("scripted:hover", *env);
  EvalGoal goal{.name = "Goal 1"};
  runtime::AddAlways(&goal.formula, 0, 7, runtime::AddPredicate(&goal.formula, 0));
  goal.signals.push_back(MakeSignal([](const runtime::ObsBatch&, std::span<double> out) {
    for (double& x : out) x = std::nan("");
  }));
  EvalMetric metric{.name = "nan", .value = goal.signals[0]};
  const auto evaluated = Evaluate(*env, policy, {goal}, {metric}, {.trials = 5});
  ASSERT_TRUE(evaluated) << evaluated.error();
  const EvalReport& report = *evaluated;
  EXPECT_EQ(report.goals[0].success_rate, 0.0);
  EXPECT_GT(report.nonfinite_signals, 0);
  EXPECT_GT(report.metrics[0].nonfinite, 0);
  EXPECT_TRUE(std::isnan(report.metrics[0].value));
}

// Traces: the lowest-numbered failing and passing trials, failing ones
// first up to half, in trial order, every goal signal and the observables
// asked for at every sample.
class TraceTest : public ::testing::Test {
 protected:
  // Hovering's goals, and one that holds in the trials whose target has x >= 0.
  EvalReport Run(int keep, int trials, int num_envs) {
    const tasks::TaskSpec spec = LoadHovering();
    auto env = MakeHoveringEnv(spec, num_envs, 1);
    const PolicyFn policy = Resolve("scripted:hover", *env);
    std::vector<EvalGoal> goals = HoveringGoals(*env);
    using Bound = SignalInfo::Bound;
    goals[1].signal_info = {{.text = "copter_pos[2] >= 0.5",
                             .quantity = "copter_pos[2]",
                             .unit = "m",
                             .kind = Bound::kLower,
                             .bound = 0.5},
                            {.text = "copter_pos[2] <= 5.0",
                             .quantity = "copter_pos[2]",
                             .unit = "m",
                             .kind = Bound::kUpper,
                             .bound = 5.0}};
    const int target = testing_support::Field(*env, "target_pos");
    EvalGoal east{.name = "east"};
    runtime::AddAlways(&east.formula, 0.0, 0.0, runtime::AddPredicate(&east.formula, 0));
    east.signals.push_back(
        MakeSignal([target](const runtime::ObsBatch& obs, std::span<double> out) {
          const std::span<const double> x = obs.Component(target, 0);
          for (size_t e = 0; e < out.size(); ++e) out[e] = x[e];
        }));
    goals.push_back(east);
    base::Expected<EvalReport> report = Evaluate(*env, policy, goals, {},
                                                 {.task = spec.id,
                                                  .trials = trials,
                                                  .seed = 3,
                                                  .keep_traces = keep,
                                                  .trace_observables = {"copter_pos"}});
    EXPECT_TRUE(report) << report.error();
    return report ? *report : EvalReport();
  }
};

TEST_F(TraceTest, LowestFailingAndPassingTrialsInTrialOrder) {
  const EvalReport report = Run(4, 20, 8);  // three batches
  std::vector<int> failing, passing;
  for (const TrialResult& t : report.trial_results)
    (t.success ? passing : failing).push_back(t.index);
  ASSERT_GE(failing.size(), 2u);
  ASSERT_GE(passing.size(), 2u);
  ASSERT_EQ(report.traces.size(), 4u);
  std::vector<int> expected = {failing[0], failing[1], passing[0], passing[1]};
  std::sort(expected.begin(), expected.end());
  for (size_t i = 0; i < 4; ++i) {
    const TrialTrace& t = report.traces[i];
    EXPECT_EQ(t.trial, expected[i]);
    const TrialResult& r = report.trial_results[t.trial];
    EXPECT_EQ(t.success, r.success);
    EXPECT_EQ(t.steps, r.steps);
    ASSERT_EQ(t.signals.size(), 4u);  // 1 + 2 + 1 predicates
    for (const std::vector<double>& s : t.signals) EXPECT_EQ(s.size(), t.steps + 1u);
    ASSERT_EQ(t.observables.size(), 1u);
    ASSERT_EQ(t.observables[0].size(), 3u);
    // the reset state: at (0, 0, 1), so 0.5 above the band's floor
    EXPECT_DOUBLE_EQ(t.observables[0][2][0], 1.0);
    EXPECT_DOUBLE_EQ(t.signals[1][0], 0.5);
    EXPECT_DOUBLE_EQ(t.signals[2][0], 4.0);
  }
  EXPECT_EQ(report.trace_observables, std::vector<std::string>{"copter_pos"});
  EXPECT_EQ(report.trace_observable_dims, std::vector<int>{3});
}

TEST_F(TraceTest, ShortOfOneKindTheOtherFillsIn) {
  const EvalReport report = Run(20, 20, 20);
  ASSERT_EQ(report.traces.size(), 20u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(report.traces[i].trial, i);
  EXPECT_TRUE(Run(0, 10, 10).traces.empty());
}

TEST_F(TraceTest, TrialsJsonWritesBoundedSignalsAsTheirQuantity) {
  const EvalReport report = Run(2, 10, 10);
  const nlohmann::json j = TrialsToJson(report);
  EXPECT_EQ(j["trials"], 10);
  ASSERT_EQ(j["outcomes"].size(), 10u);
  EXPECT_EQ(j["outcomes"][0]["robustness"].size(), 3u);
  const nlohmann::json& band = j["goals"][1]["signals"];
  ASSERT_EQ(band.size(), 2u);
  EXPECT_EQ(band[0]["kind"], "lower");
  EXPECT_EQ(band[1]["kind"], "upper");
  EXPECT_EQ(band[0]["quantity"], "copter_pos[2]");
  ASSERT_EQ(j["goals"][0]["signals"].size(), 1u);  // hand-written: no description
  EXPECT_EQ(j["goals"][0]["signals"][0]["kind"], "none");
  ASSERT_EQ(j["traces"].size(), 2u);
  const nlohmann::json& t = j["traces"][0];
  // both band signals read as the height itself, 1 m after the reset
  EXPECT_EQ(t["signals"][1][0], 1.0);
  EXPECT_EQ(t["signals"][2][0], 1.0);
  EXPECT_EQ(t["signals"][1].size(), t["steps"].get<size_t>() + 1);
  EXPECT_EQ(t["observables"][0][2][0], 1.0);
  EXPECT_EQ(j["observables"][0]["name"], "copter_pos");
  // values keep 5 significant digits
  const std::string dumped = t["signals"][1].dump();
  EXPECT_EQ(dumped.find("0000000"), std::string::npos) << dumped.substr(0, 200);
}

TEST_F(TraceTest, UnknownTraceObservableIsAnError) {
  const tasks::TaskSpec spec = LoadHovering();
  auto env = MakeHoveringEnv(spec, 4, 1);
  const PolicyFn policy = Resolve("scripted:zero", *env);
  const auto unknown = Evaluate(*env, policy, HoveringGoals(*env), {},
                                {.trials = 4, .keep_traces = 1, .trace_observables = {"nope"}});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error(), "no observable `nope` to trace");
  std::vector<EvalGoal> goals = HoveringGoals(*env);
  goals[1].signal_info.resize(1);
  const auto mismatched = Evaluate(*env, policy, goals, {}, {.trials = 4});
  ASSERT_FALSE(mismatched);
  EXPECT_NE(mismatched.error().find("signal descriptions"), std::string::npos);
}

}  // namespace
}  // namespace rewardc::eval
