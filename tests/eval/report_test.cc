// JSON and feedback text of an evaluation report.
#include "eval/report.h"

#include <gtest/gtest.h>

#include <limits>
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
  PolicyFn policy;
  EXPECT_EQ(ResolvePolicy("scripted:zero", *env, &policy), "");
  EvalReport report;
  EXPECT_EQ(Evaluate(*env, policy, HoveringGoals(*env), HoveringMetrics(*env),
                     {.task = spec.id, .trials = 20, .seed = 1}, &report),
            "");
  return report;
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

}  // namespace
}  // namespace rewardc::eval
