// Tests for design/assess.h: what one candidate reward goes through between
// the LLM's answer and the feedback (train, evaluate, judge), on its own.
#include "design/assess.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "compiler/compile.h"
#include "fake_chat.h"
#include "sim/task_env.h"
#include "tasks/task_spec.h"

namespace rewardc::design {
namespace {

// A reward the quadcopter can be trained on: closeness to the target.
compiler::Compiled Reward(const tasks::TaskSpec& task) {
  return compiler::Compile("r.py",
                           "import numpy as np\n"
                           "def reward_function(copter_pos, target_pos):\n"
                           "    d = np.linalg.norm(target_pos - copter_pos)\n"
                           "    return 1.0 / (1.0 + d), {\"closeness\": 1.0 / (1.0 + d)}\n",
                           task);
}

AssessOptions Tiny() {
  AssessOptions o;
  o.steps = 4096;
  o.eval_trials = 6;
  o.threads = 1;
  return o;
}

TEST(Assess, CompilesTheTasksGoalsAndMetricsForTheEnvsLayout) {
  const tasks::TaskSpec& task = testing::Hovering();
  std::string error;
  std::unique_ptr<sim::VecEnv> env = sim::MakeTaskEnv(task, 2, 1, &error);
  ASSERT_NE(env, nullptr) << error;
  std::vector<eval::EvalGoal> goals;
  std::vector<eval::EvalMetric> metrics;
  ASSERT_EQ(CompileEvalSpec(task, env->layout(), &goals, &metrics), "");
  ASSERT_EQ(goals.size(), task.goals.size());
  for (size_t g = 0; g < goals.size(); ++g) {
    EXPECT_EQ(goals[g].name, task.goals[g].name);
    EXPECT_FALSE(goals[g].signals.empty());
  }
  ASSERT_EQ(metrics.size(), task.metrics.size());
  for (size_t m = 0; m < metrics.size(); ++m) EXPECT_EQ(metrics[m].name, task.metrics[m].name);
  // the metrics are optional
  std::vector<eval::EvalGoal> only_goals;
  EXPECT_EQ(CompileEvalSpec(task, env->layout(), &only_goals, nullptr), "");
  EXPECT_EQ(only_goals.size(), goals.size());
}

TEST(Assess, ABrokenSuccessFormulaIsReportedNotThrown) {
  tasks::TaskSpec task = testing::Hovering();
  task.goals[0].formula = "eventually(norm(no_such_signal) <= 0.2)";
  std::vector<eval::EvalGoal> goals;
  const std::string error = CompileEvalSpec(task, compiler::MakeLayout(task), &goals, nullptr);
  EXPECT_NE(error.find("do not compile"), std::string::npos) << error;
  EXPECT_NE(error.find("no_such_signal"), std::string::npos) << error;
}

TEST(Assess, TrainsWithTheStepOverrideAndEvaluatesRepeatably) {
  const tasks::TaskSpec& task = testing::Hovering();
  compiler::Compiled compiled = Reward(task);
  ASSERT_NE(compiled.program, nullptr);
  runtime::Program& reward = *compiled.program;
  Training training;
  ASSERT_EQ(TrainReward(task, reward, Tiny(), testing::Envs(), &training), "");
  EXPECT_EQ(training.planned_steps, 4096);
  EXPECT_GE(training.summary.total_steps, 4096);
  EXPECT_EQ(training.curve_csv.rfind("step", 0), 0u) << training.curve_csv.substr(0, 80);
  // the component the reward names is in the summary
  EXPECT_EQ(training.summary.component_names, std::vector<std::string>{"closeness"});

  eval::EvalReport a, b;
  ASSERT_EQ(EvaluatePolicy(task, training.policy, Tiny(), testing::Envs(), &a), "");
  ASSERT_EQ(EvaluatePolicy(task, training.policy, Tiny(), testing::Envs(), &b), "");
  EXPECT_EQ(a.trials, 6);
  EXPECT_EQ(a.goals.size(), task.goals.size());
  EXPECT_EQ(a.success_rate, b.success_rate);
  EXPECT_EQ(MeanRobustness(a), MeanRobustness(b));
}

TEST(Assess, FailuresOfSettingsAndEnvsComeBackAsMessages) {
  const tasks::TaskSpec& task = testing::Hovering();
  compiler::Compiled compiled = Reward(task);
  ASSERT_NE(compiled.program, nullptr);
  runtime::Program& reward = *compiled.program;
  const EnvFactory no_env = [](const tasks::TaskSpec&, int, int, std::string* error) {
    *error = "no simulator here";
    return std::unique_ptr<sim::VecEnv>();
  };
  Training training;
  EXPECT_EQ(TrainReward(task, reward, Tiny(), no_env, &training), "no simulator here");
  eval::EvalReport report;
  EXPECT_EQ(EvaluatePolicy(task, training.policy, Tiny(), no_env, &report), "no simulator here");

  tasks::TaskSpec bad = task;
  bad.ppo["learning_epochs"] = tasks::Value(0.0);
  const std::string error = TrainReward(bad, reward, Tiny(), testing::Envs(), &training);
  EXPECT_NE(error.find("learning_epochs"), std::string::npos) << error;
}

TEST(Assess, MeanRobustnessAveragesTheGoals) {
  eval::EvalReport report;
  EXPECT_EQ(MeanRobustness(report), 0.0);
  report.goals.resize(2);
  report.goals[0].robustness_mean = 0.5;
  report.goals[1].robustness_mean = -1.5;
  EXPECT_EQ(MeanRobustness(report), -0.5);
}

}  // namespace
}  // namespace rewardc::design
