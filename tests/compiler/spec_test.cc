// Task-file formulas and metrics: every shipped task's success spec and
// metrics compile, and compiled signals give the margins the docs promise.
#include <gtest/gtest.h>

#include "compiler/lower.h"
#include "compiler/spec.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler {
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
  SourceFile src("f.stl", "always[0, 7](0.5 <= copter_pos[2] <= 5.0) and eventually[0, 7](norm(copter_pos - target_pos) < 0.2)");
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

}  // namespace
}  // namespace rewardc::compiler
