// Task constants as parameters: a float constant of the task file (`dt`, a
// dict's entries `rew_scales["lin_vel"]`) that a reward reads is one
// parameter of the program however often it is read, changes the result
// when set, is never written into the source, and can be overlaid from a
// constants overlay (tasks::ApplyConstantOverlay) without touching the task.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "compiler/compile.h"
#include "compiler/rewrite.h"
#include "runtime/obs_layout.h"
#include "tasks/task_spec.h"
#include "tests/compiler/test_util.h"

namespace rewardc::compiler::task_constant_test {
namespace {

// A task written the way an Isaac Gym user writes one (lines matter: the
// parameters report them).
const char* kTask = R"toml(id = "toy/constants"
robot = "toy"
title = "Task constants"

[prompt]
environment = "a point"
goals = ["reach the target"]

[[observables]]
name = "pos"
type = "vec3"
unit = "m"
meaning = "position"

[[observables]]
name = "vel"
type = "vec3"
unit = "m/s"
meaning = "velocity"

[constants]
dt = 0.02
max_episode_length = 500
gains = [1.0, 2.0]
rew_scales = { lin_vel = 1.5, torque = -2.5e-5, height = 3 }
)toml";

tasks::TaskSpec LoadToy() {
  tasks::LoadResult r = tasks::LoadTaskFromString(kTask, "<toy>");
  if (!r.spec) {
    ADD_FAILURE() << tasks::ToString(r.errors.at(0));
    return {};
  }
  return *r.spec;
}

// Reads rew_scales["lin_vel"] twice and dt three times; rew_scales["torque"]
// only in a value the result does not use.
const char* kReward =
    "import torch\n"
    "\n"
    "def compute_reward(pos, vel, dt, rew_scales, max_episode_length):\n"
    "    unused = torch.sum(vel, dim=-1) * rew_scales[\"torque\"]\n"
    "    speed = torch.norm(vel, dim=-1) * dt\n"
    "    lin = rew_scales[\"lin_vel\"] * torch.exp(-speed / 0.25) * dt\n"
    "    up = rew_scales[\"lin_vel\"] * pos[:, 2] * dt + 0.0 * max_episode_length\n"
    "    return lin + up\n";

const runtime::Param* Find(const runtime::Program& p, const std::string& name) {
  for (const runtime::Param& q : p.params) {
    if (q.name == name) return &q;
  }
  return nullptr;
}

double Evaluate(runtime::Program& program, const runtime::ObsLayout& layout) {
  runtime::ObsBatch batch(&layout, 1);
  const double pos[] = {0.1, -0.2, 0.7};
  const double vel[] = {0.3, 0.4, 0.0};
  batch.SetEnv(*layout.Find("pos"), 0, pos);
  batch.SetEnv(*layout.Find("vel"), 0, vel);
  std::vector<double> rewards(1);
  std::vector<double> comps(program.components.size());
  program.Evaluate(batch, rewards, comps);
  return rewards[0];
}

TEST(TaskConstants, AFloatConstantReadIsOneParameterWithTheTaskFilesLine) {
  const tasks::TaskSpec task = LoadToy();
  Compiled c = Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  const runtime::Program& p = *c.program;
  const runtime::Param* dt = Find(p, "dt");
  const runtime::Param* lin = Find(p, "rew_scales.lin_vel");
  ASSERT_NE(dt, nullptr);
  ASSERT_NE(lin, nullptr);
  EXPECT_TRUE(dt->task_constant);
  EXPECT_TRUE(lin->task_constant);
  EXPECT_EQ(dt->value, 0.02);
  EXPECT_EQ(lin->value, 1.5);
  EXPECT_EQ(dt->line, 22);  // the task file's
  EXPECT_EQ(lin->line, 25);
  EXPECT_EQ(lin->column, 26);
  // a factor of a term: a weight, as a literal would be
  EXPECT_EQ(lin->role, "weight");
  int dts = 0;
  for (const runtime::Param& q : p.params) dts += q.name == "dt" ? 1 : 0;
  EXPECT_EQ(dts, 1) << "one parameter however often it is read";
  // the entry the result does not depend on, the integer and the unread
  // vector are no parameters
  EXPECT_EQ(Find(p, "rew_scales.torque"), nullptr);
  EXPECT_EQ(Find(p, "rew_scales.height"), nullptr);
  EXPECT_EQ(Find(p, "max_episode_length"), nullptr);
  EXPECT_EQ(Find(p, "gains"), nullptr);
  // the literals are still there
  int literals = 0;
  for (const runtime::Param& q : p.params) literals += q.task_constant ? 0 : 1;
  EXPECT_EQ(literals, 2);  // 0.25 and 0.0
}

TEST(TaskConstants, SettingOneChangesTheResultAndNotTheSource) {
  const tasks::TaskSpec task = LoadToy();
  Compiled c = Compile("r.py", kReward, task);
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  runtime::Program& p = *c.program;
  const double before = Evaluate(p, c.layout);
  const int lin = p.FindParam("rew_scales.lin_vel");
  ASSERT_GE(lin, 0);
  p.SetParam(lin, 3.0);  // both terms scale by it: the reward doubles
  EXPECT_DOUBLE_EQ(Evaluate(p, c.layout), 2 * before);
  const int dt = p.FindParam("dt");
  p.SetParam(dt, 0.0);
  EXPECT_DOUBLE_EQ(Evaluate(p, c.layout), 0.0);
  // the reward's text has no task constant to rewrite
  std::vector<runtime::Param> params = p.params;
  params[static_cast<size_t>(lin)].value = 3.0;
  EXPECT_EQ(RewriteParams(*c.front_end.source, params), kReward);
  p.ResetParams();
  EXPECT_DOUBLE_EQ(Evaluate(p, c.layout), before);
}

TEST(TaskConstants, TheSameProgramWithTheOverlaysValues) {
  tasks::TaskSpec task = LoadToy();
  Compiled plain = Compile("r.py", kReward, task);
  ASSERT_TRUE(plain.program);
  runtime::Program& p = *plain.program;
  p.SetParam(p.FindParam("rew_scales.lin_vel"), 0.7);
  p.SetParam(p.FindParam("dt"), 0.05);
  const double tuned = Evaluate(p, plain.layout);
  // the overlay of the values set reads back to them: a compile with it
  // starts where the tuned program is
  std::vector<std::pair<std::string, double>> values;
  for (const runtime::Param& q : p.params) {
    if (q.task_constant) values.emplace_back(q.name, q.value);
  }
  const std::string overlay = tasks::FormatConstantOverlay(task, values, "tuned\nfor a test");
  EXPECT_NE(overlay.find("# tuned\n# for a test\n"), std::string::npos) << overlay;
  EXPECT_NE(overlay.find("rew_scales.lin_vel = 0.7\n"), std::string::npos) << overlay;
  const std::vector<tasks::TaskError> errors =
      tasks::ApplyConstantOverlay(overlay, "tuned-constants.toml", &task);
  ASSERT_TRUE(errors.empty()) << tasks::ToString(errors[0]);
  EXPECT_EQ(task.FindConstant("dt")->values[0], 0.05);
  const tasks::Constant& scales = *task.FindConstant("rew_scales");
  // toml++ keeps a table's keys sorted
  ASSERT_EQ(scales.keys, (std::vector<std::string>{"height", "lin_vel", "torque"}));
  EXPECT_EQ(scales.values, (std::vector<double>{3, 0.7, -2.5e-5}));  // the others stay
  Compiled again = Compile("r.py", kReward, task);
  ASSERT_TRUE(again.program);
  EXPECT_EQ(Evaluate(*again.program, again.layout), tuned);
  EXPECT_EQ(Find(*again.program, "dt")->original, 0.05);
}

TEST(TaskConstants, OverlayErrorsAreLocatedAndApplyNothing) {
  tasks::TaskSpec task = LoadToy();
  const std::string text =
      "task = \"toy/other\"\n"
      "[constants]\n"
      "dt = 0.5\n"
      "max_episode_length = 100\n"
      "gains = [1.0, 1.0]\n"
      "speed = 2.0\n"
      "rew_scales.lin_vel = \"high\"\n"
      "rew_scales.spin = 1.0\n";
  const std::vector<tasks::TaskError> errors = tasks::ApplyConstantOverlay(text, "o.toml", &task);
  std::string all;
  for (const tasks::TaskError& e : errors) all += tasks::ToString(e) + "\n";
  for (const char* want :
       {"o.toml:1:8: error: the overlay is for task `toy/other`, not `toy/constants`",
        "o.toml:4:1: error: `max_episode_length` cannot be overlaid",
        "o.toml:5:1: error: `gains` cannot be overlaid",
        "o.toml:6:1: error: `speed` is not a constant of toy/constants (its tunable constants: "
        "`dt`, `rew_scales`)",
        "o.toml:7:22: error: `rew_scales.lin_vel` in [constants] must be a number, not a string",
        "o.toml:8:12: error: `rew_scales` has no entry `spin` (its entries: height, lin_vel, "
        "torque)"})
    EXPECT_NE(all.find(want), std::string::npos) << want << "\n" << all;
  EXPECT_EQ(task.FindConstant("dt")->values[0], 0.02) << "nothing applied";
  EXPECT_FALSE(tasks::ApplyConstantOverlay("[constants\n", "bad.toml", &task).empty());
  EXPECT_FALSE(tasks::LoadConstantOverlay("/nonexistent/overlay.toml", &task).empty());
  // a dict given as a whole number
  const std::vector<tasks::TaskError> dict =
      tasks::ApplyConstantOverlay("[constants]\nrew_scales = 1.0\n", "d.toml", &task);
  ASSERT_EQ(dict.size(), 1u);
  EXPECT_NE(dict[0].message.find("is a dict; give its entries (`rew_scales.height = ...`)"),
            std::string::npos)
      << dict[0].message;
}

TEST(TaskConstants, KeysThatAreNoBareTomlKeysAreQuoted) {
  tasks::Constant c;
  c.name = "scales";
  c.kind = tasks::Constant::Kind::kDict;
  c.keys = {"lin_vel", "lin vel", "a\"b"};
  c.values = {1, 2, 3};
  EXPECT_EQ(tasks::ConstantParamName(c, 0), "scales.lin_vel");
  EXPECT_EQ(tasks::ConstantParamName(c, 1), "scales.\"lin vel\"");
  EXPECT_EQ(tasks::ConstantParamName(c, 2), "scales.\"a\\\"b\"");
}

TEST(TaskConstants, RewardsWithoutConstantsKeepTheirParameters) {
  // a shipped task has no [constants]: every parameter is a literal
  Compiled c = Compile("r.py",
                       "import numpy as np\n\n"
                       "def reward_function(copter_pos, target_pos):\n"
                       "    return 2.0 - 0.5 * np.sum((copter_pos - target_pos) ** 2)\n",
                       testing::Task("quadcopter/hovering"));
  ASSERT_TRUE(c.program) << testing::Rendered(c.front_end);
  ASSERT_EQ(c.program->params.size(), 3u);
  for (const runtime::Param& p : c.program->params) EXPECT_FALSE(p.task_constant) << p.name;
}

}  // namespace
}  // namespace rewardc::compiler::task_constant_test
