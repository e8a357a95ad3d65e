// design/tune_round.h without training: the plan `rewardc tune` prints
// before its first training, and the line the model is told about what was
// tuned and what kept.
#include "design/tune_round.h"

#include <string>

#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "tasks/task_spec.h"

namespace rewardc::design {
namespace {

// Weights 2.0 and 3.0 that are also numbers of the hovering prompt; the
// prompt's height band; a divisor of the effort term.
constexpr char kReward[] = R"(import numpy as np


def reward_function(copter_pos, target_pos, copter_angvels, actions):
    distance = np.linalg.norm(target_pos - copter_pos)
    band = 1.0 if 0.8 <= copter_pos[2] <= 3.0 else 0.0
    spin = 2.0 * np.sum(np.abs(copter_angvels))
    effort = 3.0 * np.sum(np.abs(actions)) / 4.0
    return 1.0 / (1.0 + distance) + band - spin - effort
)";

tasks::TaskSpec Hovering() {
  tasks::LoadResult r = tasks::LoadTask("quadcopter/hovering");
  EXPECT_TRUE(r.spec.has_value());
  return *r.spec;
}

TEST(TuneRound, PlanSaysWhatIsTunedKeptAndHowLong) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program);
  TuneRun run;
  PlanTuning(task, *c.program, TuneConfig{}, AssessOptions{}, &run);
  ASSERT_EQ(run.error, "");
  ASSERT_EQ(run.params.size(), 3u);  // 2.0, 3.0 and the distance term's 1.0
  EXPECT_NE(run.plan.find("tuning 3 parameters"), std::string::npos) << run.plan;
  EXPECT_NE(run.plan.find("a goal bound"), std::string::npos) << run.plan;
  EXPECT_NE(run.plan.find("scales the same term"), std::string::npos) << run.plan;
  // the task's 2M steps, in rungs of whole PPO iterations (256 envs x 16 steps)
  EXPECT_EQ(run.options.full_steps, 2'000'000);
  EXPECT_EQ(run.options.step_multiple, 4096);
  EXPECT_NE(run.plan.find("successive halving, trainings of 0.221M, 0.668M and 2M env steps"),
            std::string::npos)
      << run.plan;
  // the full schedule, and an explicit list
  TuneConfig full;
  full.schedule = "full";
  full.params = {"6:43"};  // the 3.0 of the band
  PlanTuning(task, *c.program, full, AssessOptions{}, &run);
  ASSERT_EQ(run.error, "");
  ASSERT_EQ(run.params.size(), 1u);
  EXPECT_EQ(run.params[0].original, 3.0);
  EXPECT_NE(run.plan.find("every evaluation a full training"), std::string::npos) << run.plan;
  EXPECT_NE(run.plan.find("not named"), std::string::npos) << run.plan;
  TuneConfig bad;
  bad.schedule = "sometimes";
  PlanTuning(task, *c.program, bad, AssessOptions{}, &run);
  EXPECT_NE(run.error.find("unknown schedule"), std::string::npos);
}

TEST(TuneRound, NothingToTuneStillSaysWhy) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile(
      "r.py",
      "def reward_function(copter_pos):\n    return 1.0 if 0.8 <= copter_pos[2] <= 3.0 else 0.0\n",
      task);
  ASSERT_TRUE(c.program);
  TuneRun run;
  PlanTuning(task, *c.program, TuneConfig{}, AssessOptions{}, &run);
  EXPECT_NE(run.error.find("no parameter to tune"), std::string::npos) << run.error;
  EXPECT_NE(run.plan.find("nothing to tune"), std::string::npos) << run.plan;
  EXPECT_NE(run.plan.find("a goal bound"), std::string::npos) << run.plan;
}

TEST(TuneRound, SuccessFormulaBoundsStayToo) {
  const tasks::TaskSpec task = Hovering();
  compiler::Compiled c = compiler::Compile("r.py",
                                           "import numpy as np\n"
                                           "def reward_function(copter_pos, target_pos):\n"
                                           "    d = np.linalg.norm(target_pos - copter_pos)\n"
                                           "    return (1.0 if d <= 0.2 else 0.0) - 0.5 * d\n",
                                           task);
  ASSERT_TRUE(c.program);
  TuneConfig config;
  config.roles = {"weight", "threshold"};
  TuneRun run;
  PlanTuning(task, *c.program, config, AssessOptions{}, &run);
  ASSERT_EQ(run.error, "");
  ASSERT_EQ(run.params.size(), 1u);
  EXPECT_EQ(run.params[0].original, 0.5);
  EXPECT_NE(run.plan.find("as in the success formula of Goal 1"), std::string::npos) << run.plan;
}

TEST(TuneRound, FeedbackSaysWhatWasTunedInOneLine) {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "evaluations": 31, "schedule": "halving",
    "parameters": [
      {"name": "weight@7:12", "role": "weight", "line": 7, "column": 12, "old": 2.0, "new": 0.2},
      {"name": "weight@8:14", "role": "weight", "line": 8, "column": 14, "old": 3.0, "new": 3.0}],
    "fixed": [
      {"name": "threshold@6:19", "role": "threshold", "line": 6, "column": 19, "value": 0.8,
       "why": "goal_bound", "reason": "..."},
      {"name": "threshold@6:41", "role": "threshold", "line": 6, "column": 41, "value": 3.0,
       "why": "goal_bound", "reason": "..."},
      {"name": "weight@8:44", "role": "weight", "line": 8, "column": 44, "value": 4.0,
       "why": "same_product", "reason": "..."},
      {"name": "constant@6:12", "role": "constant", "line": 6, "column": 12, "value": 1.0,
       "why": "role", "reason": "..."},
      {"name": "constant@6:54", "role": "constant", "line": 6, "column": 54, "value": 0.0,
       "why": "role", "reason": "..."}],
    "untuned_heldout_success_rate": 0.0, "tuned_heldout_success_rate": 0.95})");
  const std::string line = SelectionLine(j);
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  EXPECT_EQ(line,
            "The tuner searched 2 constants (2 at 7:12 and 3 at 8:14) and kept 0.8 at 6:19 and 3 "
            "at 6:41 (the task's goal bounds), 4 at 8:44 (factors of a term whose weight was "
            "searched) and 2 offsets, thresholds and other constants that are not weights as "
            "written.");
  const std::string feedback = TuneFeedback(j);
  EXPECT_NE(feedback.find(line), std::string::npos) << feedback;
  EXPECT_NE(feedback.find("2 -> 0.2"), std::string::npos) << feedback;
  EXPECT_EQ(feedback.find("3 -> 3"), std::string::npos) << feedback;  // unchanged: not listed
  EXPECT_NE(feedback.find("95%"), std::string::npos) << feedback;
  // a tune.json of before the selection was recorded still gives feedback
  nlohmann::json old = j;
  old.erase("fixed");
  EXPECT_NE(TuneFeedback(old).find("searched 2 constants"), std::string::npos);
}

}  // namespace
}  // namespace rewardc::design
