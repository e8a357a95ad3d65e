// Task-file formulas and metrics: every shipped task's success spec and
// metrics compile, and compiled signals give the margins the docs promise.
#include <gtest/gtest.h>

#include "compiler/compile.h"
#include "compiler/frontend.h"
#include "compiler/spec.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::spec_test {
namespace {

TEST(Spec, EveryShippedTaskCompiles) {
  for (const std::string& id : tasks::ListTaskIds()) {
    const tasks::TaskSpec& task = testing::Task(id);
    const runtime::ObsLayout layout = MakeLayout(task);
    const CompiledSpec spec = CompileSpec(task, layout);
    EXPECT_TRUE(spec.ok()) << id << "\n" << spec.errors;
    EXPECT_EQ(spec.goals.size(), task.goals.size()) << id;
    EXPECT_EQ(spec.metrics.size(), task.metrics.size()) << id;
  }
}

TEST(Spec, PredicateSignalsAreMargins) {
  const tasks::TaskSpec& task = testing::Task("quadcopter/hovering");
  const runtime::ObsLayout layout = MakeLayout(task);
  SourceFile src("f.stl",
                 "always[0, 7](0.5 <= copter_pos[2] <= 5.0) and eventually[0, 7](norm(copter_pos - "
                 "target_pos) < 0.2)");
  DiagnosticSink sink;
  CompiledGoal goal;
  ASSERT_TRUE(CompileStl(src, task, layout, sink, &goal)) << testing::Rendered(FrontEnd{});
  ASSERT_EQ(goal.signals.size(), 3u);
  runtime::ObsBatch obs(&layout, 1);
  const int pos = *layout.Find("copter_pos");
  const int target = *layout.Find("target_pos");
  const double p[] = {0.0, 0.0, 1.0};
  const double t[] = {0.3, 0.4, 1.0};
  obs.SetEnv(pos, 0, p);
  obs.SetEnv(target, 0, t);
  std::vector<double> v(1);
  goal.signals[0]->Evaluate(obs, v, {});
  EXPECT_DOUBLE_EQ(v[0], 0.5);  // z - 0.5
  goal.signals[1]->Evaluate(obs, v, {});
  EXPECT_DOUBLE_EQ(v[0], 4.0);  // 5 - z
  goal.signals[2]->Evaluate(obs, v, {});
  EXPECT_NEAR(v[0], 0.2 - 0.5, 1e-15);  // 0.2 - |(0.3, 0.4, 0)|
}

TEST(Spec, MetricsReadEvalSignalsThatRewardsCannot) {
  const tasks::TaskSpec& task = testing::Task("manipulator/ball_balancing");
  ASSERT_NE(task.FindEvalSignal("actions"), nullptr);
  const runtime::ObsLayout layout = MakeLayout(task);
  // the eval signal comes after every observable
  ASSERT_EQ(layout.fields().back().name, "actions");
  const CompiledSpec spec = CompileSpec(task, layout);
  ASSERT_TRUE(spec.ok()) << spec.errors;
  const CompiledMetric* action_norm = nullptr;
  for (const CompiledMetric& m : spec.metrics) {
    if (m.name == "action_norm") action_norm = &m;
  }
  ASSERT_NE(action_norm, nullptr);
  runtime::ObsBatch obs(&layout, 1);
  const double a[7] = {0.3, 0.4, 0, 0, 0, 0, 0};
  obs.SetEnv(*layout.Find("actions"), 0, a);
  std::vector<double> v(1);
  action_norm->value->Evaluate(obs, v, {});
  EXPECT_NEAR(v[0], 0.5, 1e-15);

  // a reward that asks for the actions is refused, saying why
  const FrontEnd fe = RunFrontEnd("r.py",
                                  "def reward_function(ball_pos, actions):\n"
                                  "    return -sum(actions * actions), {}\n",
                                  task);
  EXPECT_FALSE(fe.ok());
  EXPECT_NE(testing::Rendered(fe).find("recorded for the task's success goals and metrics only"),
            std::string::npos)
      << testing::Rendered(fe);
}

}  // namespace
}  // namespace rewardc::compiler::spec_test
