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
  auto env = sim::MakeTaskEnv(task, 2, 1);
  ASSERT_TRUE(env) << env.error();
  const base::Expected<EvalSpec> spec = CompileEvalSpec(task, (*env)->layout());
  ASSERT_TRUE(spec) << spec.error();
  ASSERT_EQ(spec->goals.size(), task.goals.size());
  for (size_t g = 0; g < spec->goals.size(); ++g) {
    EXPECT_EQ(spec->goals[g].name, task.goals[g].name);
    EXPECT_FALSE(spec->goals[g].signals.empty());
  }
  ASSERT_EQ(spec->metrics.size(), task.metrics.size());
  for (size_t m = 0; m < spec->metrics.size(); ++m)
    EXPECT_EQ(spec->metrics[m].name, task.metrics[m].name);
}

TEST(Assess, ABrokenSuccessFormulaIsReportedNotThrown) {
  tasks::TaskSpec task = testing::Hovering();
  task.goals[0].formula = "eventually(norm(no_such_signal) <= 0.2)";
  const base::Expected<EvalSpec> spec = CompileEvalSpec(task, compiler::MakeLayout(task));
  ASSERT_FALSE(spec);
  EXPECT_NE(spec.error().find("do not compile"), std::string::npos) << spec.error();
  EXPECT_NE(spec.error().find("no_such_signal"), std::string::npos) << spec.error();
}

TEST(Assess, TrainsWithTheStepOverrideAndEvaluatesRepeatably) {
  const tasks::TaskSpec& task = testing::Hovering();
  compiler::Compiled compiled = Reward(task);
  ASSERT_NE(compiled.program, nullptr);
  runtime::Program& reward = *compiled.program;
  const base::Expected<Training> trained = TrainReward(task, reward, Tiny(), testing::Envs());
  ASSERT_TRUE(trained) << trained.error();
  const Training& training = *trained;
  EXPECT_EQ(training.planned_steps, 4096);
  EXPECT_GE(training.summary.total_steps, 4096);
  EXPECT_EQ(training.curve_csv.rfind("step", 0), 0u) << training.curve_csv.substr(0, 80);
  // the component the reward names is in the summary
  EXPECT_EQ(training.summary.component_names, std::vector<std::string>{"closeness"});

  const auto a = EvaluatePolicy(task, training.policy, Tiny(), testing::Envs());
  const auto b = EvaluatePolicy(task, training.policy, Tiny(), testing::Envs());
  ASSERT_TRUE(a) << a.error();
  ASSERT_TRUE(b) << b.error();
  EXPECT_EQ(a->trials, 6);
  EXPECT_EQ(a->goals.size(), task.goals.size());
  EXPECT_EQ(a->success_rate, b->success_rate);
  EXPECT_EQ(MeanRobustness(*a), MeanRobustness(*b));
}

TEST(Assess, FailuresOfSettingsAndEnvsComeBackAsErrors) {
  const tasks::TaskSpec& task = testing::Hovering();
  compiler::Compiled compiled = Reward(task);
  ASSERT_NE(compiled.program, nullptr);
  runtime::Program& reward = *compiled.program;
  const EnvFactory no_env = [](const tasks::TaskSpec&, int,
                               int) -> base::Expected<std::unique_ptr<sim::VecEnv>> {
    return base::Unexpected("no simulator here");
  };
  const auto trained = TrainReward(task, reward, Tiny(), no_env);
  ASSERT_FALSE(trained);
  EXPECT_EQ(trained.error(), "no simulator here");
  const auto evaluated = EvaluatePolicy(task, rl::Policy(), Tiny(), no_env);
  ASSERT_FALSE(evaluated);
  EXPECT_EQ(evaluated.error(), "no simulator here");

  tasks::TaskSpec bad = task;
  bad.ppo["learning_epochs"] = tasks::Value(0.0);
  const auto refused = TrainReward(bad, reward, Tiny(), testing::Envs());
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("learning_epochs"), std::string::npos) << refused.error();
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
