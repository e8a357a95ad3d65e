// JSON and feedback text of an evaluation report.
#include "eval/report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "rl/train_report.h"
#include "tests/eval/hovering_goals.h"

namespace rewardc::eval {
namespace {

using testing_support::HoveringGoals;
using testing_support::HoveringMetrics;
using testing_support::LoadHovering;
using testing_support::MakeHoveringEnv;

EvalReport ZeroPolicyReport(const tasks::TaskSpec& spec) {
  auto env = MakeHoveringEnv(spec, 20, 1);
  const base::Expected<PolicyFn> policy = ResolvePolicy("scripted:zero", *env);
  EXPECT_TRUE(policy) << policy.error();
  if (!policy) return {};
  base::Expected<EvalReport> report =
      Evaluate(*env, *policy, HoveringGoals(*env), HoveringMetrics(*env),
               {.task = spec.id, .trials = 20, .seed = 1});
  EXPECT_TRUE(report) << report.error();
  return report ? *report : EvalReport();
}

// Position of needle in text, failing the test when it is missing.
size_t Find(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << "missing: " << needle << "\nin:\n" << text;
  return at;
}

TEST(ReportTest, JsonHasTheDocumentedKeys) {
  const tasks::TaskSpec spec = LoadHovering();
  const EvalReport report = ZeroPolicyReport(spec);
  const nlohmann::json j = ToJson(report);
  for (const char* key : {"task", "trials", "success_rate", "verdict", "goals", "metrics",
                          "mean_episode_steps", "terminated_share"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["task"], "quadcopter/hovering");
  EXPECT_EQ(j["trials"], 20);
  EXPECT_EQ(j["verdict"], "bad");
  ASSERT_EQ(j["goals"].size(), 2u);
  for (const auto& goal : j["goals"]) {
    for (const char* key : {"name", "success_rate", "robustness_mean", "robustness_min"}) {
      EXPECT_TRUE(goal.contains(key)) << key;
    }
  }
  EXPECT_EQ(j["goals"][0]["name"], "Goal 1");
  EXPECT_TRUE(j["metrics"].contains("distance_to_target"));
  EXPECT_TRUE(j["metrics"]["height"].is_number());
  EXPECT_FALSE(j.contains("trial_results"));
  EXPECT_EQ(ToJson(report, true)["trial_results"].size(), 20u);
}

TEST(ReportTest, JsonWritesNonFiniteNumbersAsNull) {
  EvalReport report;
  report.goals.push_back({.name = "Goal 1",
                          .robustness_mean = -std::numeric_limits<double>::infinity(),
                          .robustness_min = -std::numeric_limits<double>::infinity()});
  report.metrics.push_back({.name = "m", .value = std::numeric_limits<double>::quiet_NaN()});
  const nlohmann::json j = ToJson(report);
  EXPECT_TRUE(j["goals"][0]["robustness_min"].is_null());
  EXPECT_TRUE(j["metrics"]["m"].is_null());
  EXPECT_NO_THROW((void)j.dump());
}

TEST(ReportTest, FeedbackHasEverySectionInThePapersOrder) {
  const tasks::TaskSpec spec = LoadHovering();
  const EvalReport report = ZeroPolicyReport(spec);
  rl::TrainSummary training;
  training.converged = true;
  training.converged_step = 43000;
  training.total_steps = 100000;
  training.mean_episode_length = 298;
  training.mean_episode_reward = 183;
  const std::string text = RenderFeedback(report, spec, &training);

  const size_t verdict = Find(text, "Overall assessment: bad.");
  const size_t converged = Find(text, "converged after 43000 environment steps");
  const size_t length = Find(text, "Episodes lasted 298 steps on average.");
  const size_t reward = Find(text, "The average reward per episode was 183.");
  const size_t metric =
      Find(text, "Normalised distance between the robot and the target position: ");
  const size_t max_metric = Find(text, "(largest value of each trial, averaged)");
  const size_t rates = Find(text, "Success rate of each goal over 20 trials:");
  const size_t goal1 = Find(text, "Goal 1 (reach the target and hover there): 0%");
  const size_t goal2 = Find(text, "Goal 2 (stay between the safe heights): 0%");
  const size_t robustness = Find(text, "Goal 1 robustness: mean ");
  const size_t when = Find(text, "Goal 2 was violated in 20 trials. The deciding moment");
  const size_t first = Find(text, "Goal 2 was the first goal to fail in 100% of the trials.");
  const size_t redesign = Find(text, "redesign the reward function");
  EXPECT_LT(verdict, converged);
  EXPECT_LT(converged, length);
  EXPECT_LT(length, reward);
  EXPECT_LT(reward, metric);
  EXPECT_LT(metric, max_metric);
  EXPECT_LT(max_metric, rates);
  EXPECT_LT(rates, goal1);
  EXPECT_LT(goal1, goal2);
  EXPECT_LT(goal2, robustness);
  EXPECT_LT(robustness, when);
  EXPECT_LT(when, first);
  EXPECT_LT(first, redesign);
  EXPECT_EQ(redesign, text.rfind("redesign the reward function"));
}

TEST(ReportTest, FeedbackWithoutTrainingOrConvergence) {
  const tasks::TaskSpec spec = LoadHovering();
  const EvalReport report = ZeroPolicyReport(spec);
  const std::string text = RenderFeedback(report, spec);
  EXPECT_EQ(text.find("Training:"), std::string::npos);
  Find(text, "Success rate of each goal");

  rl::TrainSummary training;
  training.total_steps = 5000;
  Find(RenderFeedback(report, spec, &training), "did not converge within 5000 environment steps");
}

TEST(ReportTest, FeedbackForAGoodReport) {
  const tasks::TaskSpec spec = LoadHovering();
  EvalReport report;
  report.trials = 100;
  report.success_rate = 0.98;
  report.good = true;
  report.goals.push_back({.name = "Goal 1", .success_rate = 1.0, .robustness_min = 0.05});
  const std::string text = RenderFeedback(report, spec);
  Find(text, "Overall assessment: good.");
  Find(text, "met every goal in 98% of the trials");
  Find(text, "Goal 1 was never violated");
}

// ----- reward reflection: golden feedback files (tests/eval/golden/) -----------
// REWARDC_UPDATE_GOLDEN=1 rewrites them from the current output.

// A made-up evaluation, so the files do not depend on the simulator.
EvalReport MadeUpReport() {
  EvalReport report;
  report.task = "quadcopter/hovering";
  report.trials = 100;
  report.success_rate = 0.42;
  report.mean_episode_steps = 512.5;
  report.terminated_share = 0.3;
  report.goals.push_back({.name = "Goal 1",
                          .success_rate = 0.45,
                          .robustness_mean = -0.05,
                          .robustness_min = -1.25,
                          .worst_trial = 7,
                          .worst_trial_time = 6.5,
                          .violated_trials = 55,
                          .violation_time_mean = 3.25,
                          .first_failure_share = 0.28});
  report.goals.push_back({.name = "Goal 2",
                          .success_rate = 0.7,
                          .robustness_mean = 0.12,
                          .robustness_min = -0.5,
                          .worst_trial = 3,
                          .worst_trial_time = 1.5,
                          .violated_trials = 30,
                          .violation_time_mean = 1.75,
                          .first_failure_share = 0.3});
  report.metrics.push_back({.name = "distance_to_target", .value = 0.75});
  report.metrics.push_back(
      {.name = "height", .aggregate = tasks::MetricAggregate::kMax, .value = 2.5});
  return report;
}

// A training with ten checkpoints: `distance` grows, `upright` stays 0,
// `alive` is the same at every checkpoint, `effort` shrinks.
rl::TrainSummary MadeUpTraining(bool quick_evals) {
  rl::TrainSummary t;
  t.converged = true;
  t.converged_step = 1'400'000;
  t.total_steps = 2'000'000;
  t.mean_episode_length = 650;
  t.mean_episode_reward = 412.5;
  t.component_names = {"distance", "upright", "alive", "effort"};
  for (int i = 0; i < 10; ++i) {
    rl::Checkpoint c;
    c.step = 200'000 * (i + 1);
    c.episode_length = 100 + 60 * i;
    c.episode_reward = 40.0 * i;
    c.components = {30.0 * i * i / 9.0 + 1.0, 0.0, 7.0, -2.0 + 0.125 * i};
    if (quick_evals) {
      c.success_rate = i < 3 ? 0.0 : 0.05 * (i - 2);
      c.eval_episode_steps = 120 + 64.25 * i;
      c.eval_trials = 20;
    } else {
      c.success_rate = std::nan("");
      c.eval_episode_steps = std::nan("");
    }
    t.checkpoints.push_back(c);
  }
  t.component_episode_means = {301.25, 0.0, 7.0, -0.9375};
  return t;
}

void ExpectGolden(const std::string& name, const std::string& text) {
  const std::filesystem::path path =
      std::filesystem::path(REWARDC_SOURCE_DIR) / "tests/eval/golden" / name;
  if (const char* update = std::getenv("REWARDC_UPDATE_GOLDEN"); update && *update == '1') {
    std::ofstream(path, std::ios::binary) << text;
  }
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in) << path << " is missing (REWARDC_UPDATE_GOLDEN=1 writes it)";
  std::ostringstream golden;
  golden << in.rdbuf();
  EXPECT_EQ(text, golden.str()) << "differs from " << path;
}

TEST(ReflectionTest, FeedbackWithQuickEvaluationsMatchesItsGoldenFile) {
  const tasks::TaskSpec spec = LoadHovering();
  const rl::TrainSummary training = MadeUpTraining(true);
  const std::string text = RenderFeedback(MadeUpReport(), spec, &training);
  ExpectGolden("feedback_reflection.txt", text);
  // the parts the issue asks for, whatever the golden file says
  Find(text, "success (test)");
  Find(text, "Note: `upright` was 0 at every checkpoint");
  Find(text, "Note: `alive` was 7 at every checkpoint");
  Find(text, "Note: `distance` dominates the reward: its final mean per episode is 43 times");
  EXPECT_EQ(text.find("`effort` dominates"), std::string::npos);
  // compact: a header, three rows of the training and its tests, one row per
  // component, then the three notes (11 lines, 10 line breaks before the last)
  const size_t table = Find(text, "\nstep ");
  const size_t end = text.find("\n\n", table + 1);
  EXPECT_EQ(std::count(text.begin() + table + 1, text.begin() + end, '\n'), 10);
}

TEST(ReflectionTest, FeedbackWithoutQuickEvaluationsMatchesItsGoldenFile) {
  const tasks::TaskSpec spec = LoadHovering();
  const rl::TrainSummary training = MadeUpTraining(false);
  const std::string text = RenderFeedback(MadeUpReport(), spec, &training);
  ExpectGolden("feedback_reflection_no_tests.txt", text);
  EXPECT_EQ(text.find("success (test)"), std::string::npos);
  Find(text, "episode length ");
}

TEST(ReflectionTest, SameSummarySameText) {
  const rl::TrainSummary training = MadeUpTraining(true);
  EXPECT_EQ(RenderRewardReflection(training), RenderRewardReflection(training));
  EXPECT_EQ(RenderRewardReflection(rl::TrainSummary{}), "");  // no checkpoints, no table
  EXPECT_EQ(RewardNotes(training).size(), 3u);
}

TEST(ReflectionTest, NoDominanceNoteForBalancedTerms) {
  rl::TrainSummary t = MadeUpTraining(true);
  t.component_episode_means = {10.0, 0.0, 7.0, -5.0};
  for (const std::string& note : RewardNotes(t)) {
    EXPECT_EQ(note.find("dominates"), std::string::npos) << note;
  }
  t.component_episode_means = {-100.0, 0.0, 7.0, 5.0};  // a negative term dominates too
  bool found = false;
  for (const std::string& note : RewardNotes(t)) found |= note.find("`distance` dominates") == 0;
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace rewardc::eval
